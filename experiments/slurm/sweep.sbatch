#!/bin/bash
# A revreplay sweep as a SLURM job array, then a merge step.
#
#   jid=$(sbatch --parsable --array=1-16 --export=ALL,CONFIG=experiments/fig5_grid.ini,OUT=/scratch/fig5 \
#           experiments/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,CONFIG=experiments/fig5_grid.ini,OUT=/scratch/fig5,MERGE=1 \
#           experiments/slurm/sweep.sbatch
#
# Task K of N runs the K-th slice (--shard K/N) into $OUT/shard_K with --resume, so a task that
# is requeued continues where it stopped; the merge step assembles $OUT/merged. Results do not
# depend on N, the tasks' order or their thread counts. Extra arguments (e.g. --set ...) go in
# SWEEP_ARGS and must be the same for both steps. Each task uses as many worker threads as SLURM
# gives it (SLURM_CPUS_PER_TASK, capped by its CPU set); the manifest records where the count came
# from. REVREPLAY names the binary (default build/revreplay; an installed copy: PREFIX/bin/revreplay).
# Tested for real by scripts/slurm_test.sh (a one-node cluster on the CI machine).
#SBATCH --job-name=revreplay-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00
#SBATCH --requeue
set -euo pipefail
: "${CONFIG:?set CONFIG=experiments/<name>.ini}" "${OUT:?set OUT=<directory>}"
BIN=${REVREPLAY:-build/revreplay}
if [ "${MERGE:-0}" = "1" ]; then
  exec "$BIN" merge --config "$CONFIG" ${SWEEP_ARGS:-} --out "$OUT/merged" "$OUT"/shard_*
fi
K=${SLURM_ARRAY_TASK_ID:?run as an array job}
N=${SLURM_ARRAY_TASK_COUNT:?run as an array job}
exec "$BIN" sweep --config "$CONFIG" ${SWEEP_ARGS:-} --out "$OUT/shard_$K" --shard "$K/$N" \
     --resume --quiet
