#!/usr/bin/env bash
# Bad input from the command line: one clear message on stderr and a non-zero exit, never a crash.
set -uo pipefail
millsim=$1
out=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$out"
py=/usr/bin/python3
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
# The command line's own errors: one line naming the flag or the file, exit 2 (CLI11's mapped).
spex=$src/configs/spex8000.toml
expect 2 "--engine: hard not in {soft,event,soft_sphere,event_driven}" -- "$millsim" run "$src/configs/binary_head_on.toml" --engine hard -o "$out/x.h5"
expect 2 "scene: File does not exist: nosuch.toml" -- "$millsim" run nosuch.toml
expect 2 "unknown command 'frobnicate': use run, check, info, compare" -- "$millsim" frobnicate
expect 2 "--frames-every: must be a number of seconds > 0 (got 0)" -- "$millsim" run "$spex" --frames-every 0 -o "$out/x.h5"
expect 2 "--simulate: must be a number of seconds > 0 (got 0)" -- "$millsim" bench --simulate 0
expect 2 "--warmup: must be a number of seconds >= 0 (got -1)" -- "$millsim" bench --warmup -1
expect 2 "error: --duration 0.05: run.duration_s = 0.05 s must be longer" -- "$millsim" run "$spex" --duration 0.05 --warmup 0.1 -o "$out/x.h5"
expect 2 "--compress: Value 11 not in range 0 to 9" -- "$millsim" run "$spex" --compress 11 -o "$out/x.h5"
expect 2 "render writes a folder of PNG frames, a .gif or a .mp4, not a .avi file" -- "$millsim" render "$spex" -o "$out/movie.avi"
for cmd in "run nosuch.toml" "frobnicate" "run $spex --engine hard" "run $spex --frames-every 0"; do
  lines=$("$millsim" $cmd 2>&1 >/dev/null | wc -l)
  [ "$lines" -le 3 ] || { echo "FAIL: millsim $cmd printed $lines lines (at most 3)"; fail=1; }
