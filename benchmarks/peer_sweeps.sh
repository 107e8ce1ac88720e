#!/usr/bin/env bash
# Every sweep that chose a peer's settings (docs/peers.md), in the order they were run: each
# later sweep fixes what the earlier one picked (benchmarks/peer_sweep.py --pick). 40
# calibration starts at ratio 1 from each experiment's seed + 1000 (never its test starts).
#
#   bash benchmarks/peer_sweeps.sh [OUT_DIR]     # default: /tmp/peer_sweeps
#
# Run from the repository root with the project's venv active; 1–2 hours on one loaded core.
set -euo pipefail
out=${1:-/tmp/peer_sweeps}
mkdir -p "$out"
sweep() { local name=$1; shift; nice -n 10 python benchmarks/peer_sweep.py "$@" --trials 40 --pick > "$out/$name.md"; }

# photometric servoing: the feature, mu and the gain, then the stopping rule and the settle gain
for v in "" _mono; do
  e=table3_cylinder_head_photometric$v; m=cylinder_head_photometric$v
  sweep "cylinder_head$v.law" "$e" --vary "analytic_models.$m.feature=[normalised, raw]" \
    --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.0003, 0.001, 0.01]" \
    --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
    --set experiments.$e.servo.stop_rule=cost_change --set experiments.$e.servo.settle_gain=1.0
  e=table3_valve_photometric$v; m=valve_photometric$v
  sweep "valve$v.law" "$e" --vary "analytic_models.$m.feature=[normalised, raw]" \
    --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.001, 0.01]" \
    --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
    --set experiments.$e.servo.stop_rule=cost_change --set experiments.$e.servo.settle_gain=1.0
done
rule() {  # name experiment model mu gain schedules
  local name=$1 e=$2 m=$3 mu=$4 gain=$5 schedules=$6
  sweep "$name.rule" "$e" --set "analytic_models.$m.mu=$mu" --set "experiments.$e.servo.gain=$gain" \
    --set experiments.$e.servo.stop_rule=cost_change \
    --vary "experiments.$e.servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
    --vary "experiments.$e.servo.settle_schedule=$schedules" \
    --vary "experiments.$e.servo.settle_gain=[0.3, 0.5, 1.0]"
}
rule cylinder_head table3_cylinder_head_photometric cylinder_head_photometric 0.0003 1.25 "[constant, harmonic]"
rule cylinder_head_mono table3_cylinder_head_photometric_mono cylinder_head_photometric_mono 0.0001 1.0 "[constant]"
rule valve table3_valve_photometric valve_photometric 0.001 1.25 "[constant]"
rule valve_mono table3_valve_photometric_mono valve_photometric_mono 0.001 1.25 "[constant]"

# table 4's fine stage: photometric servoing from the fine dataset's reference, and point IBVS
# on the correlation windows (the coarse moments network first, as in table4)
e=table4_photometric; m=cylinder_head_fine_photometric
sweep table4_photometric.law $e --vary "analytic_models.$m.feature=[normalised, raw]" \
  --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.001, 0.01]" \
  --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change \
  --set two_stage_experiments.$e.fine_servo.settle_gain=1.0
sweep table4_photometric.rule $e --set analytic_models.$m.mu=0.0001 \
  --set two_stage_experiments.$e.fine_servo.gain=0.75 --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change \
  --vary "two_stage_experiments.$e.fine_servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=[0.3, 0.5, 1.0]"
e=table4_ibvs
sweep table4_ibvs $e --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --vary "two_stage_experiments.$e.fine_servo.stop_rule=[mean_offset_change, cost_change]" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=[0.3, 0.5, 1.0]" \
  --set two_stage_experiments.$e.fine_servo.run_to_max_moves=true

# point IBVS and PnP PBVS on the four dots: the gain and the rule, then the settle schedule
for e in table1_ibvs table1_pbvs; do
  sweep "$e.law" $e --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
    --vary "experiments.$e.servo.stop_rule=[mean_offset_change, cost_change]" \
    --vary "experiments.$e.servo.settle_gain=[0.3, 0.5, 1.0]" \
    --set experiments.$e.servo.run_to_max_moves=true --set experiments.$e.servo.settle_schedule=constant
  sweep "$e.rule" $e --set experiments.$e.servo.gain=1.0 --set experiments.$e.servo.stop_rule=cost_change \
    --set experiments.$e.servo.run_to_max_moves=true \
    --vary "experiments.$e.servo.settle_schedule=[constant, harmonic]" \
    --vary "experiments.$e.servo.settle_gain=[0.1, 0.2, 0.3, 0.5, 1.0]"
done
