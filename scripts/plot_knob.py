#!/usr/bin/python3
"""Draw a mill study against its knob: E_d, the specific power and the stress frequency against
the knob, one line per ball load (and disc speed), both engines; and the stress-energy
distribution (the impact-energy spectrum) at each knob value for one load (and disc speed).
The knob is the speed ratio for a planetary mill (configs/planetary_study.toml, readings named
k<ratio>_rpm<speed>) and the frequency for a mixer mill (configs/mixer_study.toml, f<hz>hz).

Usage: scripts/plot_knob.py DIR [--rpm 400] [--balls N]
DIR holds study.h5 written by `millsim compare`. --balls defaults to the middle load.
Writes DIR/knob_Ed.png/.pdf and DIR/knob_spectra.png/.pdf. A study over several seeds is drawn
as the mean over its seeds, its error bars the seeds' standard error; over one seed the error
bars are one standard error of the block averages. Needs Debian's python3-h5py and
python3-matplotlib: run it with /usr/bin/python3.
"""
import argparse
import os
import re

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

plt.rcParams.update({"font.size": 9, "legend.fontsize": 7, "savefig.dpi": 200, "axes.grid": True, "grid.alpha": 0.25,
                     "pdf.fonttype": 42})
STYLE = {"soft": dict(ls="-", marker="o"), "event": dict(ls="--", marker="s")}
# Each mill's readings: the name's pattern, the knob's axis label, and whether a second knob
# (the planetary disc speed) splits the lines.
KNOBS = [
    (re.compile(r"^k([+-]?[0-9.]+)_rpm([0-9.]+)$"), "speed ratio k (the makers' 1 : k)", "rpm"),
    (re.compile(r"^f([0-9.]+)hz$"), "frequency (Hz)", None),
]


def text(ds):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in ds[()]]


def over_seeds(x, values, stderr=None):
    """Per knob value (sorted): the mean of `values` over the cells at it (the seeds), and its
    standard error: the seeds' spread over sqrt(n) for n > 1, else the cell's own `stderr`."""
    ks = np.unique(x)
    mean = np.array([values[x == v].mean(axis=0) for v in ks])
    err = None
    if stderr is not None:
        err = np.array([values[x == v].std(ddof=1) / np.sqrt((x == v).sum()) if (x == v).sum() > 1 else stderr[x == v][0]
                        for v in ks])
    return ks, mean, err


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--rpm", type=float, default=400.0, help="disc speed of the spectra panel [rpm]")
    ap.add_argument("--balls", type=int, default=None, help="ball count of the spectra panel (default: the middle load)")
    a = ap.parse_args()
    with h5py.File(os.path.join(a.dir, "study.h5"), "r") as f:
        c = f["cells"]
        reading, engine = text(c["reading"]), text(c["engine"])
        cols = {k: c[k][()] for k in ("E_d_W", "E_d_stderr_W", "collision_rate_per_s", "collision_rate_stderr_per_s",
                                      "n_balls", "ball_mass_g", "energy_fraction")}
        edges = c["energy_edges_J"][()]
    for pattern, xlabel, second in KNOBS:
        knobs = [pattern.match(r) for r in reading]
        if any(knobs):
            break
    else:
        raise SystemExit(f"{a.dir}: no reading is named k<ratio>_rpm<speed> or f<hz>hz (configs/planetary_study.toml, "
                         "configs/mixer_study.toml)")
    k = np.array([float(m.group(1)) if m else np.nan for m in knobs])
    # the second knob, or one value for every cell (a mill with one knob)
    rpm = np.array([(float(m.group(2)) if second else 0.0) if m else np.nan for m in knobs])
    engine = np.array(engine)
    balls = cols["n_balls"].astype(int)
    loads = sorted(set(balls))
    if a.balls is None:
        a.balls = loads[len(loads) // 2]
    if not second:
        a.rpm = 0.0

    def series(s, n):
        return f"{s:g} rpm, {n} balls" if second else f"{n} ball{'s' if n != 1 else ''}"

    fig, ax = plt.subplots(1, 3, figsize=(10, 3.6))
    combos = [(s, n) for s in sorted(set(rpm[~np.isnan(rpm)])) for n in sorted(set(balls))]
    colour = {c: plt.cm.tab10(i % 10) for i, c in enumerate(combos)}  # one colour per cell, both engines
    for e in ("soft", "event"):
        for s, n in combos:
            m = (engine == e) & (rpm == s) & (balls == n)
            if not m.any():
                continue
            kw = dict(STYLE[e], ms=3, color=colour[(s, n)], label=series(s, n) if e == "soft" else None)
            x, E_d, E_d_err = over_seeds(k[m], cols["E_d_W"][m], cols["E_d_stderr_W"][m])
            ax[0].errorbar(x, E_d, yerr=E_d_err, **kw)
            ax[1].plot(*over_seeds(k[m], (cols["E_d_W"] / (1e-3 * cols["ball_mass_g"]))[m])[:2], **kw)
            ax[2].errorbar(*over_seeds(k[m], cols["collision_rate_per_s"][m], cols["collision_rate_stderr_per_s"][m]), **kw)
    for x, label in zip(ax, ("E_d (W)", "specific power (W per kg of balls)", "stress frequency (real impacts/s)")):
        x.set_xlabel(xlabel)
        x.set_ylabel(label)
        x.set_yscale("log")
    ax[0].legend(ncol=1, fontsize=5, title="solid: soft, dashed: event", title_fontsize=5)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(a.dir, f"knob_Ed.{ext}"))

    fig, ax = plt.subplots(figsize=(5, 3.4))
    centres = np.sqrt(edges[1:] * np.maximum(edges[:-1], edges[1] * 1e-3))
    ratios = sorted(set(k[~np.isnan(k)]))
    for e in ("soft", "event"):
        for i, kk in enumerate(ratios):
            m = (engine == e) & (rpm == a.rpm) & (balls == a.balls) & (k == kk)
            if m.any():
                ax.plot(centres, cols["energy_fraction"][m].mean(axis=0), ls=STYLE[e]["ls"], color=plt.cm.viridis(i / max(1, len(ratios) - 1)),
                        label=(f"k = {kk:g}" if second else f"{kk:g} Hz") if e == "soft" else None)
    ax.text(0.02, 0.97, "solid: soft, dashed: event; the first bin holds the real\nimpacts that dissipate (almost) nothing",
            transform=ax.transAxes, va="top", fontsize=6)
    ax.set_xscale("log")
    ax.set_xlabel("energy dissipated per real impact (J)")
    ax.set_ylabel("share of real impacts per bin")
    ax.set_title(f"stress-energy distribution, {series(a.rpm, a.balls)}", fontsize=9)
    ax.legend(fontsize=6)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(a.dir, f"knob_spectra.{ext}"))
    print(f"figures: {a.dir}/knob_Ed.png, {a.dir}/knob_spectra.png")


if __name__ == "__main__":
    main()
