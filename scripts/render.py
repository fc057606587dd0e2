#!/usr/bin/python3
"""Render the frames of millsim runs: the vial in its moving pose, balls coloured by speed (or
by the energy they dissipated since the previous frame), impacts since the previous frame
flashed at their contact points, sized by their dissipated energy; and a heat map of the wall
impacts on the unrolled side wall and the two caps, coloured by dissipated power per area.

Usage (normally through `millsim render`):
  /usr/bin/python3 scripts/render.py RUN.h5 [RUN2.h5 ...] -o movie.gif|movie.mp4|frames/ [--from S]
                                     [--to S] [--color speed|impact_energy] [--frame lab|vial]
                                     [--heatmap FILE.png]
Several runs are drawn side by side (e.g. the two engines on the same scene), on one colour
scale; their heat maps share one colour scale too, so side by side they compare. The axes are
fitted to the vial: in the lab frame to the box it sweeps, in the vial frame (--frame vial: the
balls as seen from the vial, which stands still) to the cavity. Needs the runs' /frames
(millsim run --frames-every S).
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
        # The same in the vial's body frame: x_body = Q^T (x - c) (rot is Q, body -> lab).
        self.x_body = np.einsum("kji,knj->kni", self.rot, self.x - self.centre[:, None, :])
        self.v_body = np.einsum("kji,knj->kni", self.rot, self.v)  # directions only: the frame's own motion is not removed
        self.mesh_body = np.einsum("kji,knj->kni", self.rot, self.mesh - self.centre[:, None, :])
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
    vial_frame = args.frame == "vial"
    for ax, run in zip(axes, runs):
        ax.cla()
        k = k_of(run, t)
        draw_vial(ax, run.mesh_body[k] if vial_frame else run.mesh[k], run.segments)
        x = run.x_body[k] if vial_frame else run.x[k]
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
        # Ball size in points^2 from its diameter against the largest axis span (roughly to scale).
        span_mm = max(hi - lo for lo, hi in limits)
        size = (run.diameter * 1e3 / span_mm * 300) ** 2
        ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, x[:, 2] * 1e3, c=c, cmap="viridis", norm=norm, s=size,
                   depthshade=False, edgecolors="k", linewidths=0.2, alpha=0.85)
        if sl.stop > sl.start:  # impacts since the previous frame, at their contact points (this frame's pose)
            body = run.ibody[sl]
            p = body if vial_frame else run.centre[k] + body @ run.rot[k].T
            e = np.maximum(run.ie[sl], 1e-12)
            ax.scatter(p[:, 0] * 1e3, p[:, 1] * 1e3, p[:, 2] * 1e3, marker="*", color="red", edgecolors="k",
                       linewidths=0.3, s=10 + 9 * np.clip(np.log10(e) + 9, 0, 8), alpha=0.8, depthshade=False, zorder=10)
        for (lo, hi), setlim in zip(limits, (ax.set_xlim, ax.set_ylim, ax.set_zlim)):
            setlim(lo, hi)
        ax.set_box_aspect(tuple(hi - lo for lo, hi in limits))
        axis = "body " if vial_frame else ""
        ax.set_xlabel(f"{axis}x [mm]")
        ax.set_ylabel(f"{axis}y [mm]")
        ax.set_zlabel(f"{axis}z [mm]" + (" (vial axis)" if vial_frame else ""))
        frame = "seen from the vial" if vial_frame else "lab frame"
        ax.set_title(f"{run.engine} engine, {frame}, t = {run.t[k]:.4f} s\n{sl.stop - sl.start} impacts since the last "
                     f"frame (red stars, sized by energy)", fontsize=9)


def wall_power(run):
    """The run's dissipated power per wall area [W/m^2]: the side wall unrolled, the two caps."""
    with h5py.File(run.path, "r") as f:
        scene = tomllib.loads(f.attrs["scene_toml"].decode() if isinstance(f.attrs["scene_toml"], bytes)
                              else f.attrs["scene_toml"])
    R = scene["vial"]["diameter_mm"] / 2
    L = scene["vial"]["length_mm"]
    window = (run.it.max() - run.it.min()) if len(run.it) > 1 else 1.0
    side = run.ikind == 1
    phi = np.arctan2(run.ibody[side, 1], run.ibody[side, 0])
    z = run.ibody[side, 2] * 1e3
    h, ue, ze = np.histogram2d(R * phi, z, bins=[48, 36], range=[[-np.pi * R, np.pi * R], [-L / 2, L / 2]],
                               weights=run.ie[side])
    p = h / ((ue[1] - ue[0]) * (ze[1] - ze[0]) * 1e-6) / window
    caps = []
    for sign in (-1, 1):
        cap = (run.ikind == 2) & (np.sign(run.ibody[:, 2]) == sign)
        h2, xe, ye = np.histogram2d(run.ibody[cap, 0] * 1e3, run.ibody[cap, 1] * 1e3, bins=24,
                                    range=[[-R, R], [-R, R]], weights=run.ie[cap])
        caps.append((h2 / ((xe[1] - xe[0]) * (ye[1] - ye[0]) * 1e-6) / window, xe, ye))
    return R, (p, ue, ze), caps


