#!/usr/bin/env bash
# Bad input from the command line: one clear message on stderr and a non-zero exit, never a crash.
set -uo pipefail
millsim=$1
out=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$out"
fail=0
expect() {  # expect CODE "message part" -- command...
  local code=$1 part=$2
  shift 3
  local err
  err=$("$@" 2>&1 >/dev/null)
  local rc=$?
  if [[ $rc -ne $code || "$err" != *"$part"* ]]; then
    echo "FAIL: '$*' exited $rc (want $code), stderr: $err (want: $part)"
    fail=1
  fi
}
expect 2 "material.restitution must be in (0, 1]" -- "$millsim" run "$src/configs/spex8000.toml" --set material.restitution=0 -o "$out/x.h5"
expect 2 "did you mean balls.diameter_mm?" -- "$millsim" run "$src/configs/spex8000.toml" --set balls.diametr_mm=3 -o "$out/x.h5"
expect 2 "must be longer than run.warmup_s" -- "$millsim" run "$src/configs/spex8000.toml" --duration 0.05 --warmup 0.1 -o "$out/x.h5"
expect 2 "% of the vial volume" -- "$millsim" run "$src/configs/spex8000.toml" --set balls.total_mass_g=400 -o "$out/x.h5"
expect 1 "cannot create the output folder /proc/millsim" -- "$millsim" run "$src/configs/binary_head_on.toml" -o /proc/millsim/x.h5
expect 1 "cannot create the output file" -- "$millsim" run "$src/configs/binary_head_on.toml" -o /proc/x.h5
expect 1 "unknown engine 'hard'" -- "$millsim" run "$src/configs/binary_head_on.toml" --engine hard -o "$out/x.h5"
printf '[balls]\ndiameter_mm = 3\ncount = "many"\n' > "$out/bad.toml"
expect 2 "bad.toml:3: balls.count must be a whole number" -- "$millsim" run "$out/bad.toml" -o "$out/x.h5"
[[ $fail -eq 0 ]] && echo "bad input messages: ok"
exit $fail
