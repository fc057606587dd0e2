#!/usr/bin/env bash
# `millsim compare` killed mid-study: finished cells are kept, the cell that was running
# resumes from its checkpoint, and every record, series and impact table equals an uninterrupted
# study's. $3 = keep: the cells keep their impact tables (--keep-impacts); drop (the default
# study): they do not, and a later --keep-impacts runs the cells again to store them.
. "$(dirname "$0")/common.sh"
millsim=$1
mode=${3:-keep}
keep=()
[ "$mode" = keep ] && keep=(--keep-impacts)
out=$2/compare_resume_$mode
rm -rf "$out"
mkdir -p "$out"
cat > "$out/study.toml" <<TOML
[study]
name = "resume"
engines = ["soft", "event"]
diameters_mm = [4.76]
total_masses_g = [10.0, 25.0]
duration_s = 0.3
warmup_s = 0.1
checkpoint_every_s = 0.02
[[study.reading]]
name = "horizontal"
scene = "$src/configs/spex8000.toml"
TOML
"$millsim" compare "$out/study.toml" -o "$out/a" --jobs 1 --no-plots --quiet "${keep[@]}"
"$millsim" compare "$out/study.toml" -o "$out/b" --jobs 1 --no-plots --quiet "${keep[@]}" &
pid=$!
# Kill once the first cell is done and a cell still running has a checkpoint past t = 0.1 s (the
# study stopped while that is looked at: tests/cli/signal_when.py).
PYTHONPATH="$src/tests/cli" "$py" - "$out/b/cells" "$pid" <<'PY'
import glob, os, signal, sys, h5py
from signal_when import signal_when
cells, pid = sys.argv[1], int(sys.argv[2])
def ready():
    ck = []
    for p in glob.glob(cells + "/*.checkpoint.h5"):
        if not os.path.exists(p[:-len(".checkpoint.h5")] + ".toml"):
            with h5py.File(p, "r") as f:
                ck.append(float(f.attrs["time_s"]))
    return bool(glob.glob(cells + "/*.toml")) and bool(ck) and max(ck) > 0.1
signal_when(pid, ready, signal.SIGKILL, "a finished cell and a running one's checkpoint past t = 0.1 s")
PY
wait $pid 2>/dev/null || true
n_done=$(ls "$out/b/cells/"*.toml 2>/dev/null | wc -l)
n_ckpt=$(ls "$out/b/cells/"*.checkpoint.h5 2>/dev/null | wc -l)
echo "killed with $n_done cell(s) finished and $n_ckpt checkpoint(s)"
test "$n_ckpt" -ge 1
# A kill between writing a cell's record and removing its checkpoint leaves a stale checkpoint
# beside the record; the study started again removes it (checked at the end).
first=$(ls "$out/b/cells/"*.toml | head -1)
cp "$(ls "$out/b/cells/"*.checkpoint.h5 | head -1)" "${first%.toml}.checkpoint.h5"
"$millsim" compare "$out/study.toml" -o "$out/b" --jobs 1 --no-plots "${keep[@]}" 2> "$out/err"
grep -q "$n_done reused" "$out/err" && grep -q "resumed at t = " "$out/err" || { cat "$out/err"; exit 1; }
grep "resumed at" "$out/err"
"$py" - "$out/a/cells" "$out/b/cells" "$mode" <<'PY'
import glob, os, sys, tomllib, h5py
a_dir, b_dir, mode = sys.argv[1], sys.argv[2], sys.argv[3]
records = sorted(os.path.basename(p) for p in glob.glob(a_dir + "/*.toml"))
assert records == sorted(os.path.basename(p) for p in glob.glob(b_dir + "/*.toml")), "different cells"
assert not glob.glob(b_dir + "/*.checkpoint.h5"), "a finished cell kept its checkpoint"
for name in records:
    ra, rb = (tomllib.load(open(os.path.join(d, name), "rb")) for d in (a_dir, b_dir))
    sa, sb = ra["summary"], rb["summary"]
    for k in sa:
        if k != "wall_time_s":
            assert sa[k] == sb[k] or sa[k] != sa[k], (name, k, sa[k], sb[k])
    assert ra["impacts_kept"] == (mode == "keep") == rb["impacts_kept"], (name, ra["impacts_kept"])
    h5 = name[:-5] + ".h5"
    fa, fb = (h5py.File(os.path.join(d, h5), "r") for d in (a_dir, b_dir))
    ia, ib = fa["impacts"][:], fb["impacts"][:]
    assert ia.tobytes() == ib.tobytes(), (name, len(ia), len(ib))
    assert (len(ia) > 0) == (mode == "keep"), (name, len(ia))
    assert fa.attrs["impacts_kept"] == (mode == "keep"), name
    for col in fa["series"]:
        assert fa["series"][col][:].tobytes() == fb["series"][col][:].tobytes(), (name, col)
print(f"{len(records)} cells identical to the uninterrupted study (summaries, series and impacts, impact tables {mode == 'keep' and 'kept' or 'dropped'})")
PY
if [ "$mode" = drop ]; then
  # The Python reader says why a cell's impact table is empty, and still reads its summary.
  PYTHONPATH="$src/python" "$py" - "$(ls "$out/b/cells/"*.h5 | head -1)" <<'PY'
import sys, millsim
run = millsim.open(sys.argv[1])
assert run.summary["E_d_W"] > 0
try:
    run.impacts()
    raise SystemExit("impacts() read a table that was not stored")
except ValueError as e:
    assert "--keep-impacts" in str(e), e
print("the reader refuses the dropped impact table with the reason")
PY
  # Asked for the impact tables, the study runs its cells again (none reused) and stores them.
  "$millsim" compare "$out/study.toml" -o "$out/b" --jobs 1 --no-plots --keep-impacts 2> "$out/err2"
  grep -q ", 0 reused" "$out/err2" || { cat "$out/err2"; exit 1; }
  "$py" - "$out/a/cells" "$out/b/cells" <<'PY'
import glob, os, sys, tomllib, h5py
a_dir, b_dir = sys.argv[1], sys.argv[2]
for p in glob.glob(b_dir + "/*.toml"):
    rb = tomllib.load(open(p, "rb"))
    ra = tomllib.load(open(os.path.join(a_dir, os.path.basename(p)), "rb"))
    assert rb["impacts_kept"] and ra["summary"]["impacts"] == rb["summary"]["impacts"], p
    with h5py.File(p[:-5] + ".h5", "r") as f:
        n = len(f["impacts"])
        assert n >= rb["summary"]["impacts"] > 0, (p, n)
print("--keep-impacts after a study without them: every cell run again with its impact table")
PY
fi
