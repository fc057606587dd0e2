#!/usr/bin/env bash
# A full disk: a folder with too little room is refused before the run; a disk that
# fills during the run stops it with a clear message, and the impacts up to the last flush and
# the last checkpoint survive. Needs a small tmpfs (root and mount rights); without them the
# test reports itself skipped (exit 77) rather than passing.
. "$(dirname "$0")/common.sh"
millsim=$1
work=$2/disk_full
spex=$src/configs/spex8000.toml
mkdir -p "$work/small" "$work/full"
cleanup() { umount "$work/small" 2>/dev/null || true; umount "$work/full" 2>/dev/null || true; }
trap cleanup EXIT
if ! mount -t tmpfs -o size=8m tmpfs "$work/small" 2>/dev/null || ! mount -t tmpfs -o size=72m tmpfs "$work/full" 2>/dev/null; then
  echo "skipped: cannot mount a tmpfs here (needs root and mount rights)"
  exit 77
fi
# 8 MiB free: refused at once, and no file is left behind.
if "$millsim" run "$spex" -o "$work/small/run.h5" --quiet 2> "$work/err"; then echo "a run into 8 MiB started"; exit 1; fi
grep -q "only [0-9] MiB free in $work/small; a run needs room for its impact table (at least 64 MiB free)" "$work/err" || { cat "$work/err"; exit 1; }
test ! -e "$work/small/run.h5"
# 72 MiB: the run starts and the disk fills under it (924 balls, event engine: ~1 MB of impacts per 0.01 s).
set +e
"$millsim" run "$spex" --engine event --set balls.diameter_mm=2.36 --set balls.total_mass_g=50 --duration 30 \
  --checkpoint-every 0.05 -o "$work/full/run.h5" --quiet 2> "$work/err"
rc=$?
set -e
test "$rc" -eq 1 || { echo "exit $rc, expected 1"; cat "$work/err"; exit 1; }
grep -q "(is the disk full?)" "$work/err" || { cat "$work/err"; exit 1; }
grep -q "the last checkpoint (t = .* s) is in $work/full/run.checkpoint.h5" "$work/err" || { cat "$work/err"; exit 1; }
grep -q "holds the impacts up to the last flush (read it with h5py's swmr=True" "$work/err" || { cat "$work/err"; exit 1; }
"$py" - "$work/full/run.h5" "$work/full/run.checkpoint.h5" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r", swmr=True) as f:
    imp = f["impacts"][:]
n, t = len(imp), imp["t"][-1]
assert (imp["t"] > 0).all(), f"{(imp['t'] <= 0).sum()} rows of fill values where the disk filled"
c = h5py.File(sys.argv[2], "r")
assert n >= c.attrs["impacts_in_file"] > 0, (n, c.attrs["impacts_in_file"])
print(f"disk full at t = {t:.3f} s: {n} impacts readable, checkpoint at t = {c.attrs['time_s']:.3f} s with {c.attrs['impacts_in_file']}")
PY
