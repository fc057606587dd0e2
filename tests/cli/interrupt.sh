#!/usr/bin/env bash
# SIGINT and SIGTERM during `millsim run`: the run stops at its next sample point, writes the
# summary over the window simulated so far, keeps every impact, and exits 128 + the signal.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/interrupt
rm -rf "$out"
mkdir -p "$out"
check() {  # engine signal expected-exit-code
  "$millsim" run "$src/configs/spex8000.toml" --engine "$1" --duration 1000 --warmup 0.1 --quiet \
    -o "$out/$1.h5" 2> "$out/$1.err" &
  pid=$!
  # wait until the flushed impacts reach 0.4 s (five motion periods past the warm-up), at most 120 s
  for _ in $(seq 1 240); do
    sleep 0.5
    if "$py" - "$out/$1.h5" 2>/dev/null <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r", swmr=True, locking=False) as f:
    imp = f["impacts"]
    sys.exit(0 if imp.shape[0] > 0 and imp[imp.shape[0] - 1]["t"] > 0.4 else 1)
PY
    then break; fi
  done
  kill -"$2" $pid
  set +e
  wait $pid
  rc=$?
  set -e
  test "$rc" -eq "$3" || { echo "exit code $rc, expected $3"; cat "$out/$1.err"; exit 1; }
  grep -q "stopped by SIG$2 at t = " "$out/$1.err"
  "$py" - "$out/$1.h5" <<'PY'
import math, sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    s = {k: f["summary"][k][()] for k in f["summary"]}
    t = s["interrupted_at_s"]
    assert 0.4 < t < 1000, t
    assert abs(s["measured_s"] - (t - 0.1)) < 1e-9, (s["measured_s"], t)
    assert s["E_d_W"] > 0 and math.isfinite(s["E_d_stderr_W"]), s["E_d_W"]
    imp = f["impacts"][:]
    assert imp["t"].max() <= t
    real = imp["v_n_m_s"] >= s["real_impact_speed_m_s"]  # the summary counts real impacts: approaching that fast or faster
    assert ((imp["t"] >= 0.1) & real).sum() == s["impacts"], (((imp["t"] >= 0.1) & real).sum(), s["impacts"])
print("interrupted cleanly at", t, "s")
PY
}
check soft INT 130
check event TERM 143
