#!/usr/bin/env bash
# The study's figures for a study given by total ball masses (no powder, so no C_R): every
# figure of the paper's set is drawn, PNG and PDF, with its legend by ball load.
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
TOML
"$millsim" compare "$out/study.toml" -o "$out/run" --quiet > "$out/log.txt"
for fig in fig2_energy_spectra fig3_angle fig4_collision_frequency fig5_dose_total fig6_Ed_vs_mb fig8_dose_head_on \
           fig9_dose_glancing; do
  for ext in png pdf; do test -s "$out/run/horizontal_$fig.$ext"; done
done
if grep -q -i "warning" "$out/log.txt"; then cat "$out/log.txt"; exit 1; fi
grep -q "## Cost" "$out/run/report.md"
echo "study figures ok"
