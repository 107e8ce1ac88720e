#!/usr/bin/env bash
# Every sweep that chose a peer's settings (docs/peers.md), in order: a law sweep (the law's
# options and the gain), then a rule sweep (the stopping rule and the gain after it) at the
# law sweep's pick (benchmarks/peer_sweep.py --pick: "picked: KEY=VALUE, …"). 40 calibration
# starts at ratio 1 from each experiment's seed + 1000, never its test starts.
#
#   bash benchmarks/peer_sweeps.sh [OUT_DIR]     # default: /tmp/peer_sweeps
#
# Run from the repository root with the project's venv active; 1–2 hours on one loaded core.
# `python benchmarks/peer_sweep.py --summary OUT_DIR/<name>.md` prints a table as docs/peers.md has it.
set -euo pipefail
out=${1:-/tmp/peer_sweeps}
mkdir -p "$out"
sweep() { local name=$1; shift; nice -n 10 python benchmarks/peer_sweep.py "$@" --trials 40 --pick > "$out/$name.md"; }
picked() {  # the --set arguments of a sweep's pick
  local line
  line=$(grep '^picked: ' "$out/$1.md" | sed 's/^picked: //')
  local IFS=','
  for kv in $line; do printf -- '--set\n%s\n' "${kv# }"; done
}
both="[constant, harmonic]"

# photometric servoing alone (table 3's start range)
for scene in cylinder_head valve; do
  for v in "" _mono; do
    e=table3_${scene}_photometric$v; m=${scene}_photometric$v
    sweep "$scene$v.law" "$e" --vary "analytic_models.$m.feature=[normalised, raw]" \
      --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.0003, 0.001, 0.01]" \
      --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
      --set experiments.$e.servo.stop_rule=cost_change --set experiments.$e.servo.settle_gain=1.0
    mapfile -t law < <(picked "$scene$v.law")
    sweep "$scene$v.rule" "$e" "${law[@]}" --set experiments.$e.servo.stop_rule=cost_change \
      --vary "experiments.$e.servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
      --vary "experiments.$e.servo.settle_schedule=$both" \
      --vary "experiments.$e.servo.settle_gain=[0.3, 0.5, 1.0]"
  done
done

# table 4's fine stage after the moments network: photometric servoing from the fine dataset's
# reference, and point IBVS on the correlation windows
e=table4_photometric; m=cylinder_head_fine_photometric
sweep table4_photometric.law $e --vary "analytic_models.$m.feature=[normalised, raw]" \
  --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.001, 0.01]" \
  --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change \
  --set two_stage_experiments.$e.fine_servo.settle_gain=1.0
mapfile -t law < <(picked table4_photometric.law)
sweep table4_photometric.rule $e "${law[@]}" --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change \
  --vary "two_stage_experiments.$e.fine_servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
  --vary "two_stage_experiments.$e.fine_servo.settle_schedule=$both" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=[0.3, 0.5, 1.0]"
e=table4_ibvs
sweep table4_ibvs.law $e --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --vary "two_stage_experiments.$e.fine_servo.stop_rule=[mean_offset_change, cost_change]" \
  --set two_stage_experiments.$e.fine_servo.run_to_max_moves=true \
  --set two_stage_experiments.$e.fine_servo.settle_gain=1.0
mapfile -t law < <(picked table4_ibvs.law)
sweep table4_ibvs.rule $e "${law[@]}" --set two_stage_experiments.$e.fine_servo.run_to_max_moves=true \
  --vary "two_stage_experiments.$e.fine_servo.settle_schedule=$both" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=[0.3, 0.5, 1.0]"

# point IBVS and PnP PBVS on the four dots (table 1's start range)
for e in table1_ibvs table1_pbvs; do
  sweep "$e.law" $e --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
    --vary "experiments.$e.servo.stop_rule=[mean_offset_change, cost_change]" \
    --set experiments.$e.servo.run_to_max_moves=true --set experiments.$e.servo.settle_gain=1.0
  mapfile -t law < <(picked "$e.law")
  sweep "$e.rule" $e "${law[@]}" --set experiments.$e.servo.run_to_max_moves=true \
    --vary "experiments.$e.servo.settle_schedule=$both" \
    --vary "experiments.$e.servo.settle_gain=[0.1, 0.2, 0.3, 0.5, 1.0]"
done
