#!/usr/bin/env bash
# Submits a sharded study to Slurm (docs/design.md#14-python-and-cluster-runs): a job array of N
# slices and a merge job that starts when every slice has succeeded. Run from the repository root,
# after `cargo build --release` (the jobs run target/release/study on the cluster's shared disk).
#   deploy/slurm/submit.sh [-n N] [-r RESULTS] [-p PARTITION] [SUBCOMMAND ARGS...]
# default: -n 8 -r results compare-optimisers. Prints the two job ids ("ARRAY MERGE").
set -euo pipefail
shards=8
results=results
partition=()
while getopts "n:r:p:" opt; do
    case $opt in
        n) shards=$OPTARG ;;
        r) results=$OPTARG ;;
        p) partition=(--partition "$OPTARG") ;;
        *) echo "usage: $0 [-n N] [-r RESULTS] [-p PARTITION] [SUBCOMMAND ARGS...]" >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -gt 0 ] || set -- compare-optimisers
# the merge job: `study merge` with the study file, if any, of compare-optimisers; the
# unsharded rerun for robustness; none for dataset (its slices are its result)
merge_args=()
for ((i = 1; i <= $#; i++)); do
    if [ "${!i}" = --study ]; then
        j=$((i + 1))
        merge_args=(--study "${!j}")
    fi
done
[ "$1" = robustness ] && merge_args=("$@")
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$results/logs"
export SEATOPT_RESULTS="$results"
export SEATOPT_STUDY_BIN="${SEATOPT_STUDY_BIN:-$PWD/target/release/study}"
array=$(sbatch --parsable "${partition[@]}" --array="1-$shards" --chdir="$PWD" \
    --output="$results/logs/shard-%a.out" --export=ALL "$here/shard.sbatch" "$@")
array=${array%%;*}
if [ "$1" = dataset ]; then
    echo "$array none"
    exit 0
fi
merge=$(sbatch --parsable "${partition[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --chdir="$PWD" --output="$results/logs/merge.out" --export=ALL "$here/merge.sbatch" "${merge_args[@]}")
echo "$array ${merge%%;*}"
