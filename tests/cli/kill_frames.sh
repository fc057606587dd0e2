#!/usr/bin/env bash
# Kills aimed at the frames: an event run of 2 s (simulated) writing frames every 0.005 s and a
# checkpoint every 0.05 s, killed by SIGKILL 24 times, at points spread over its first second (the
# k-th once the checkpoint passes 0.05 + 0.9 k / 24 s, then after k mod 6 x 7 ms of wall time,
# so the kills fall at every phase between two checkpoints, inside frame writes too). The second
# second is room for the delay: the event engine runs a simulated second in about 0.15 s here, so
# 35 ms of delay reach 0.2 s past the checkpoint, and with a 1 s run the last kills landed after
# its end. Each killed
# run is resumed with `millsim run --resume` and must equal the uninterrupted run bit for bit:
# impacts, frames, series, spectra and summary (wall time aside).
#   tests/cli/kill_frames.sh build/millsim out
# /frames is allocated for the whole run at its first frame (a fixed chunk index written once),
# so a kill never meets a half-written frames index. Run 100 times in a loop (2026-12-15): 100 of
# 100 passed. MILLSIM_FRAME_KILLS sets the number of kills (4 under the sanitizer build).
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/kill_frames
rm -rf "$out"
mkdir -p "$out"
kills=${MILLSIM_FRAME_KILLS:-24}
"$py" - "$millsim" "$src/configs/spex8000.toml" "$out" "$kills" "$src/tests/cli" <<'PY'
import os, signal, subprocess, sys, time
millsim, scene, out, kills = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
sys.path.insert(0, sys.argv[5])
import h5py
from signal_when import finished

args = [millsim, "run", scene, "--engine", "event", "--duration", "2.0", "--warmup", "0.1", "--frames-every", "0.005", "--quiet"]
ref = os.path.join(out, "ref.h5")
subprocess.run(args + ["-o", ref], check=True)

def same(a_path, b_path):
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        assert a["impacts"][()].tobytes() == b["impacts"][()].tobytes(), "impacts differ"
        for g in ("frames", "series", "spectra/energy", "spectra/angle"):
            for k in a[g]:
                assert a[g][k][()].tobytes() == b[g][k][()].tobytes(), f"{g}/{k} differs"
        assert set(a["summary"]) == set(b["summary"]), "summary keys differ"
        for k in a["summary"]:
            x, y = a["summary"][k][()], b["summary"][k][()]
            assert k == "wall_time_s" or x == y or x != x, f"summary {k} differs"
        return a["frames/time_s"].shape[0]

def checkpoint_time(path):
    try:
        with h5py.File(path, "r") as c:
            return float(c.attrs["time_s"])
    except OSError:  # not there yet, or being replaced
        return -1.0

resumed = 0
for k in range(kills):
    target = 0.05 + 0.9 * k / kills
    delay = (k % 6) * 0.007
    f = os.path.join(out, f"run_{k}.h5")
    ckpt = f[:-3] + ".checkpoint.h5"
    p = subprocess.Popen(args + ["--checkpoint-every", "0.05", "-o", f])
    while True:  # stopped while its checkpoint is read, so the state seen is the state it is in
        time.sleep(0.002)
        if finished(p.pid):
            break
        os.kill(p.pid, signal.SIGSTOP)
        reached = checkpoint_time(ckpt) >= target
        os.kill(p.pid, signal.SIGCONT)
        if reached:
            break
    time.sleep(delay)
    p.send_signal(signal.SIGKILL)
    p.wait()
    if not os.path.exists(ckpt):
        print(f"  kill {k}: the run had finished (no checkpoint left); nothing to resume")
        continue
    t_ckpt = checkpoint_time(ckpt)
    subprocess.run([millsim, "run", "--resume", f, "--quiet"], check=True)
    frames = same(ref, f)
    resumed += 1
    print(f"  kill {k}: after the checkpoint at t = {t_ckpt:.3f} s (+{delay * 1e3:.0f} ms): resumed, identical ({frames} frames)")
print(f"{resumed} of {kills} kills resumed to the uninterrupted run, bit for bit")
assert resumed >= kills - 2, "too many kills landed after the run's end"
PY
