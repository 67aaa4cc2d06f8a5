#!/usr/bin/env bash
# Fig. 4: population weight vectors after one reward retrieval, non-replay vs replay, tau_e = 1 s,
# eta = 0.1, both rules applied to the same path with the same initial weights.
#   1. one closed-loop trial (reference preset, kinematic body, published loop) gives a path to
#      the goal and the initial weights;
#   2. the path is traced twice (replay on, off) from those weights; 3. the figure.
# usage: experiments/fig4.sh OUT_DIR [fast|default]
#   fast (the default): kinematic body, the published 10 ms loop and stepper;
#   default: the design card's engine, ODE body and CVODE for the loop, CVODE for the traces.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: experiments/fig4.sh OUT_DIR [fast|default]}
engine=${2:-fast}
B=build/revreplay
case $engine in
  fast) common="--tau-e 1 --eta 0.1 --integrator euler"; body=kinematic ;;
  default) common="--tau-e 1 --eta 0.1 --integrator cvode"; body=ode ;;
  *) echo "fig4.sh: engine must be fast or default, not '$engine'" >&2; exit 2 ;;
esac
$B run --out "$out/loop" --experiments 1 --trials 1 --body $body $common --seed 4 --record-trajectory --record-weights --quiet --force
awk -F, 'NR==1{print "t,x,y,theta,reward"} NR>1 && $1==1{print $2","$3","$4","$5","$6}' \
  "$out/loop/trajectories/exp_00000.csv" > "$out/path.csv"
cp "$out/loop/weights/exp_00000_trial_00.csv" "$out/weights0.csv"
for r in on off; do
  d=$([ $r = on ] && echo replay || echo no_replay)
  $B trace --trajectory "$out/path.csv" --weights "$out/weights0.csv" --replay $r $common --out "$out/$d" --force 2>/dev/null
done
/usr/bin/python3 experiments/figures.py --fig4 "$out"
echo "figure: $out/figures/fig4_weight_change.png"
