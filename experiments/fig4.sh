#!/usr/bin/env bash
# Fig. 4: population weight vectors after one reward retrieval, non-replay vs replay, tau_e = 1 s,
# eta = 0.1, both rules applied to the same path with the same initial weights.
#   1. one closed-loop trial (reference preset, kinematic body, published loop) gives a path to
#      the goal and the initial weights;
#   2. the path is traced twice (replay on, off) from those weights; 3. the figure.
# usage: experiments/fig4.sh OUT_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: experiments/fig4.sh OUT_DIR}
B=build/revreplay
common="--tau-e 1 --eta 0.1 --integrator euler"
$B run --out "$out/loop" --experiments 1 --trials 1 --body kinematic $common --seed 4 --record-trajectory --record-weights --quiet --force
awk -F, 'NR==1{print "t,x,y,theta,reward"} NR>1 && $1==1{print $2","$3","$4","$5","$6}' \
  "$out/loop/trajectories/exp_00000.csv" > "$out/path.csv"
cp "$out/loop/weights/exp_00000_trial_00.csv" "$out/weights0.csv"
for r in on off; do
  d=$([ $r = on ] && echo replay || echo no_replay)
  $B trace --trajectory "$out/path.csv" --weights "$out/weights0.csv" --replay $r $common --out "$out/$d" --force 2>/dev/null
done
/usr/bin/python3 experiments/figures.py --fig4 "$out"
echo "figure: $out/figures/fig4_weight_change.png"
