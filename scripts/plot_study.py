#!/usr/bin/python3
"""Draw the paper's figures (Chen et al., KONA 2005, Figs. 2-6, 8, 9) for a millsim study.

Usage: scripts/plot_study.py DIR    (DIR holds study.h5 written by `millsim compare`)
Writes DIR/<reading>_fig*.png (200 dpi) and .pdf, both engines in every figure, in the paper's
layouts: Figs. 2 and 3 one panel per ball size (a-d) at the paper's C_R 5 / m_p 2 g; Fig. 4 by
ball size with the fit f = k N; Figs. 5, 8, 9 one colour per C_R and one marker per m_p; Fig. 6
E_d against m_b with the fit through the origin. Error bars are one standard error (block
averages). Needs Debian's python3-h5py and python3-matplotlib; run it with /usr/bin/python3.
"""
import multiprocessing
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

# Sized for print: a two-column figure is 7 in wide; 9 pt text stays readable at that size.
plt.rcParams.update({"font.size": 9, "axes.titlesize": 9.5, "legend.fontsize": 8, "axes.labelsize": 9,
                     "xtick.labelsize": 8, "ytick.labelsize": 8, "figure.dpi": 100, "savefig.dpi": 200,
                     "axes.grid": True, "grid.alpha": 0.25, "pdf.fonttype": 42})
ENGINE = {"soft": dict(ls="-", marker="o", name="soft-sphere (Walton-Braun)"),
          "event": dict(ls="--", marker="s", name="event-driven (hard spheres)")}
READING = {"horizontal": "horizontal vial, axis precessing",
           "horizontal_fixed_tilt": "horizontal vial, tilt fixed",
           "literal": "literal reading (vertical axis), precessing",
           "literal_fixed_tilt": "literal reading (vertical axis), tilt fixed"}
PAPER = "Chen et al. 2005"
PAPER_CR, PAPER_MP = 5.0, 2.0  # the paper's Figs. 2 and 3: C_R 5 with 2 g of powder (10 g of balls)


def text(ds):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in ds[()]]


def load(d):
    with h5py.File(os.path.join(d, "study.h5"), "r") as f:
        g = f["cells"]
        c = {k: g[k][()] for k in g if g[k].dtype.kind == "f" and g[k].ndim == 1}
        c["reading"], c["engine"] = np.array(text(g["reading"])), np.array(text(g["engine"]))
        c["efrac"], c["afrac"] = g["energy_fraction"][()], g["angle_dissipation_fraction"][()]
        c["eedges"], c["aedges"] = g["energy_edges_J"][()], g["angle_edges_deg"][()]
    n = len(c["reading"])
    for k in list(c):
        if isinstance(c[k], np.ndarray) and c[k].ndim == 1 and len(c[k]) > n and k not in ("eedges", "aedges"):
            c[k] = c[k][:n]
    # ball_mass_g: the balls placed (the E_d-vs-m_b figure); nominal_ball_mass_g: the study's load,
    # which names a cell's group (C_R, the legend by load).
    c["nominal"] = c.get("nominal_ball_mass_g", c["ball_mass_g"])
    mp = c["powder_mass_g"]
    c["cr"] = np.where(mp > 0, c["nominal"] / np.where(mp > 0, mp, 1), np.nan)
    c["n"] = n
    return c


def reading_title(rd):
    return READING.get(rd, rd)


def figure_cell(c, sel):
    """The cells of Figs. 2 and 3: the paper's C_R 5 / m_p 2 g, else the load nearest 10 g."""
    exact = sel & np.isclose(c["cr"], PAPER_CR) & np.isclose(c["powder_mass_g"], PAPER_MP)
    if exact.any():
        return exact, f"C_R {PAPER_CR:g}, m_p {PAPER_MP:g} g ({PAPER_CR * PAPER_MP:g} g balls)"
    target = PAPER_CR * PAPER_MP
    loads = np.unique(c["nominal"][sel])
    mb = loads[np.argmin(np.abs(loads - target))]
    return sel & (c["nominal"] == mb), f"{mb:g} g of balls (the study has no C_R {PAPER_CR:g} / m_p {PAPER_MP:g} g cell)"


