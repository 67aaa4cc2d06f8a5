#!/usr/bin/env bash
# Every sweep behind docs/results.md and docs/validation.md, their figures, and both reports.
# On a 2-core machine, 2 threads: the fast-engine sweeps take about 35 minutes, the default
# engine's (ODE body + CVODE: its Fig. 5 grid and the 1,000-experiment best cases) about 45 more
# (the wall time of each sweep is recorded in the report). FAST_ONLY=1 skips the default
# engine's sweeps (the report then says they were not run). Every output directory is replaced
# (--force); RESUME=1 continues an interrupted regeneration instead (refused, with the differing
# key, if the configuration or the binary changed since).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
S=out/sweeps V=out/validation B=build/revreplay
M=--force; [ "${RESUME:-0}" = 1 ] && M=--resume
mkdir -p $S $V
/usr/bin/python3 experiments/make_studies.py --check  # the generated sweep files are current
for s in fig5_grid fig2_nonreplay fig3_tau004 fig3_tau02 fig6_best reported_tau1 clock reversal; do
  $B sweep --config experiments/$s.ini --out $S/$s $M --quiet
  /usr/bin/python3 experiments/figures.py $S/$s > /dev/null
done
# The science of docs/results.md's later sections (experiments/science.py reads them).
for s in best_1000 tau1_1000 ablation_from_paper ablation_from_reference sensitivity sensitivity_box \
         radius_1 radius_1_5 radius_2 radius_3 disruption_best disruption_tau02; do
  $B sweep --config experiments/$s.ini --out $S/$s $M --quiet
done
if [ "${FAST_ONLY:-0}" != 1 ]; then
  for s in fig5_grid_default best_1000_default disruption_best_default; do
    $B sweep --config experiments/$s.ini --out $S/$s $M --quiet
  done
  experiments/fig4.sh $S/fig4_default default
fi
$B run --out $S/fig2_weights --experiments 1 --trials 20 --replay off --tau-e 1 --eta 0.01 --body kinematic \
  --integrator euler --record-weights --quiet $M
/usr/bin/python3 experiments/figures.py --weights $S/fig2_weights
experiments/fig4.sh $S/fig4
$B sweep --config validation/fig6_engines.ini --out $V/fig6_euler $M --quiet
$B sweep --config validation/fig6_engines.ini --out $V/fig6_cvode $M --quiet --set numerics.integrator=cvode
/usr/bin/python3 experiments/figures.py $V/fig6_euler $V/fig6_cvode > /dev/null
$B accuracy --out $V/accuracy_reference --preset reference --quiet --force
$B accuracy --out $V/accuracy_paper --preset paper --quiet --force
$B replay-analysis --out $V/replay --path validation/trajectories/winding_two_goals.csv --runs 4 --force
for a in accuracy_reference accuracy_paper; do /usr/bin/python3 validation/plot_validation.py --accuracy $V/$a; done
/usr/bin/python3 validation/plot_validation.py --replay $V/replay
/usr/bin/python3 experiments/report.py $S $V
/usr/bin/python3 validation/report.py $V
