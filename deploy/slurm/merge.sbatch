#!/usr/bin/env bash
# The merge after a sharded study (docs/design.md#14-python-and-cluster-runs): submitted with
# --dependency=afterok on the array, it runs `study merge` over every $SEATOPT_RESULTS/shard-*
# folder into $SEATOPT_RESULTS/merged (tables.md, tables.csv, timings.csv, results.json, figures/,
# and benchmark.md/csv against studies/best-known.json, as an unsharded run writes them).
#   sbatch --dependency=afterok:ARRAY_JOB deploy/slurm/merge.sbatch [--study F]
#SBATCH --job-name=seatopt-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out
#   sbatch --dependency=afterok:ARRAY_JOB deploy/slurm/merge.sbatch robustness [ARGS]
# (robustness: the unsharded rerun into the shared folder writes the tables, skipping the
# scenarios the slices finished)
set -euo pipefail
study="${SEATOPT_STUDY_BIN:-target/release/study}"
results="${SEATOPT_RESULTS:-results}"
if [ "${1:-}" = robustness ]; then
    exec "$study" "$@" --out "$results"
fi
shopt -s nullglob
shards=("$results"/shard-*)
if [ ${#shards[@]} -eq 0 ]; then
    echo "error: no $results/shard-* folders to merge" >&2
    exit 1
fi
exec "$study" merge "${shards[@]}" "$@" --out "$results/merged" --figures "$results/merged/figures"
