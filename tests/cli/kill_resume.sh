#!/usr/bin/env bash
# Kill and resume. For each engine: one uninterrupted reference run, then runs with
# --checkpoint-every killed by SIGKILL at random moments (and one stopped by SIGINT), each
# resumed with `millsim run --resume`. Every resumed file must equal the reference bit for bit:
# impacts, summary (wall time aside), series, spectra and frames. After each SIGKILL the file
# must open in h5py (SWMR) with every impact up to the last flush, identical to the reference's
# first impacts. Also: resuming with another scene or from another version is refused.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/kill_resume
rm -rf "$out"
mkdir -p "$out"
scene=$src/configs/spex8000.toml
trials=${MILLSIM_KILL_TRIALS:-4}
light=${MILLSIM_KILL_LIGHT:-0}  # 1 (the sanitizer build, 10-50x slower): shorter runs
seed=${MILLSIM_KILL_SEED:-$RANDOM}
echo "kill points drawn with seed $seed ($trials per engine; MILLSIM_KILL_SEED to repeat)"

same_as_reference() {  # reference.h5 resumed.h5
  "$py" - "$1" "$2" <<'PY'
import sys, h5py
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
assert a["impacts"][:].tobytes() == b["impacts"][:].tobytes(), ("impacts differ", a["impacts"].shape, b["impacts"].shape)
for k in a["summary"]:
    if k != "wall_time_s":
        assert a["summary"][k][()] == b["summary"][k][()] or (a["summary"][k][()] != a["summary"][k][()]), ("summary", k)
assert set(a["summary"]) == set(b["summary"]), "summary keys differ"
for g in ["series", "spectra/energy", "spectra/angle", "frames"]:
    if g in a:
        for k in a[g]:
            assert a[g][k][:].tobytes() == b[g][k][:].tobytes(), ("differs", g, k)
print(f"    identical: {a['impacts'].shape[0]} impacts, summary, series, spectra" + (", frames" if "frames" in a else ""))
PY
}

killed_file_readable() {  # reference.h5 killed.h5 checkpoint.h5
  "$py" - "$1" "$2" "$3" <<'PY'
import shutil, subprocess, sys, h5py
ref = h5py.File(sys.argv[1], "r")["impacts"]
how = "in SWMR mode"
try:
    with h5py.File(sys.argv[2], "r", swmr=True) as f:   # the writer died in SWMR mode
        imp = f["impacts"][:]
except OSError as e:
    # The writer died after streaming, while writing the summary: the file is marked open for
    # writing outside SWMR mode; its copy, the mark cleared, reads (docs/usage.md, crash safety).
    assert "not already open for SWMR writing" in str(e), str(e)
    copy = sys.argv[2] + ".cleared.h5"
    shutil.copy(sys.argv[2], copy)
    subprocess.run(["h5clear", "-s", copy], check=True)
    with h5py.File(copy, "r") as f:
        imp = f["impacts"][:]
    how = "while writing its summary (read after h5clear -s)"
n_ckpt = int(h5py.File(sys.argv[3], "r").attrs["impacts_in_file"])
assert len(imp) >= n_ckpt, (len(imp), n_ckpt)
assert imp.tobytes() == ref[:len(imp)].tobytes(), "the flushed impacts are not the reference's first ones"
print(f"    after SIGKILL {how}: {len(imp)} impacts readable (checkpoint holds {n_ckpt}), identical to the reference's first")
PY
}