def heatmap(runs, path):
    maps = [wall_power(run) for run in runs]
    # One colour scale for every map of the command, so that side by side they compare.
    positive = np.concatenate([m[1][0][m[1][0] > 0].ravel() for m in maps] +
                              [c[0][c[0] > 0].ravel() for m in maps for c in m[2]])
    norm = colors.LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else colors.Normalize(0, 1)
    fig, axes = plt.subplots(len(runs), 3, figsize=(13, 3.8 * len(runs)), squeeze=False, layout="constrained",
                             gridspec_kw={"width_ratios": [2.2, 1, 1]})
    for n_row, (row, run, (R, (p, ue, ze), caps)) in enumerate(zip(axes, runs, maps)):
        im = row[0].pcolormesh(ue, ze, p.T, norm=norm, cmap="inferno", shading="flat")
        row[0].set_xlabel("around the side wall, R·φ [mm]")
        row[0].set_ylabel("along the axis, z [mm]")
        row[0].set_title(f"{run.engine}: side wall (unrolled)", fontsize=9)
        if n_row == 0:
            fig.colorbar(im, ax=axes.ravel().tolist(), label="dissipated power per area [W/m²] (one scale for all maps)",
                         shrink=0.8)
        for ax, (pc, xe, ye), name in zip(row[1:], caps, ("cap −a (z < 0)", "cap +a (z > 0)")):
            ax.pcolormesh(xe, ye, pc.T, norm=norm, cmap="inferno", shading="flat")
            ax.add_patch(plt.Circle((0, 0), R, fill=False, color="0.5"))
            ax.set_aspect("equal")
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
            ax.set_title(f"{run.engine}: {name}", fontsize=9)
    fig.suptitle("Where the balls dissipate energy on the vial (impacts in the run's log)", fontsize=10)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--from", dest="t_from", type=float, default=None)
    ap.add_argument("--to", dest="t_to", type=float, default=None)
    ap.add_argument("--color", choices=["speed", "impact_energy"], default="speed")
    ap.add_argument("--heatmap", default=None)
    ap.add_argument("--frame", choices=["lab", "vial"], default="lab")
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

    # Axes fitted to the vial: the box its mesh sweeps (lab) or the cavity (vial frame), with a
    # margin of a ball diameter; each axis its own range, drawn to scale.
    allmesh = np.concatenate([(r.mesh_body if args.frame == "vial" else r.mesh).reshape(-1, 3) for r in runs]) * 1e3
    pad = max(r.diameter for r in runs) * 1e3
    limits = [(allmesh[:, a].min() - pad, allmesh[:, a].max() + pad) for a in range(3)]
    if args.color == "speed":
        vmax = max(np.linalg.norm(r.v, axis=2).max() for r in runs)
        norm = colors.Normalize(vmin=0, vmax=vmax)
        label = "ball speed [m/s]"
    else:
        norm = colors.LogNorm(vmin=1e-9, vmax=max([r.ie.max() for r in runs if len(r.ie)] + [1e-6]))
        label = "energy dissipated since the last frame [J]"
    fig = plt.figure(figsize=(5.6 * len(runs) + 1.0, 5.2))
    axes = [fig.add_subplot(1, len(runs), i + 1, projection="3d") for i in range(len(runs))]
    fig.subplots_adjust(left=0.0, right=0.9, bottom=0.02, top=0.95, wspace=0.0)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=axes, shrink=0.6, pad=0.1, label=label)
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
