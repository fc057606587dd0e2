#!/usr/bin/python3
"""Draw the paper's figures (Chen et al. 2005, Figs. 2-6, 8, 9) for a millsim study.

Usage: scripts/plot_study.py DIR    (DIR holds study.h5 written by `millsim compare`)
Writes DIR/<reading>_fig*.png, both engines in every figure. Needs Debian's python3-h5py and
python3-matplotlib (installed by scripts/setup); run it with /usr/bin/python3.
"""
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLE = {"soft": dict(ls="-", marker="o"), "event": dict(ls="--", marker="s")}


def text(ds):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in ds[()]]


def main(d):
    with h5py.File(os.path.join(d, "study.h5"), "r") as f:
        g = f["cells"]
        cols = {k: g[k][()] for k in g if g[k].dtype.kind == "f" and g[k].ndim == 1}
        reading, engine = np.array(text(g["reading"])), np.array(text(g["engine"]))
        efrac, afrac = g["energy_fraction"][()], g["angle_dissipation_fraction"][()]
        eedges, aedges = g["energy_edges_J"][()], g["angle_edges_deg"][()]
    n = len(reading)
    d_mm, mb, mp = cols["diameter_mm"][:n], cols["ball_mass_g"][:n], cols["powder_mass_g"][:n]
    cr = np.where(mp > 0, mb / np.where(mp > 0, mp, 1), np.nan)
    Ed = cols["E_d_W"][:n]
    written = []
    for rd in dict.fromkeys(reading):
        sel = reading == rd
        engines = list(dict.fromkeys(engine[sel]))
        sizes = sorted(set(d_mm[sel]))
        colors = {s: c for s, c in zip(sizes, plt.cm.viridis(np.linspace(0, 0.9, len(sizes))))}

        def save(fig, name):
            p = os.path.join(d, f"{rd}_{name}.png")
            fig.tight_layout()
            fig.savefig(p, dpi=110)
            plt.close(fig)
            written.append(p)

        # Fig. 2: energy-per-impact spectra, one load per size (the median ball mass)
        fig, ax = plt.subplots(figsize=(7, 4.5))
        # The first bin, [0, 1e-12 J), holds the real impacts that dissipate (almost) nothing: it
        # has no place on a log axis, so its share goes into the legend.
        centres = np.sqrt(eedges[1:-1] * eedges[2:])
        for s in sizes:
            for e in engines:
                idx = np.where(sel & (d_mm == s) & (engine == e))[0]
                if len(idx) == 0:
                    continue
                k = idx[np.argsort(mb[idx])[len(idx) // 2]]
                ax.plot(centres, efrac[k, 1 : len(centres) + 1], color=colors[s], ls=STYLE[e]["ls"],
                        label=f"{s:g} mm, {mb[k]:g} g, {e} (< 1e-12 J: {100 * efrac[k, 0]:.1f} %)")
        ax.set_xscale("log")
        ax.set_xlabel("dissipated energy per impact (J)")
        ax.set_ylabel("fraction of real impacts per bin")
        ax.set_title(f"Fig. 2, energy spectra ({rd})")
        ax.legend(fontsize=7, ncol=2)
        save(fig, "fig2_energy_spectra")

        # Fig. 3: dissipated energy by impact angle
        fig, ax = plt.subplots(figsize=(7, 4.5))
        acent = 0.5 * (aedges[:-1] + aedges[1:])
        for s in sizes:
            for e in engines:
                idx = np.where(sel & (d_mm == s) & (engine == e))[0]
                if len(idx) == 0:
                    continue
                ax.plot(acent, np.nanmean(afrac[idx, : len(acent)], axis=0), color=colors[s], ls=STYLE[e]["ls"],
                        label=f"{s:g} mm, {e}")
        ax.axvline(30, color="grey", lw=0.8)
        ax.set_xlabel("impact angle (deg; 0 = head-on)")
        ax.set_ylabel("fraction of dissipated energy per 5° bin")
        ax.set_title(f"Fig. 3, dissipation by impact angle ({rd})")
        ax.legend(fontsize=7, ncol=2)
        save(fig, "fig3_angle")

        # Fig. 4: collision frequency against the number of balls
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for e in engines:
            for c in sorted(set(cr[sel & (engine == e)])):
                m = sel & (engine == e) & (cr == c) if np.isfinite(c) else sel & (engine == e)
                ax.loglog(cols["n_balls"][:n][m], cols["collision_rate_per_s"][:n][m], ls="", marker=STYLE[e]["marker"],
                          label=f"{e}, C_R = {c:g}" if np.isfinite(c) else e, alpha=0.8)
        ax.set_xlabel("number of balls")
        ax.set_ylabel("collision frequency (1/s)")
        ax.set_title(f"Fig. 4 ({rd})")
        ax.legend(fontsize=7)
        save(fig, "fig4_collision_frequency")

        # Figs. 5, 8, 9: C_R m_p / E_d (= m_b / E_d) against ball size, total, head-on, glancing
        for name, col, title in [("fig5_dose_total", "mb_over_E_d_kg_per_W", "C_R m_p / E_d"),
                                 ("fig8_dose_head_on", "mb_over_E_d_head_on_kg_per_W", "C_R m_p / E_d,head-on"),
                                 ("fig9_dose_glancing", "mb_over_E_d_glancing_kg_per_W", "C_R m_p / E_d,glancing")]:
            fig, ax = plt.subplots(figsize=(6, 4.5))
            y = cols[col][:n] * 1e3  # kg/W -> g/W
            for e in engines:
                # one line per (C_R, m_p): the grid holds each C_R with two powder masses
                for c, p in sorted(set(zip(cr[sel & (engine == e)], mp[sel & (engine == e)]))):
                    m = sel & (engine == e) & (cr == c) & (mp == p)
                    order = np.argsort(d_mm[m])
                    ax.plot(d_mm[m][order], y[m][order], ls=STYLE[e]["ls"], marker=STYLE[e]["marker"],
                            label=f"{e}, C_R = {c:g}, m_p = {p:g} g")
            ax.set_xlabel("ball diameter (mm)")
            ax.set_ylabel(f"{title} (g/W)")
            ax.set_title(f"{title} against ball size ({rd})")
            ax.legend(fontsize=7)
            save(fig, name)

        # Fig. 6: E_d against m_b with the fits through the origin
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for e in engines:
            m = sel & (engine == e) & (Ed > 0)
            for s in sizes:
                ms = m & (d_mm == s)
                ax.plot(mb[ms], Ed[ms], ls="", marker=STYLE[e]["marker"], color=colors[s], label=f"{s:g} mm, {e}")
            if m.any():
                k = np.sum(mb[m] * Ed[m]) / np.sum(mb[m] ** 2)
                x = np.linspace(0, mb[m].max() * 1.05, 10)
                ax.plot(x, k * x, ls=STYLE[e]["ls"], color="k", label=f"{e}: E_d = {k:.3g} W/g x m_b")
        ax.set_xlabel("total ball mass m_b (g)")
        ax.set_ylabel("energy dissipation rate E_d (W)")
        ax.set_title(f"Fig. 6 ({rd})")
        ax.legend(fontsize=7, ncol=2)
        save(fig, "fig6_Ed_vs_mb")
    for p in written:
        print("figure:", p)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