def panels(sizes):
    cols = 2 if len(sizes) > 1 else 1
    rows = (len(sizes) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(7, 2.6 * rows + 0.6), squeeze=False, sharex=True, sharey=True)
    for ax in axes.flat[len(sizes):]:
        ax.set_visible(False)
    return fig, list(axes.flat)


def label_panels(axes, n, xlabel, ylabel):
    """Axis labels on the outer panels of a 2-column grid of n panels."""
    for k, ax in enumerate(axes[:n]):
        if k >= n - 2:
            ax.set_xlabel(xlabel)
        if k % 2 == 0:
            ax.set_ylabel(ylabel)


def fig2_energy(c, rd, sel, engines, sizes, save):
    cells, what = figure_cell(c, sel)
    centres = np.sqrt(c["eedges"][1:-1] * c["eedges"][2:])
    fig, axes = panels(sizes)
    for ax, s, letter in zip(axes, sizes, "abcdefgh"):
        for e in engines:
            idx = np.where(cells & (c["diameter_mm"] == s) & (c["engine"] == e))[0]
            if len(idx) == 0:
                continue
            k = idx[0]
            zero = 100 * c["efrac"][k, 0]  # the first bin, [0, 1e-12 J): no place on a log axis
            ax.plot(centres, c["efrac"][k, 1: len(centres) + 1], color="C0" if e == "soft" else "C3", ls=ENGINE[e]["ls"],
                    label=e + (f" ({zero:.1f} % below 1e-12 J)" if zero > 0 else ""))
        ax.set_xscale("log")
        ax.set_title(f"({letter}) {s:g} mm balls")
        ax.legend(loc="upper left", frameon=False)
    label_panels(axes, len(sizes), "energy dissipated per impact (J)", "fraction of real impacts")
    fig.suptitle(f"Energy dissipated per impact, one panel per ball size, {what}\n{reading_title(rd)} "
                 f"(Fig. 2 of {PAPER})")
    save(fig, "fig2_energy_spectra")


def fig3_angle(c, rd, sel, engines, sizes, save):
    cells, what = figure_cell(c, sel)
    acent = 0.5 * (c["aedges"][:-1] + c["aedges"][1:])
    width = np.diff(c["aedges"])
    fig, axes = panels(sizes)
    for ax, s, letter in zip(axes, sizes, "abcdefgh"):
        for j, e in enumerate(engines):
            idx = np.where(cells & (c["diameter_mm"] == s) & (c["engine"] == e))[0]
            if len(idx) == 0:
                continue
            y = c["afrac"][idx[0], : len(acent)]
            head_on = np.nansum(y[acent < 30])
            ax.bar(acent + (j - 0.5) * width * 0.4, y, width=width * 0.4, color="C0" if e == "soft" else "C3",
                   label=f"{e}: head-on (< 30°) {100 * head_on:.0f} % of E_d")
        ax.axvline(30, color="grey", lw=0.8)
        ax.set_title(f"({letter}) {s:g} mm balls")
        ax.legend(loc="upper left", frameon=False)
    label_panels(axes, len(sizes), "impact angle (deg; 0 = head-on, 90 = grazing)", "fraction of E_d per 5° bin")
    fig.suptitle(f"Dissipation by impact angle, one panel per ball size, {what}\n"
                 f"{reading_title(rd)} (Fig. 3 of {PAPER})")
    save(fig, "fig3_angle")


