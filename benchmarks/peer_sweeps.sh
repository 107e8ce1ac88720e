#!/usr/bin/env bash
# Every sweep that chose a peer's settings (docs/peers.md), in order: a law sweep (the law's
# options and the gain), then a rule sweep (the stopping rule and the gain after it) at the
# law sweep's pick (benchmarks/peer_sweep.py --pick: "picked: KEY=VALUE, …"). 40 calibration
# starts at ratio 1 from each experiment's seed + 1000, never its test starts.
#
#   bash benchmarks/peer_sweeps.sh [OUT_DIR] [alone|fine|all]   # default: /tmp/peer_sweeps, all
#
# alone: the peers on their own (photometric servoing, IBVS, PBVS); fine: the fine stages after
# a network (table 4's, and the best positioners'); the two parts can run side by side.
# Run from the repository root with the project's venv active; 1–2 hours on one loaded core.
# `python benchmarks/peer_sweep.py --summary OUT_DIR/<name>.md` prints a table as docs/peers.md has it.
set -euo pipefail
out=${1:-/tmp/peer_sweeps}
part=${2:-all}
mkdir -p "$out"
sweep() { local name=$1; shift; nice -n 10 python benchmarks/peer_sweep.py "$@" --trials 40 --pick > "$out/$name.md"; }
picked() {  # the --set arguments of a sweep's pick
  local line
  line=$(grep '^picked: ' "$out/$1.md" | sed 's/^picked: //')
  local IFS=','
  for kv in $line; do printf -- '--set\n%s\n' "${kv# }"; done
}
both="[constant, harmonic]"
start() {  # what a law sweep holds fixed, for servo key prefix $1: run on, gain 1 after the rule
  local k=$1
  printf -- '--set\n%s\n' "$k.run_to_max_moves=true" "$k.settle_gain=1.0" "$k.settle_schedule=constant" \
    "$k.cost_change_threshold=0.01"
}

alone() {
# photometric servoing alone (table 3's start range)
for scene in cylinder_head valve; do
  for v in "" _mono; do
    e=table3_${scene}_photometric$v; m=${scene}_photometric$v
    sweep "$scene$v.law" "$e" --vary "analytic_models.$m.feature=[normalised, raw]" \
      --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.0003, 0.001, 0.01]" \
      --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
      --set experiments.$e.servo.stop_rule=cost_change $(start experiments.$e.servo)
    mapfile -t law < <(picked "$scene$v.law")
    sweep "$scene$v.rule" "$e" "${law[@]}" --set experiments.$e.servo.stop_rule=cost_change $(start experiments.$e.servo) \
      --vary "experiments.$e.servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
      --vary "experiments.$e.servo.settle_schedule=$both" \
      --vary "experiments.$e.servo.settle_gain=[0.3, 0.5, 1.0]"
  done
done

# point IBVS and PnP PBVS on the four dots (table 1's start range)
for e in table1_ibvs table1_pbvs; do
  sweep "$e.law" $e --vary "experiments.$e.servo.gain=[0.75, 1.0, 1.25]" \
    --vary "experiments.$e.servo.stop_rule=[mean_offset_change, cost_change]" $(start experiments.$e.servo)
  mapfile -t law < <(picked "$e.law")
  sweep "$e.rule" $e "${law[@]}" $(start experiments.$e.servo) \
    --vary "experiments.$e.servo.settle_schedule=$both" \
    --vary "experiments.$e.servo.settle_gain=[0.1, 0.2, 0.3, 0.5, 1.0]"
done
}

photometric_fine() {
# a two-stage experiment $1 whose fine stage is photometric servoing with the model $2: its
# feature, damping and gain, then its stopping rule
local e=$1 m=$2
sweep $e.law $e --vary "analytic_models.$m.feature=[normalised, raw]" \
  --vary "analytic_models.$m.mu=[0.0, 0.0001, 0.001, 0.01]" \
  --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change $(start two_stage_experiments.$e.fine_servo)
mapfile -t law < <(picked $e.law)
sweep $e.rule $e "${law[@]}" --set two_stage_experiments.$e.fine_servo.stop_rule=cost_change \
  $(start two_stage_experiments.$e.fine_servo) \
  --vary "two_stage_experiments.$e.fine_servo.cost_change_threshold=[0.003, 0.01, 0.03]" \
  --vary "two_stage_experiments.$e.fine_servo.settle_schedule=$both" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=[0.3, 0.5, 1.0]"
}

feature_fine() {
# a two-stage experiment $1 whose fine stage is a feature law (IBVS, PBVS): its gain and
# stopping rule, then its settling schedule over the settle gains $2
local e=$1 settle_gains=$2
sweep $e.law $e --vary "two_stage_experiments.$e.fine_servo.gain=[0.75, 1.0, 1.25]" \
  --vary "two_stage_experiments.$e.fine_servo.stop_rule=[mean_offset_change, cost_change]" \
  $(start two_stage_experiments.$e.fine_servo)
mapfile -t law < <(picked $e.law)
sweep $e.rule $e "${law[@]}" $(start two_stage_experiments.$e.fine_servo) \
  --vary "two_stage_experiments.$e.fine_servo.settle_schedule=$both" \
  --vary "two_stage_experiments.$e.fine_servo.settle_gain=$settle_gains"
}

fine() {
# table 4's fine stage after the moments network: photometric servoing from the fine dataset's
# reference (also the cylinder head's best positioner's fine stage), and point IBVS on the
# correlation windows
photometric_fine table4_photometric cylinder_head_fine_photometric
feature_fine table4_ibvs "[0.3, 0.5, 1.0]"
# the valve's best positioner: photometric servoing from the fine dataset's reference after
# the Fourier network; the four dots' best: PBVS after the points network
photometric_fine best_valve valve_fine_photometric
feature_fine best_points4 "[0.1, 0.2, 0.3, 0.5, 1.0]"
}

case $part in
  alone) alone ;;
  fine) fine ;;
  all) alone; fine ;;
  *) echo "part must be alone, fine or all, got $part" >&2; exit 2 ;;
esac
