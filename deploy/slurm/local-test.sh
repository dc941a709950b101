#!/usr/bin/env bash
# Tests the Slurm recipe (docs/design.md#14-python-and-cluster-runs) against a real one-node Slurm
# on this machine: installs Debian's slurm-wlm and munge where missing, starts a private munged,
# slurmctld and slurmd on localhost (own key, socket, ports and state folder), submits the quick
# study as a job array of N slices with the dependent merge job (submit.sh), waits, and compares the
# merged tables.csv with a single-process `compare-optimisers --quick` byte for byte. It stops the
# daemons it started and removes its folder (KEEP=1 keeps it). Run from anywhere, as root.
#   deploy/slurm/local-test.sh [N]        (default N = 4)
set -euo pipefail
shards="${1:-4}"
repo="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$repo"
t0=$SECONDS
say() { printf '[%3ds] %s\n' $((SECONDS - t0)) "$*"; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge (apt-get)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
say "$(slurmctld -V), $(munged -V 2>&1 | awk '{print $1}')"

study="$repo/target/release/study"
if [ ! -x "$study" ]; then
    say "building target/release/study"
    cargo build --release --bin study
fi

dir="$(mktemp -d /tmp/seatopt-slurm.XXXXXX)"
pids=()
cleanup() {
    for pid in "${pids[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        wait "$pid" 2>/dev/null || true
    done
    if [ "${KEEP:-0}" = 1 ]; then
        echo "kept $dir"
    else
        rm -rf "$dir"
    fi
}
trap cleanup EXIT

# munge: a private key and socket, so that no system munged is needed or disturbed
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
chmod 711 "$dir/munge"
mungekey --create --keyfile="$dir/munge/munge.key"
munged --force --socket="$dir/munge/socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed" --foreground 2>"$dir/munge/munged.out" &
pids+=($!)

host="$(hostname -s)"
node="$(slurmd -C | head -1 | sed 's/ UpTime=.*//')"   # NodeName=host CPUs=… RealMemory=…
cpus="$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$node")"
export SLURM_CONF="$dir/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=seatopt-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -f "$SLURM_CONF" >"$dir/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$dir/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
    state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
    [ "$state" = idle ] && break
    sleep 1
done
if [ "$state" != idle ]; then
    echo "error: node $host is '$state', not idle, after 60 s" >&2
    tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
fi
say "one-node cluster up: $host, $cpus CPUs, partition 'local'"

say "single process: study compare-optimisers --quick"
"$study" compare-optimisers --quick --out "$dir/single" --figures "$dir/single/figures" >"$dir/single.log" 2>&1

say "submitting the quick study as an array of $shards slices and the merge job"
read -r array merge < <(deploy/slurm/submit.sh -n "$shards" -r "$dir/cluster" compare-optimisers --quick)
say "array job $array, merge job $merge (afterok:$array)"
for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
    sleep 1
done
for job in "$array" "$merge"; do scontrol -o show job "$job"; done | sort -t= -k2 -n | while read -r line; do
    field() { grep -o " $1=[^ ]*" <<<" $line" | head -1 | cut -d= -f2; }
    echo "  job $(field JobId) $(field JobName) task $(field ArrayTaskId) $(field JobState) $(field RunTime)" | sed 's/ task  / /'
done
if ! scontrol show job "$merge" | grep -q 'JobState=COMPLETED'; then
    echo "error: the merge job did not complete" >&2
    cat "$dir"/cluster/logs/* >&2 || true
    exit 1
fi
ls -d "$dir"/cluster/shard-* | sed "s|$dir/|  |"
tail -n 1 "$dir/cluster/logs/merge.out" | sed "s|$dir/||g; s/^/  merge: /"

single="$dir/single/tables.csv"
merged="$dir/cluster/merged/tables.csv"
if cmp "$single" "$merged"; then
    say "tables.csv identical: $(wc -c <"$merged") bytes, $(wc -l <"$merged") lines, sha256 $(sha256sum "$merged" | cut -c1-16)"
else
    diff "$single" "$merged" | head -n 20 >&2
    say "tables.csv DIFFERS between the single process and the cluster"
    exit 1
fi
say "stopping the daemons this script started"
