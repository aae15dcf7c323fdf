#!/usr/bin/env bash
# Starts a single-node Slurm cluster on this machine, localhost only, from Debian's
# packages (slurmctld, slurmd, munge, slurm-client; Debian bookworm ships Slurm 22.05), for
# testing `lense eval ... --shard` job arrays (scripts/slurm/test.sh). Needs root.
#
# It installs the packages when missing, writes a munge key if there is none, writes
# /etc/slurm/slurm.conf (one node `localhost` with this machine's CPUs, one partition
# `lense`, no cgroups, no accounting), starts munged, slurmctld and slurmd, and waits until
# `sinfo` shows the node idle. Exits non-zero, with the daemons' logs, when it does not.
#
#   sudo bash scripts/slurm/start-local-cluster.sh          # start (idempotent)
#   sudo bash scripts/slurm/start-local-cluster.sh --stop   # stop the daemons it started
set -euo pipefail

state=${LENSE_SLURM_STATE:-/var/spool/lense-slurm}
conf=/etc/slurm/slurm.conf
timeout=${LENSE_SLURM_START_TIMEOUT:-60}

die() {
    echo "start-local-cluster: $*" >&2
    for log in "$state"/slurmctld.log "$state"/slurmd.log; do
        [[ -f $log ]] && { echo "--- $log (last lines)" >&2; tail -n 20 "$log" >&2; }
    done
    exit 1
}

stop() {
    for pidfile in "$state"/slurmd.pid "$state"/slurmctld.pid; do
        if [[ -f $pidfile ]]; then
            kill "$(cat "$pidfile")" 2>/dev/null || true
            rm -f "$pidfile"
        fi
    done
}

if [[ ${1:-} == --stop ]]; then
    stop
    exit 0
fi

[[ $(id -u) == 0 ]] || die "needs root (it installs packages and starts daemons)"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
    ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q || die "apt-get update failed"
    apt-get install -y -q slurmctld slurmd munge slurm-client || die "apt-get install failed"
fi

# munge: one key, readable by the munge user only.
if [[ ! -s /etc/munge/munge.key ]]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown munge:munge /run/munge /var/lib/munge /var/log/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged || die "munged did not start"
    for _ in $(seq 1 20); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.5
    done
    munge -n | unmunge >/dev/null || die "munge does not authenticate"
fi

cpus=$(nproc)
mkdir -p "$state"/slurmctld "$state"/slurmd /etc/slurm
cat >"$conf" <<EOF
# Written by lense's scripts/slurm/start-local-cluster.sh: a localhost-only test cluster.
ClusterName=lense
SlurmctldHost=localhost
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$state/slurmctld
SlurmdSpoolDir=$state/slurmd
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=3600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=lense Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

running() { [[ -f $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }
running "$state"/slurmctld.pid || /usr/sbin/slurmctld || die "slurmctld did not start"
running "$state"/slurmd.pid || /usr/sbin/slurmd || die "slurmd did not start"

for _ in $(seq 1 "$timeout"); do
    node_state=$(sinfo --noheader --nodes=localhost --format=%t 2>/dev/null || true)
    case $node_state in
    idle | mix | alloc)
        echo "start-local-cluster: node localhost is $node_state ($cpus CPUs), partition lense"
        exit 0
        ;;
    down* | drain* | fail*)
        scontrol update NodeName=localhost State=RESUME 2>/dev/null || true
        ;;
    esac
    sleep 1
done
die "the node did not become idle within ${timeout}s (sinfo: ${node_state:-no answer})"