done
printf '[balls]\ndiameter_mm = 3\ncount = "many"\n' > "$out/bad.toml"
expect 2 "bad.toml:3: balls.count must be a whole number" -- "$millsim" run "$out/bad.toml" -o "$out/x.h5"
# Hardened input: files that are not TOML, empty files, huge numbers, NaN and inf,
# negative zero, unicode keys, numbers that overflow once converted, a million-cell study,
# resume files that do not fit.
spex=$src/configs/spex8000.toml
: > "$out/empty.toml"
expect 2 "empty.toml: the [balls] section is missing" -- "$millsim" run "$out/empty.toml" -o "$out/x.h5"
head -c 256 "$millsim" > "$out/binary.toml"
expect 2 "binary.toml:1:" -- "$millsim" run "$out/binary.toml" -o "$out/x.h5"
printf '[balls\ndiameter_mm = 3\n' > "$out/broken.toml"
expect 2 "broken.toml:1:" -- "$millsim" run "$out/broken.toml" -o "$out/x.h5"
expect 2 "material.youngs_modulus_gpa must be a number" -- "$millsim" run "$spex" --set material.youngs_modulus_gpa=1e400 -o "$out/x.h5"
expect 2 "overflows a double once converted to Pa" -- "$millsim" run "$spex" --set material.youngs_modulus_gpa=1e308 -o "$out/x.h5"
expect 2 "must be a finite number, got nan" -- "$millsim" run "$spex" --set material.friction=nan -o "$out/x.h5"
expect 2 "must be a finite number, got inf" -- "$millsim" run "$spex" --set run.duration_s=inf -o "$out/x.h5"
expect 2 "must be a finite number, got -inf" -- "$millsim" run "$spex" --set motion.frequency_hz=-inf -o "$out/x.h5"
expect 2 "vial.diameter_mm must be > 0 (got -0)" -- "$millsim" run "$spex" --set vial.diameter_mm=-0.0 -o "$out/x.h5"
expect 2 "gives a ball mass of 0 kg" -- "$millsim" run "$spex" --set balls.density_kg_m3=1e-320 --set balls.total_mass_g=0.001 -o "$out/x.h5"
expect 2 "vial is larger than 1 km" -- "$millsim" run "$spex" --set vial.diameter_mm=1e300 -o "$out/x.h5"
expect 2 "beyond the 1e7 m/s^2 (1e6 g)" -- "$millsim" run "$spex" --set "gravity.vector_m_s2=[0, 0, -1e308]" -o "$out/x.h5"
expect 2 "beyond the 1e7 m/s^2 (1e6 g) the engines support (amplitude" -- "$millsim" run "$spex" --set motion.frequency_hz=1e6 -o "$out/x.h5"
expect 2 "needs 4.72" -- "$millsim" run "$spex" --set run.duration_s=1e300 -o "$out/x.h5"
expect 2 "the balls are too soft for this scene" -- "$millsim" run "$spex" --set material.youngs_modulus_gpa=1e-300 -o "$out/x.h5"
# hard spheres need contacts far shorter than the vial period: E = 5 MPa (a 2.9 ms wall contact) is
# just past a twentieth of the SPEX period (2.84 ms)
expect 2 "event engine: the balls are too soft for this scene" -- "$millsim" run "$spex" --engine event --set material.youngs_modulus_gpa=1e-300 -o "$out/x.h5"
expect 2 "a wall contact lasts 0.0029" -- "$millsim" run "$spex" --engine event --set material.youngs_modulus_gpa=0.005 -o "$out/x.h5"
printf '[balls]\n"diamètre_mm" = 3\n' > "$out/unicode.toml"
expect 2 "unicode.toml:2: unknown key balls.diamètre_mm" -- "$millsim" run "$out/unicode.toml" -o "$out/x.h5"
expect 2 "unknown key" -- "$millsim" run "$spex" --set "balls.ø=3" -o "$out/x.h5"
printf '[balls]\ndiameter_mm = 3\ncount = 99999999999999999999\n' > "$out/huge_count.toml"
expect 2 "huge_count.toml:3:" -- "$millsim" run "$out/huge_count.toml" -o "$out/x.h5"
printf '[balls]\ndiameter_mm = 3\ncount = 9000000000000000000\n' > "$out/big_count.toml"
expect 2 "balls.count must be a whole number from 1 to 10000000 (got 9000000000000000000)" -- "$millsim" run "$out/big_count.toml" -o "$out/x.h5"
# A study's readings and loads are checked when it loads, against the study file's lines.
printf '[study]\nname = "t"\ndiameters_mm = [4.76]\ntotal_masses_g = [10]\n[[study.reading]]\nname = "h"\nscene = "%s"\nset = ["balls.diametr_mm=3"]\n' "$spex" > "$out/typo_study.toml"
expect 2 "typo_study.toml:8 (reading \"h\", 4.76 mm balls" -- "$millsim" compare "$out/typo_study.toml" -o "$out/typo_study" --no-plots
printf '[study]\nname = "t"\ndiameters_mm = [4.76]\ntotal_masses_g = [10, 400]\n[[study.reading]]\nname = "h"\nscene = "%s"\n' "$spex" > "$out/full_study.toml"
expect 2 "m_b = 400 g, m_p = 0 g, soft engine): $spex: balls: 901 balls of 4.76 mm cannot be placed" -- "$millsim" compare "$out/full_study.toml" -o "$out/full_study" --no-plots
# Plausibility: a value far outside every real material warns (one line), --quiet silences it.
expect 0 "youngs_modulus_gpa = 2e+11 GPa is outside every real material" -- "$millsim" run "$src/configs/binary_head_on.toml" --set material.youngs_modulus_gpa=200e9 --set run.duration_s=1e-5 -o "$out/x.h5"
quiet_err=$("$millsim" run "$src/configs/binary_head_on.toml" --set material.youngs_modulus_gpa=200e9 --set run.duration_s=1e-5 -o "$out/x.h5" --quiet 2>&1 >/dev/null)
[ -z "$quiet_err" ] || { echo "FAIL: --quiet still printed: $quiet_err"; fail=1; }
# (the file cannot be made in /proc: the run stops right after its warnings, exit 1)
expect 1 "--frames-every 1e-09 stores 1e+09 frames, about 1.8" -- "$millsim" run "$src/configs/binary_head_on.toml" --frames-every 1e-9 --set run.duration_s=1 -o /proc/x.h5
# The load on the command line replaces the file's: count wins over total_mass_g.
"$millsim" run "$spex" --set balls.count=3 --duration 0.002 --warmup 0 --json --quiet -o "$out/x.h5" | "$py" -c "import json, sys; n = json.load(sys.stdin)['n_balls']; sys.exit(0 if n == 3 else f'n_balls {n}, want 3')"
# A study grid of a million cells is refused at once, before any cell runs.
"$py" - "$out/million.toml" "$spex" <<'PY'
import sys
d = ", ".join(f"{1 + k * 0.001:.3f}" for k in range(1000))
m = ", ".join(f"{1 + k * 0.1:.1f}" for k in range(500))
open(sys.argv[1], "w").write(f'[study]\nname = "million"\ndiameters_mm = [{d}]\ntotal_masses_g = [{m}]\n'
                             f'[[study.reading]]\nname = "h"\nscene = "{sys.argv[2]}"\n')
PY
expect 2 "the study grid has 1000000 cells, more than study.max_cells = 100000" -- "$millsim" compare "$out/million.toml" -o "$out/million" --no-plots
# Resume: no checkpoint, and a file that is not a run.
"$millsim" run "$src/configs/binary_head_on.toml" -o "$out/done.h5" --quiet
expect 1 "no checkpoint $out/done.checkpoint.h5 next to it" -- "$millsim" run --resume "$out/done.h5"
cp "$out/empty.toml" "$out/fake.h5"
cp "$out/empty.toml" "$out/fake.checkpoint.h5"
expect 1 "fake.checkpoint.h5: cannot open the checkpoint (missing, or not an HDF5 file)" -- "$millsim" run --resume "$out/fake.h5"
expect 2 "give a scene file, or --resume FILE.h5" -- "$millsim" run -o "$out/x.h5"

[[ $fail -eq 0 ]] && echo "bad input messages: ok"
exit $fail
