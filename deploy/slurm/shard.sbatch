#!/usr/bin/env bash
# One slice of a sharded study command (docs/design.md#14-python-and-cluster-runs), as one task of a
# Slurm job array:
#   sbatch --array=1-N deploy/slurm/shard.sbatch compare-optimisers [--quick] [--study F]
# Task k of N runs `study compare-optimisers ARGS --shard k/N --out $SEATOPT_RESULTS/shard-k`
# (the merge job, merge.sbatch, builds the tables), or for `robustness` and `dataset`
# `study SUBCOMMAND ARGS --shard k/N --out $SEATOPT_RESULTS` (one shared folder). The study's
# --shard is 1-based, so the array must be 1-N.
#SBATCH --job-name=seatopt-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=1-N}"
: "${SLURM_ARRAY_TASK_COUNT:?submit as a job array: sbatch --array=1-N}"
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-$SLURM_ARRAY_TASK_COUNT}" != "$SLURM_ARRAY_TASK_COUNT" ]; then
    echo "error: the array must be 1-N (got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}): --shard k/N is 1-based" >&2
    exit 2
fi
study="${SEATOPT_STUDY_BIN:-target/release/study}"
results="${SEATOPT_RESULTS:-results}"
# rayon uses the CPUs Slurm gave this task
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
shard="$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
if [ "${1:-}" = compare-optimisers ]; then
    # one folder per slice; `study merge` builds the tables from all of them
    out="$results/shard-$SLURM_ARRAY_TASK_ID"
    exec "$study" "$@" --shard "$shard" --out "$out" --figures "$out/figures"
fi
# robustness and dataset write one file per scenario or per slice: the slices share one folder
exec "$study" "$@" --shard "$shard" --out "$results"
