#!/usr/bin/env bash
# The study's figures for a study given by total ball masses (no powder, so no C_R): every
# figure of the paper's set is drawn, PNG and PDF, with its legend by ball load, for each of two
# readings (drawn by two workers where two cores are free).
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/study_figures
rm -rf "$out"
mkdir -p "$out"
cat > "$out/study.toml" <<TOML
[study]
name = "masses"
engines = ["soft", "event"]
diameters_mm = [4.76, 9.52]
total_masses_g = [12.5, 25.0]
seeds = [1]
duration_s = 0.03
warmup_s = 0.01

[[study.reading]]
name = "horizontal"
scene = "$src/configs/spex8000.toml"

[[study.reading]]
name = "fixed_tilt"
scene = "$src/configs/spex8000.toml"
set = ["motion.precession.rate_rpm=0"]
TOML
"$millsim" compare "$out/study.toml" -o "$out/run" --quiet > "$out/log.txt"
for fig in fig2_energy_spectra fig3_angle fig4_collision_frequency fig5_dose_total fig6_Ed_vs_mb fig8_dose_head_on \
           fig9_dose_glancing; do
  for rd in horizontal fixed_tilt; do
    for ext in png pdf; do test -s "$out/run/${rd}_$fig.$ext"; done
  done
done
# The figures listed once each, the first reading's first.
test "$(grep -c '^figure: ' "$out/log.txt")" -eq 28 || { cat "$out/log.txt"; exit 1; }
awk '/^figure: / && ++n <= 14 && !/\/horizontal_/ { bad = 1 } END { exit bad }' "$out/log.txt" || { cat "$out/log.txt"; exit 1; }
if grep -q -i "warning" "$out/log.txt"; then cat "$out/log.txt"; exit 1; fi
grep -q "## Cost" "$out/run/report.md"
echo "study figures ok"
