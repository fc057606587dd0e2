#!/usr/bin/python3
"""Pareto figure of `millsim tradeoff`: |E_d error| against wall time, log-log, both engines.

Usage: /usr/bin/python3 scripts/plot_tradeoff.py DIR   (reads DIR/tradeoff.csv, writes
DIR/tradeoff_pareto.png at 200 dpi and .pdf). Each point carries a number, and the key beside
the plot says which setting it is (labels on the points overlapped where settings cost alike);
the shaded band is the statistical noise of a difference (2 sigma, median over the settings):
points inside it are not distinguishable from the reference with this window.
"""
import csv
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(folder):
    with open(os.path.join(folder, "tradeoff.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    ok = [r for r in rows if r["ok"] == "1"]
    failed = [r for r in rows if r["ok"] != "1"]
    errs = [abs(float(r["err_E_d"])) * 100 for r in ok if abs(float(r["err_E_d"])) > 0]
    floor = min(errs) / 3 if errs else 0.01
    fig, (ax, key) = plt.subplots(1, 2, figsize=(9, 5), gridspec_kw={"width_ratios": [2.3, 1]})
    key.axis("off")
    lines = []
    style = {"soft": ("o", "tab:blue", "soft-sphere"), "event": ("s", "tab:red", "event-driven")}
    for engine, (marker, colour, name) in style.items():
        pts = [r for r in ok if r["engine"] == engine]
        if not pts:
            continue
        xs = [float(r["wall_s"]) for r in pts]
        ys = [max(abs(float(r["err_E_d"])) * 100, floor) for r in pts]
        ax.scatter(xs, ys, marker=marker, color=colour, label=name, zorder=3)
        for r, x, y in zip(pts, xs, ys):
            number = len(lines) + 1
            text = r["setting"].replace(engine + " ", "")
            if float(r["err_E_d"]) == 0 and float(r["sigma_E_d"]) == 0:
                text += " (reference)"
            ax.annotate(str(number), (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7, color=colour)
            lines.append((f"{number:2d}  {name}: {text}  ({x:.3g} s, {100 * float(r['err_E_d']):+.2g} %)", colour))
    sigmas = [float(r["sigma_E_d"]) * 100 for r in ok if float(r["sigma_E_d"]) > 0]
    if sigmas:
        band = 2 * statistics.median(sigmas)
        ax.axhspan(floor * 0.5, band, color="0.9", zorder=0, label=f"statistical noise (2σ ≈ {band:.2g} %)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|E_d − E_d(reference)| / E_d(reference) [%]")
    ax.set_title("Speed against accuracy: " + os.path.basename(os.path.normpath(folder)))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    for r in failed:
        lines.append((f"  failed: {r['setting']}", "0.3"))
    for k, (text, colour) in enumerate(lines):
        key.text(0, 1 - k * 0.045, text, transform=key.transAxes, fontsize=7, color=colour, va="top", family="monospace")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(folder, f"tradeoff_pareto.{ext}"), dpi=200)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
