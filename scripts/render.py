#!/usr/bin/python3
"""Render the frames of millsim runs: the vial in its moving pose, balls coloured by speed (or
by the energy they dissipated since the previous frame), impacts since the previous frame
flashed at their contact points, sized by their dissipated energy; and a heat map of the wall
impacts on the unrolled side wall and the two caps, coloured by dissipated power per area.

Usage (normally through `millsim render`):
  /usr/bin/python3 scripts/render.py RUN.h5 [RUN2.h5 ...] -o movie.gif|frames/ [--from S] [--to S]
                                     [--color speed|impact_energy] [--heatmap FILE.png]
Several runs are drawn side by side (e.g. the two engines on the same scene). Needs the runs'
/frames (millsim run --frames-every S).
"""
import shutil, subprocess, tempfile
import argparse
import io
import os
import sys
import tomllib

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import cm, colors  # noqa: E402
from PIL import Image  # noqa: E402


class Run:
    def __init__(self, path):
        self.path = path
        with h5py.File(path, "r") as f:
            if "frames" not in f:
                sys.exit(f"error: {path} has no /frames: run it with `millsim run ... --frames-every S`")
            fr = f["frames"]
            self.t = fr["time_s"][()]
            self.x = fr["position_m"][()]
            self.v = fr["velocity_m_s"][()]
            self.centre = fr["vial_centre_m"][()]
            self.rot = fr["vial_rotation"][()]
            self.mesh = fr["vial_mesh_points_m"][()]
            self.diameter = float(fr["ball_diameter_m"][0])
            self.engine = f.attrs.get("engine", b"?")
            if isinstance(self.engine, bytes):
                self.engine = self.engine.decode()
            imp = f["impacts"][()] if "impacts" in f else None
        self.segments = (self.mesh.shape[1] - 2) // 2
        if imp is not None and len(imp):
            self.it = imp["t"]
            self.ie = imp["dissipated_J"]
            self.iball = imp["i"]
            self.ipart = np.where(imp["kind"] == 0, imp["j"], -1)
            self.ikind = imp["kind"]
            self.ibody = np.stack([imp["contact_x_m"], imp["contact_y_m"], imp["contact_z_m"]], axis=1)
        else:
            self.it = np.zeros(0)
            self.ie = np.zeros(0)
            self.iball = self.ipart = self.ikind = np.zeros(0, dtype=int)
            self.ibody = np.zeros((0, 3))

    def impacts_between(self, t0, t1):
        s = np.searchsorted(self.it, t0, side="right")
        e = np.searchsorted(self.it, t1, side="right")
        return slice(s, e)