def fig4_frequency(c, rd, sel, engines, sizes, colors, save):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    N, f, ferr = c["n_balls"], c["collision_rate_per_s"], c["collision_rate_stderr_per_s"]
    for e in engines:
        for s in sizes:
            m = sel & (c["engine"] == e) & (c["diameter_mm"] == s)
            ax.errorbar(N[m], f[m], yerr=ferr[m], ls="", marker=ENGINE[e]["marker"], ms=4, color=colors[s],
                        mfc="none" if e == "event" else colors[s], capsize=2)
        m = sel & (c["engine"] == e) & (f > 0) & (N > 0)
        if m.any():
            k = np.exp(np.mean(np.log(f[m]) - np.log(N[m])))  # f = k N, fitted in log space
            p = np.polyfit(np.log(N[m]), np.log(f[m]), 1)[0] if m.sum() > 1 else np.nan
            x = np.geomspace(N[m].min() * 0.8, N[m].max() * 1.25, 20)
            ax.plot(x, k * x, ls=ENGINE[e]["ls"], color="k", lw=1,
                    label=f"{e}: f = {k:.3g} N (1/s); free fit f ∝ N^{p:.2f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("number of balls N")
    ax.set_ylabel("collision frequency of real impacts (1/s)")
    size_handles = [Line2D([], [], ls="", marker="o", color=colors[s], label=f"{s:g} mm") for s in sizes]
    mark = [Line2D([], [], ls="", marker=ENGINE[e]["marker"], color="grey", mfc="none" if e == "event" else "grey",
                   label=e) for e in engines]
    fits = ax.get_legend_handles_labels()[0]
    ax.legend(handles=size_handles + mark + fits, loc="upper left", frameon=False)
    ax.set_title(f"Collision frequency against the number of balls, and the fit f ∝ N\n"
                 f"{reading_title(rd)} (Fig. 4 of {PAPER})")
    save(fig, "fig4_collision_frequency")


def dose_figures(c, rd, sel, engines, save):
    has_cr = np.isfinite(c["cr"][sel]).any()
    groups = sorted(set(c["cr"][sel])) if has_cr else sorted(set(c["nominal"][sel]))
    gcolor = {g: col for g, col in zip(groups, plt.cm.viridis(np.linspace(0, 0.85, max(len(groups), 1))))}
    powders = sorted(set(c["powder_mass_g"][sel])) if has_cr else [None]
    pmark = {p: m for p, m in zip(powders, "o^sDv")}
    # Relative errors of E_d and its parts: head-on = share x E_d, glancing = (1 - share) x E_d,
    # their errors combined as independent (the share's and E_d's block errors).
    ed_rel = c["E_d_stderr_W"] / np.where(c["E_d_W"] > 0, c["E_d_W"], np.nan)
    share = c["head_on_dissipation_share"]
    share_err = c.get("head_on_dissipation_share_stderr", np.full(c["n"], np.nan))
    rel = {"mb_over_E_d_kg_per_W": ed_rel,
           "mb_over_E_d_head_on_kg_per_W": np.hypot(ed_rel, share_err / np.where(share > 0, share, np.nan)),
           "mb_over_E_d_glancing_kg_per_W": np.hypot(ed_rel, share_err / np.where(share < 1, 1 - share, np.nan))}
    for name, col, what, fig_no in [("fig5_dose_total", "mb_over_E_d_kg_per_W", "C_R m_p / E_d", 5),
                                    ("fig8_dose_head_on", "mb_over_E_d_head_on_kg_per_W", "C_R m_p / E_d,head-on", 8),
                                    ("fig9_dose_glancing", "mb_over_E_d_glancing_kg_per_W", "C_R m_p / E_d,glancing", 9)]:
        if not has_cr:  # no powder: the scaling function is m_b / E_d
            what = what.replace("C_R m_p", "m_b")
        fig, ax = plt.subplots(figsize=(5.5, 4.2))
        y = c[col] * 1e3  # kg/W -> g/W
        yerr = y * rel[col]  # the relative error of m_b / E is that of E
        for e in engines:
            for g in groups:
                for p in powders:
                    m = sel & (c["engine"] == e) & ((c["cr"] == g) if has_cr else (c["nominal"] == g))
                    if p is not None:
                        m &= c["powder_mass_g"] == p
                    if not m.any():
                        continue
                    order = np.argsort(c["diameter_mm"][m])
                    ax.errorbar(c["diameter_mm"][m][order], y[m][order], yerr=yerr[m][order], ls=ENGINE[e]["ls"],
                                marker=pmark[p], ms=4, color=gcolor[g], mfc="none" if e == "event" else gcolor[g], capsize=2,
                                lw=1)
        ax.set_xscale("log")
        ax.set_xticks(sorted(set(c["diameter_mm"][sel])))
        ax.set_xticklabels([f"{s:g}" for s in sorted(set(c["diameter_mm"][sel]))])
        ax.minorticks_off()
        ax.set_xlabel("ball diameter (mm)")
        ax.set_ylabel(f"{what} (g/W)")
        handles = [Line2D([], [], color=gcolor[g], lw=2, label=(f"C_R = {g:g}" if has_cr else f"m_b = {g:g} g")) for g in groups]
        if has_cr:
            handles += [Line2D([], [], ls="", marker=pmark[p], color="grey", label=f"m_p = {p:g} g") for p in powders]
        handles += [Line2D([], [], color="k", ls=ENGINE[e]["ls"], label=e + (" (open marks)" if e == "event" else ""))
                    for e in engines]
        ax.legend(handles=handles, loc="best", frameon=False, ncol=2)
        ax.set_title(f"{what} against ball size" + (", by charge ratio and powder mass" if has_cr else ", by ball load") +
                     f"\n{reading_title(rd)} (Fig. {fig_no} of {PAPER})")
        save(fig, name)


def fig6_ed(c, rd, sel, engines, sizes, colors, save):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    mb, Ed, err = c["ball_mass_g"], c["E_d_W"], c["E_d_stderr_W"]
    for e in engines:
        m = sel & (c["engine"] == e) & (Ed > 0)
        for s in sizes:
            ms = m & (c["diameter_mm"] == s)
            ax.errorbar(mb[ms], Ed[ms], yerr=err[ms], ls="", marker=ENGINE[e]["marker"], ms=4, color=colors[s],
                        mfc="none" if e == "event" else colors[s], capsize=2)
        if m.any():
            k = np.sum(mb[m] * Ed[m]) / np.sum(mb[m] ** 2)
            x = np.linspace(0, mb[m].max() * 1.05, 10)
            ax.plot(x, k * x, ls=ENGINE[e]["ls"], color="k", lw=1, label=f"{e}: E_d = {k:.3g} W/g × m_b")
    size_handles = [Line2D([], [], ls="", marker="o", color=colors[s], label=f"{s:g} mm") for s in sizes]
    mark = [Line2D([], [], ls="", marker=ENGINE[e]["marker"], color="grey", mfc="none" if e == "event" else "grey",
                   label=e) for e in engines]
    ax.legend(handles=size_handles + mark + ax.get_legend_handles_labels()[0], loc="upper left", frameon=False)
    ax.set_xlabel("total mass of the balls placed m_b (g)")
    ax.set_ylabel("energy dissipation rate E_d (W)")
    ax.set_title(f"E_d against the ball mass, by ball size, and the fit E_d ∝ m_b\n{reading_title(rd)} "
                 f"(Fig. 6 of {PAPER})")
    save(fig, "fig6_Ed_vs_mb")


def draw_reading(c, d, rd):
    """One reading's figures; returns the files written, in drawing order."""
    written = []
    sel = c["reading"] == rd
    engines = list(dict.fromkeys(c["engine"][sel]))
    sizes = sorted(set(c["diameter_mm"][sel]))
    colors = {s: col for s, col in zip(sizes, plt.cm.plasma(np.linspace(0, 0.8, len(sizes))))}

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "pdf"):
            p = os.path.join(d, f"{rd}_{name}.{ext}")
            fig.savefig(p)
            written.append(p)
        plt.close(fig)

    fig2_energy(c, rd, sel, engines, sizes, save)
    fig3_angle(c, rd, sel, engines, sizes, save)
    fig4_frequency(c, rd, sel, engines, sizes, colors, save)
    dose_figures(c, rd, sel, engines, save)
    fig6_ed(c, rd, sel, engines, sizes, colors, save)
    return written


def main(d):
    c = load(d)
    readings = list(dict.fromkeys(c["reading"]))
    # The readings' figures are independent: drawn on all cores (forked workers; matplotlib's
    # Agg and PDF output take ~4 s of one core per reading), listed in the readings' order.
    jobs = min(len(readings), len(os.sched_getaffinity(0)))
    if jobs > 1:
        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            per_reading = pool.starmap(draw_reading, [(c, d, rd) for rd in readings])
    else:
        per_reading = [draw_reading(c, d, rd) for rd in readings]
    for written in per_reading:
        for p in written:
            print("figure:", p)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
