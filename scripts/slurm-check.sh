#!/usr/bin/env bash
# The cluster path run for real: Slurm from Debian's packages, a one-node cluster on localhost
# (munge, slurmctld, slurmd), examples/cluster/sweep.slurm submitted as a job array of 4 with the
# merge job after it, and the merged runs.csv compared byte for byte with the unsharded sweep.
#   bash scripts/slurm-check.sh [SWEEP.toml]      (as root; default assets/sweeps/thousand.toml)
# Under CI (`CI=true`) a cluster that cannot be installed or started fails the check; elsewhere it
# says it skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
sweep="$(realpath "${1:-assets/sweeps/thousand.toml}")"
unavailable() {
    if [ "${CI:-}" = true ]; then
        echo "slurm check: FAILED: $1 (CI=true: the check must run)" >&2
        exit 1
    fi
    echo "slurm check: skipped ($1)"
    exit 0
}
[ "$(id -u)" = 0 ] || unavailable "not root: the daemons need it"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    command -v apt-get >/dev/null || unavailable "no apt-get to install Slurm"
    echo "slurm check: installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 ||
        { apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm munge >/dev/null; } ||
        unavailable "apt-get could not install slurm-wlm and munge"
fi
cargo build --release -q --bin honker
export PATH="${CARGO_TARGET_DIR:-$root/target}/release:$PATH"

work=$(mktemp -d)
chmod 755 "$work" # the munge user passes through it to its own folder
conf="$work/etc"
mkdir -p "$conf" "$work/spool/ctld" "$work/spool/d" "$work/log" "$work/out"
stop() {
    [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
    [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
    [ -f "$work/munged.pid" ] && kill "$(cat "$work/munged.pid")" 2>/dev/null || true
    sleep 1
    rm -rf "$work"
}
trap stop EXIT

# munge: a key of this cluster's own, the daemon on a socket of its own
mkdir -p "$work/munge" && chown munge:munge "$work/munge" && chmod 755 "$work/munge"
runuser -u munge -- mungekey --create --keyfile="$work/munge/munge.key" --force
socket="$work/munge/munge.socket"
runuser -u munge -- munged --key-file="$work/munge/munge.key" --socket="$socket" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
    --seed-file="$work/munge/munged.seed" || unavailable "munged did not start"
cp "$work/munge/munged.pid" "$work/munged.pid"

host=$(hostname -s)
cpus=$(nproc)
cat >"$conf/slurm.conf" <<EOF
ClusterName=honker-check
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$conf/slurm.conf"
slurmctld || unavailable "slurmctld did not start ($(tail -3 "$work/log/slurmctld.log" 2>/dev/null))"
slurmd || unavailable "slurmd did not start ($(tail -3 "$work/log/slurmd.log" 2>/dev/null))"
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 1
done
sinfo -h -o %T | grep -q idle || unavailable "the node never came up ($(sinfo -h 2>&1))"
echo "slurm check: a one-node cluster on $host ($cpus CPUs)"

cd "$work"
array=$(sbatch --parsable --array=1-4 "$root/examples/cluster/sweep.slurm" "$sweep")
merge=$(sbatch --parsable --dependency="afterok:$array" --output=out/slurm-merge.log \
    --wrap 'honker sweep merge out/shards/* --out out/sweep')
echo "slurm check: job array $array (4 shards), merge job $merge"
start=$(date +%s)
while squeue -h -j "$array,$merge" 2>/dev/null | grep -q .; do
    if [ $(($(date +%s) - start)) -gt 1800 ]; then
        echo "slurm check: FAILED: the jobs did not finish in 30 minutes" >&2
        squeue
        exit 1
    fi
    sleep 2
done
states=$(for j in "$array" "$merge"; do scontrol -o show job "$j"; done 2>/dev/null |
    grep -o 'JobState=[A-Z_]*' | sort | uniq -c | tr -s ' \n' ' ' || true)
echo "slurm check: jobs finished in $(($(date +%s) - start)) s:$states"
if [ "$(echo "$states" | grep -o 'JobState=[A-Z_]*' | sort -u)" != JobState=COMPLETED ]; then
    echo "slurm check: FAILED: not every job completed" >&2
    tail -n 5 out/slurm-*.log >&2 || true
    exit 1
fi
if [ ! -f out/sweep/runs.csv ]; then
    echo "slurm check: FAILED: no merged runs.csv" >&2
    tail -n 5 out/slurm-*.log >&2 || true
    exit 1
fi
honker sweep "$sweep" --out out/unsharded >/dev/null
if cmp out/sweep/runs.csv out/unsharded/runs.csv; then
    echo "slurm check: the merged runs.csv ($(($(wc -l <out/sweep/runs.csv) - 1)) runs) equals the unsharded sweep's byte for byte"
else
    echo "slurm check: FAILED: the merged runs.csv differs from the unsharded sweep's" >&2
    exit 1
fi
