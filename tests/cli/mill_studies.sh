#!/usr/bin/env bash
# The shipped studies of the planetary and the mixer mill (its flat and its capsule jar), each in
# its quick form (both engines, one reading): they run to the end, write their report with the
# users' words and the engines side by side, and draw E_d and the stress-energy distribution
# against their knob (scripts/plot_knob.py), without a warning.
. "$(dirname "$0")/common.sh"
millsim=$1
out=$2/mill_studies
rm -rf "$out"
mkdir -p "$out"
for study in planetary_study mixer_study mixer_capsule_study; do
  "$millsim" compare "$src/configs/$study.toml" --quick -o "$out/$study" > "$out/$study.log" 2>&1 || { cat "$out/$study.log"; exit 1; }
  for fig in knob_Ed knob_spectra; do
    for ext in png pdf; do test -s "$out/$study/$fig.$ext" || { cat "$out/$study.log"; exit 1; }; done
  done
  grep -q "## In the users' words" "$out/$study/report.md"
  grep -q "## How far do the engines agree?" "$out/$study/report.md"
  if grep -q -i "warning" "$out/$study.log"; then cat "$out/$study.log"; exit 1; fi
done
echo "mill studies ok"