for engine in soft event; do
  if [ "$engine" = soft ]; then args=(--duration 0.3 --warmup 0.1); every=0.02; else args=(--duration 3 --warmup 0.2 --frames-every 0.05); every=0.1; fi
  if [ "$light" = 1 ]; then
    if [ "$engine" = soft ]; then args=(--duration 0.12 --warmup 0.05); every=0.01; else args=(--duration 0.8 --warmup 0.2 --frames-every 0.05); every=0.05; fi
  fi
  start=$(date +%s.%N)
  "$millsim" run "$scene" --engine $engine "${args[@]}" --quiet -o "$out/${engine}_ref.h5"
  wall=$("$py" -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$start" "$(date +%s.%N)")
  echo "$engine: reference run $wall s"
  done_trials=0
  attempt=0
  while [ "$done_trials" -lt "$trials" ]; do
    attempt=$((attempt + 1))
    [ "$attempt" -le $((trials * 4)) ] || { echo "too many kills before the first checkpoint"; exit 1; }
    t_kill=$("$py" -c "import random, sys; random.seed(int(sys.argv[1]) * 100 + int(sys.argv[2])); print(round(random.uniform(0.15, 0.85) * float(sys.argv[3]), 3))" "$seed" "$attempt" "$wall")
    f=$out/${engine}_$attempt.h5
    "$millsim" run "$scene" --engine $engine "${args[@]}" --quiet --checkpoint-every $every -o "$f" &
    pid=$!
    sleep "$t_kill"
    kill -KILL $pid 2>/dev/null || true
    wait $pid 2>/dev/null || true
    ckpt=${f%.h5}.checkpoint.h5
    if [ ! -f "$ckpt" ]; then  # killed before the first checkpoint: nothing to resume, and it says so
      if "$millsim" run --resume "$f" --quiet 2> "$out/err"; then echo "resume without a checkpoint succeeded"; exit 1; fi
      # killed before the run file existed (a slow start on a loaded machine): the file is named as missing
      if [ -f "$f" ]; then grep -q "no checkpoint" "$out/err"; else grep -q "does not exist" "$out/err"; fi || { cat "$out/err"; exit 1; }
      continue
    fi
    t_ckpt=$("$py" -c "import h5py, sys; print(h5py.File(sys.argv[1], 'r').attrs['time_s'])" "$ckpt")
    echo "  SIGKILL at $t_kill s wall, last checkpoint at t = $t_ckpt s"
    if "$py" -c "import h5py, sys; sys.exit(0 if 'summary' in h5py.File(sys.argv[1], 'r', swmr=True) else 1)" "$f" 2>/dev/null; then
      echo "    (the run had finished before the kill)"
    else
      killed_file_readable "$out/${engine}_ref.h5" "$f" "$ckpt"
    fi
    "$millsim" run --resume "$f" --quiet
    same_as_reference "$out/${engine}_ref.h5" "$f"
    done_trials=$((done_trials + 1))
  done

  # SIGINT: the run stops, writes a checkpoint and a summary, says how to resume. It is sent once
  # a checkpoint past the warm-up exists, with the run stopped (SIGSTOP) while that is looked at,
  # so it always lands in the measured window: a fixed delay could come after the end on a
  # loaded machine.
  f=$out/${engine}_int.h5
  "$millsim" run "$scene" --engine $engine "${args[@]}" --quiet --checkpoint-every $every -o "$f" 2> "$out/err" &
  pid=$!
  PYTHONPATH="$src/tests/cli" "$py" - "$pid" "${f%.h5}.checkpoint.h5" "${args[3]}" <<'PY'
import os, signal, sys, h5py
from signal_when import signal_when
pid, ckpt, warmup = int(sys.argv[1]), sys.argv[2], float(sys.argv[3])
def ready():
    if not os.path.exists(ckpt):
        return False
    with h5py.File(ckpt, "r") as c:
        return float(c.attrs["time_s"]) > warmup
signal_when(pid, ready, signal.SIGINT, "a checkpoint past the warm-up")
PY
  set +e
  wait $pid
  rc=$?
  set -e
  test "$rc" -eq 130 || { echo "SIGINT: exit $rc, expected 130"; cat "$out/err"; exit 1; }
  grep -q "To finish the run: millsim run --resume $f" "$out/err"
  cp "$f" "$out/${engine}_int_stopped.h5"  # kept for the refusals below: a finished run removes its checkpoint
  cp "${f%.h5}.checkpoint.h5" "$out/${engine}_int_stopped.checkpoint.h5"
  echo "  SIGINT: stopped $(grep -o 'at t = [0-9.e-]* s' "$out/err" | head -1)"
  "$millsim" run --resume "$f" --quiet
  same_as_reference "$out/${engine}_ref.h5" "$f"
done

# A finished run removed its checkpoint; resuming it says so.
if "$millsim" run --resume "$out/event_int.h5" --quiet 2> "$out/err"; then echo "resumed a finished run"; exit 1; fi
grep -q "a run that finished removes its checkpoint" "$out/err" || { cat "$out/err"; exit 1; }
# Refusals, on the stopped event run's file and checkpoint.
cp "$out/event_int_stopped.h5" "$out/x.h5"
cp "$out/event_int_stopped.checkpoint.h5" "$out/x.checkpoint.h5"
if "$millsim" run "$scene" --resume "$out/x.h5" --set material.friction=0.1 --quiet 2> "$out/err"; then
  echo "resume with another scene succeeded"; exit 1
fi
grep -q "is not the scene of the checkpoint: checkpoint 'friction = 0.4', now 'friction = 0.1'" "$out/err" \
  || { cat "$out/err"; exit 1; }
"$py" -c "import h5py, sys; f = h5py.File(sys.argv[1], 'r+'); f.attrs['millsim_version'] = '0.0.0'" "$out/x.checkpoint.h5"
if "$millsim" run --resume "$out/x.h5" --quiet 2> "$out/err"; then echo "resume from another version succeeded"; exit 1; fi
grep -q "written by millsim 0.0.0, this is millsim" "$out/err" || { cat "$out/err"; exit 1; }
echo "refused: another scene, another version"
