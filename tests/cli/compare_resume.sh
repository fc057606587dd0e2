#!/usr/bin/env bash
# `millsim compare` killed mid-study: finished cells are kept, the cell that was running
# resumes from its checkpoint, and every record and impact table equals an uninterrupted study's.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/compare_resume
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
"$millsim" compare "$out/study.toml" -o "$out/a" --jobs 1 --no-plots --quiet
"$millsim" compare "$out/study.toml" -o "$out/b" --jobs 1 --no-plots --quiet &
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
"$millsim" compare "$out/study.toml" -o "$out/b" --jobs 1 --no-plots 2> "$out/err"
grep -q "$n_done reused" "$out/err" && grep -q "resumed at t = " "$out/err" || { cat "$out/err"; exit 1; }
grep "resumed at" "$out/err"
"$py" - "$out/a/cells" "$out/b/cells" <<'PY'
import glob, os, sys, tomllib, h5py
a_dir, b_dir = sys.argv[1], sys.argv[2]
records = sorted(os.path.basename(p) for p in glob.glob(a_dir + "/*.toml"))
assert records == sorted(os.path.basename(p) for p in glob.glob(b_dir + "/*.toml")), "different cells"
assert not glob.glob(b_dir + "/*.checkpoint.h5"), "a finished cell kept its checkpoint"
for name in records:
    ra, rb = (tomllib.load(open(os.path.join(d, name), "rb")) for d in (a_dir, b_dir))
    sa, sb = ra["summary"], rb["summary"]
    for k in sa:
        if k != "wall_time_s":
            assert sa[k] == sb[k] or sa[k] != sa[k], (name, k, sa[k], sb[k])
    h5 = name[:-5] + ".h5"
    ia = h5py.File(os.path.join(a_dir, h5), "r")["impacts"][:]
    ib = h5py.File(os.path.join(b_dir, h5), "r")["impacts"][:]
    assert ia.tobytes() == ib.tobytes(), (name, len(ia), len(ib))
print(f"{len(records)} cells identical to the uninterrupted study (summaries and impacts)")
PY
