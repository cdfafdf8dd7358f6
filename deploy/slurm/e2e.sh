#!/usr/bin/env bash
# End-to-end check of the Slurm array on this machine: starts a single-node
# Slurm cluster (Debian's slurm-wlm and munge, installed if missing), submits
# a 3-task array campaign of worlds/cross-2.toml (under disturbances and mass errors), waits, merges the shard
# files and checks the merge against the unsharded campaign; stops what it
# started. Needs root (the daemons) and the package registry (first run).
#
#   deploy/slurm/e2e.sh [TRIALS]        (default 30)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
trials=${1:-30}
seed=1
shards=3
model=(--noise 0.05 --mass-error 0.1)
world=$repo/worlds/cross-2.toml

[ "$(id -u)" = 0 ] || { echo "error: e2e.sh starts slurmctld, slurmd and munged: run it as root" >&2; exit 2; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null
fi

echo "== building smcplan (release)"
cargo build --release --quiet --manifest-path "$repo/Cargo.toml"
smcplan=$repo/target/release/smcplan

work=$(mktemp -d /tmp/smcplan-slurm.XXXXXX)
chmod 755 "$work"
started=()
cleanup() {
    local rc=$?
    for pidfile in "${started[@]}"; do
        [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
    done
    sleep 1
    if [ $rc -ne 0 ]; then
        echo "== failed (rc $rc); daemon logs in $work" >&2
    else
        rm -rf "$work"
    fi
    exit $rc
}
trap cleanup EXIT

echo "== munge"
if ! pgrep -x munged >/dev/null; then
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge /etc/munge
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
        chown munge:munge /etc/munge/munge.key
        chmod 0400 /etc/munge/munge.key
    fi
    runuser -u munge -- munged --pid-file=/run/munge/munged.pid
    started+=(/run/munge/munged.pid)
fi

echo "== slurm (one node, $(nproc) CPUs, state under $work)"
host=$(hostname -s)
mkdir -p "$work/state" "$work/spool" "$work/out"
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=smcplan-e2e
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/linear
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=e2e Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$SLURM_CONF"
started+=("$work/slurmctld.pid")
slurmd -f "$SLURM_CONF"
started+=("$work/slurmd.pid")
for _ in $(seq 60); do
    state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
    case $state in idle*|mix*|alloc*) break ;; esac
    sleep 1
done
sinfo

echo "== sbatch --array=0-$((shards - 1)): $trials trials of cross-2 in $shards shards"
sbatch --wait --array=0-$((shards - 1)) --chdir "$work" --export=ALL,SMCPLAN="$smcplan" \
    "$repo/deploy/slurm/campaign.sbatch" "$world" "$trials" "$seed" "$work/out" "${model[@]}"
ls -l "$work/out"

echo "== merge"
"$smcplan" merge "$work"/out/shard-*.json --out "$work/merged.json" | head -3

echo "== the unsharded campaign"
"$smcplan" validate "$world" --trials "$trials" --seed "$seed" "${model[@]}" --out "$work/whole.json" | head -1

if cmp -s "$work/merged.json" "$work/whole.json"; then
    echo "ok: the merge of $shards Slurm shards equals the unsharded campaign ($trials trials)"
else
    diff <(tr ',' '\n' < "$work/merged.json") <(tr ',' '\n' < "$work/whole.json") | head -20
    echo "error: the merged campaign differs from the unsharded one" >&2
    exit 1
fi
