#!/usr/bin/env bash
# Run the scene-loader fuzzer for a bounded time on a seed corpus of the shipped configs (and
# a few --set lines). Usage: run.sh FUZZER CONFIG_DIR WORK_DIR SECONDS
# Any crash, hang (-timeout), leak or sanitizer report fails the test; libFuzzer writes the input
# that caused it to WORK_DIR/crash-* so it can be replayed: FUZZER WORK_DIR/crash-...
set -euo pipefail
fuzzer=$1 configs=$2 work=$3 seconds=$4
rm -rf "$work"
mkdir -p "$work/corpus"
n=0
for f in "$configs"/*.toml; do  # mode byte 0 (even): a scene file
  { printf '\x00'; cat "$f"; } > "$work/corpus/scene_$n"
  n=$((n + 1))
done
for set in "material.restitution=0.3" "balls.diameter_mm=2.36
balls.total_mass_g=50" "motion.precession.tilt_deg=90" "soft_sphere.steps_per_contact=2" \
           "event_driven.tc_model=false" "balls.at=[]" "gravity.vector_m_s2=[0, 0, -1e7]"; do
  { printf '\x01'; printf '%s' "$set"; } > "$work/corpus/set_$n"  # mode byte 1 (odd): --set lines
  n=$((n + 1))
done
echo "fuzzing the scene loader and --set for $seconds s from $n seeds"
cd "$work"
set +e
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 corpus > fuzz.log 2>&1
rc=$?
set -e
grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb|INFO: seed corpus)" fuzz.log || true
if [ "$rc" -ne 0 ]; then
  tail -60 fuzz.log
  echo "the fuzzer found a failure (exit $rc); the input is in $work/crash-* (or leak-*, timeout-*)"
  exit 1
fi
echo "corpus grew to $(ls corpus | wc -l) inputs; no crash, hang, leak or sanitizer report"
