#!/usr/bin/env bash
# `millsim info` reports what the run file holds (its E_d and error are the summary's, to the
# 4 digits printed), says when a run did not finish, and refuses a file that is not a run file
# with one line and exit 2; `millsim check` prints the resolved scene and each engine's verdict
# and cost (exit 0), or exit 2 for a load no engine can place; `run --list-scenes` lists every
# shipped scene and study.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/info_check
rm -rf "$out"
mkdir -p "$out"
"$millsim" run "$src/configs/spex8000.toml" --engine event --duration 0.1 --warmup 0.02 --quiet -o "$out/run.h5"
"$millsim" info "$out/run.h5" > "$out/info.txt"
"$py" - "$out/run.h5" "$out/info.txt" <<'PY'
import re, sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    s = f["summary"]
    e, err, n = s["E_d_W"][()], s["E_d_stderr_W"][()], f["impacts"].shape[0]
    assert f.attrs["millsim_commit"] and f.attrs["compiler"], "commit and compiler attributes"
    assert s["E_d_W"].attrs["units"] in ("W", b"W") and f["impacts"].attrs["units"].shape[0] == len(f["impacts"].dtype.names)
text = open(sys.argv[2]).read()
m = re.search(r"E_d = (\S+) ± (\S+) W", text)
assert m, text
assert float(m.group(1)) == float(f"{e:.4g}") and float(m.group(2)) == float(f"{err:.4g}"), (m.groups(), e, err)
assert f"the file holds {n} impacts" in text, text
assert "ledger over the window" in text and "residual" in text
print("info ok: E_d", m.group(1), "±", m.group(2), "W")
PY
# A run file without a summary (as a killed run leaves it): said so, exit 0.
"$py" - "$out/run.h5" "$out/unfinished.h5" <<'PY'
import shutil, sys
import h5py
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "a") as f:
    del f["summary"]
PY
"$millsim" info "$out/unfinished.h5" | grep -q "no summary: the run did not finish"
# Not a run file: one line, exit 2.
echo "not hdf5" > "$out/junk.h5"
set +e
"$millsim" info "$out/junk.h5" > /dev/null 2> "$out/err.txt"
rc=$?
set -e
test $rc -eq 2
test "$(wc -l < "$out/err.txt")" -eq 1
grep -q "junk.h5: cannot open the run file" "$out/err.txt"
# check: the resolved scene, both engines can run it, with a cost.
"$millsim" check "$src/configs/spex8000.toml" --duration 0.05 --warmup 0.01 > "$out/check.txt"
grep -q "^diameter_mm = 4.76" "$out/check.txt"
test "$(grep -c "can run it; 56 balls, 0.05 s simulated, about" "$out/check.txt")" -eq 2
set +e
"$millsim" check "$src/configs/spex8000.toml" --set balls.total_mass_g=400 > "$out/check2.txt" 2>&1
rc=$?
set -e
test $rc -eq 2
test "$(grep -c "cannot run it: .*cannot be placed without overlap" "$out/check2.txt")" -eq 2
# The shipped scenes: every .toml in configs/, each once.
"$millsim" run --list-scenes > "$out/list.txt"
for f in "$src"/configs/*.toml; do grep -q "^  $(basename "$f") " "$out/list.txt"; done
grep -q "paper_study.toml *study" "$out/list.txt"
echo "info, check and list-scenes ok"