def draw_vial(ax, mesh, segments):
    rim_lo, rim_hi = mesh[:segments], mesh[segments:2 * segments]
    for rim in (rim_lo, rim_hi):
        loop = np.vstack([rim, rim[:1]])
        ax.plot(loop[:, 0] * 1e3, loop[:, 1] * 1e3, loop[:, 2] * 1e3, color="0.4", lw=0.8)
    for k in range(0, segments, max(1, segments // 8)):
        ax.plot(*(np.stack([rim_lo[k], rim_hi[k]]).T * 1e3), color="0.7", lw=0.5)


def render_frame(runs, k_of, t, interval, args, limits, norm, fig, axes):
    for ax, run in zip(axes, runs):
        ax.cla()
        k = k_of(run, t)
        draw_vial(ax, run.mesh[k], run.segments)
        x = run.x[k]
        sl = run.impacts_between(run.t[k - 1] if k > 0 else run.t[k] - interval, run.t[k])
        if args.color == "speed":
            c = np.linalg.norm(run.v[k], axis=1)
        else:
            c = np.zeros(len(x))
            np.add.at(c, run.iball[sl], run.ie[sl])
            partners = run.ipart[sl]
            ok = partners >= 0
            np.add.at(c, partners[ok], run.ie[sl][ok])
            c = np.maximum(c, norm.vmin)
        # Ball size in points^2 from its diameter against the axis span (roughly true to scale).
        span_mm = limits[1] - limits[0]
        size = (run.diameter * 1e3 / span_mm * 260) ** 2
        ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, x[:, 2] * 1e3, c=c, cmap="viridis", norm=norm, s=size,
                   depthshade=False, edgecolors="k", linewidths=0.2)
        if sl.stop > sl.start:  # impacts since the previous frame, at this frame's vial pose
            body = run.ibody[sl]
            lab = run.centre[k] + body @ run.rot[k].T
            e = np.maximum(run.ie[sl], 1e-12)
            ax.scatter(lab[:, 0] * 1e3, lab[:, 1] * 1e3, lab[:, 2] * 1e3, marker="*", color="red",
                       s=8 + 14 * np.clip(np.log10(e) + 9, 0, 8), alpha=0.8, depthshade=False)
        ax.set_xlim(limits)
        ax.set_ylim(limits)
        ax.set_zlim(limits)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.set_title(f"{run.engine} engine, t = {run.t[k]:.4f} s\n{sl.stop - sl.start} impacts since the last frame",
                     fontsize=9)


def heatmap(runs, path):
    fig, axes = plt.subplots(len(runs), 3, figsize=(13, 3.8 * len(runs)), squeeze=False,
                             gridspec_kw={"width_ratios": [2.2, 1, 1]})
    for row, run in zip(axes, runs):
        with h5py.File(run.path, "r") as f:
            scene = tomllib.loads(f.attrs["scene_toml"].decode() if isinstance(f.attrs["scene_toml"], bytes)
                                  else f.attrs["scene_toml"])
        R = scene["vial"]["diameter_mm"] / 2
        L = scene["vial"]["length_mm"]
        window = (run.it.max() - run.it.min()) if len(run.it) > 1 else 1.0
        side = run.ikind == 1
        phi = np.arctan2(run.ibody[side, 1], run.ibody[side, 0])
        z = run.ibody[side, 2] * 1e3
        bins_u, bins_z = 48, 36
        h, ue, ze = np.histogram2d(R * phi, z, bins=[bins_u, bins_z], range=[[-np.pi * R, np.pi * R], [-L / 2, L / 2]],
                                   weights=run.ie[side])
        area = (ue[1] - ue[0]) * (ze[1] - ze[0]) * 1e-6  # m^2
        p = h / area / window
        caps = []
        for sign in (-1, 1):
            cap = (run.ikind == 2) & (np.sign(run.ibody[:, 2]) == sign)
            h2, xe, ye = np.histogram2d(run.ibody[cap, 0] * 1e3, run.ibody[cap, 1] * 1e3, bins=24,
                                        range=[[-R, R], [-R, R]], weights=run.ie[cap])
            caps.append((h2 / ((xe[1] - xe[0]) * (ye[1] - ye[0]) * 1e-6) / window, xe, ye))
        positive = np.concatenate([p[p > 0]] + [c[0][c[0] > 0] for c in caps])
        norm = colors.LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None
        im = row[0].pcolormesh(ue, ze, p.T, norm=norm, cmap="inferno", shading="flat")
        row[0].set_xlabel("around the side wall, R·φ [mm]")
        row[0].set_ylabel("along the axis, z [mm]")
        row[0].set_title(f"{run.engine}: side wall (unrolled)", fontsize=9)
        fig.colorbar(im, ax=row[0], label="dissipated power per area [W/m²]")
        for ax, (pc, xe, ye), name in zip(row[1:], caps, ("cap −a (z < 0)", "cap +a (z > 0)")):
            ax.pcolormesh(xe, ye, pc.T, norm=norm, cmap="inferno", shading="flat")
            ax.add_patch(plt.Circle((0, 0), R, fill=False, color="0.5"))
            ax.set_aspect("equal")
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
            ax.set_title(f"{run.engine}: {name}", fontsize=9)
    fig.suptitle("Where the balls dissipate energy on the vial (impacts in the run's log)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--from", dest="t_from", type=float, default=None)
    ap.add_argument("--to", dest="t_to", type=float, default=None)
    ap.add_argument("--color", choices=["speed", "impact_energy"], default="speed")
    ap.add_argument("--heatmap", default=None)
    args = ap.parse_args()
    runs = [Run(p) for p in args.runs]
    base = runs[0]
    sel = np.ones(len(base.t), dtype=bool)
    # The soft engine stores a frame at the first step at or after the frame time: allow for it.
    slack = 0.01 * (np.median(np.diff(base.t)) if len(base.t) > 1 else 0.0)
    if args.t_from is not None:
        sel &= base.t >= args.t_from - slack
    if args.t_to is not None:
        sel &= base.t <= args.t_to + slack
    times = base.t[sel]
    if len(times) == 0:
        sys.exit(f"error: no frame of {base.path} lies in the requested time range")

    def k_of(run, t):  # the run's frame nearest to t
        return int(np.argmin(np.abs(run.t - t)))

    allmesh = np.concatenate([r.mesh.reshape(-1, 3) for r in runs]) * 1e3
    lo, hi = allmesh.min(), allmesh.max()
    limits = (lo, hi)
    if args.color == "speed":
        vmax = max(np.linalg.norm(r.v, axis=2).max() for r in runs)
        norm = colors.Normalize(vmin=0, vmax=vmax)
        label = "ball speed [m/s]"
    else:
        norm = colors.LogNorm(vmin=1e-9, vmax=max([r.ie.max() for r in runs if len(r.ie)] + [1e-6]))
        label = "energy dissipated since the last frame [J]"
    fig = plt.figure(figsize=(5.2 * len(runs) + 0.8, 5.2))
    axes = [fig.add_subplot(1, len(runs), i + 1, projection="3d") for i in range(len(runs))]
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=axes, shrink=0.6, label=label)
    gif = args.output.lower().endswith(".gif")
    mp4 = args.output.lower().endswith(".mp4")
    frames_dir = tempfile.mkdtemp(prefix="millsim_frames_") if mp4 else args.output
    if not gif:
        os.makedirs(frames_dir, exist_ok=True)
    images = []
    interval = float(np.median(np.diff(base.t))) if len(base.t) > 1 else 0.0
    for n, t in enumerate(times):
        render_frame(runs, k_of, t, interval, args, limits, norm, fig, axes)
        if gif:
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=70)
            buf.seek(0)
            images.append(Image.open(buf).convert("P", palette=Image.ADAPTIVE))
        else:
            fig.savefig(os.path.join(frames_dir, f"frame_{n:05d}.png"), dpi=90)
    plt.close(fig)
    if gif:
        images[0].save(args.output, save_all=True, append_images=images[1:], duration=80, loop=0)
    if mp4:  # H.264 needs even frame sizes; 12.5 frames per second as the GIF's 80 ms
        subprocess.run(["ffmpeg", "-loglevel", "error", "-y", "-framerate", "12.5", "-i", os.path.join(frames_dir, "frame_%05d.png"),
                        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", args.output], check=True)
        shutil.rmtree(frames_dir)
    heat = args.heatmap or (os.path.splitext(args.output)[0] if gif or mp4 else args.output.rstrip("/")) + "_heatmap.png"
    heatmap(runs, heat)
    print(f"{len(times)} frames -> {args.output}; heat map -> {heat}")


if __name__ == "__main__":
    main()
