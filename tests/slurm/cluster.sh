#!/usr/bin/env bash
# A real single-node Slurm cluster for the tests, in a temporary directory.
#
#   source tests/slurm/cluster.sh; cluster_start DIR; ...; cluster_stop
#
# Installs Debian's slurm-wlm and munge when missing (apt-get; fails with a
# message if that is impossible), writes munge's key and a minimal
# slurm.conf for this host under DIR (loopback only, root as SlurmUser,
# proctrack/linuxproc, task/none, no accounting, ports 16817/16818), starts
# munged, slurmctld and slurmd, and waits until `sinfo` shows the node idle.
# cluster_stop stops exactly the daemons cluster_start started, by the pid
# files under DIR. Clients find the cluster through SLURM_CONF, exported.

cluster_require() {
  local missing=()
  for c in munged slurmctld slurmd sbatch sinfo squeue scancel; do
    command -v "$c" >/dev/null 2>&1 || missing+=("$c")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "slurm: installing slurm-wlm and munge (missing: ${missing[*]})" >&2
  if ! { command -v apt-get >/dev/null 2>&1 &&
    apt-get update -qq >/dev/null &&
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      slurm-wlm munge >/dev/null; }; then
    echo "slurm: FAILED: cannot install slurm-wlm and munge with apt-get" >&2
    return 1
  fi
}

cluster_start() {
  CLUSTER_DIR="$1"
  local d="$CLUSTER_DIR"
  cluster_require || return 1
  mkdir -p "$d/munge" "$d/state" "$d/spool" "$d/log"
  # munge: its own key, socket, pid and log files (as root: --force).
  dd if=/dev/urandom of="$d/munge/munge.key" bs=1024 count=1 status=none
  chmod 600 "$d/munge/munge.key"
  chmod 700 "$d/munge"
  munged --force --key-file="$d/munge/munge.key" --socket="$d/munge/munge.socket" \
    --pid-file="$d/munge/munged.pid" --log-file="$d/log/munged.log" \
    --seed-file="$d/munge/munge.seed" || { echo "slurm: munged did not start" >&2; return 1; }
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  cat >"$d/slurm.conf" <<CONF
ClusterName=shoaltest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf"
  slurmctld -c -f "$SLURM_CONF" || { echo "slurm: slurmctld did not start" >&2; return 1; }
  slurmd -f "$SLURM_CONF" || { echo "slurm: slurmd did not start" >&2; return 1; }
  local k
  for k in $(seq 1 60); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qx 'idle'; then
      return 0
    fi
    sleep 1
  done
  echo "slurm: the node did not become idle in 60 s; logs in $d/log" >&2
  sinfo >&2 || true
  return 1
}

# Stops the daemons named by the pid files under CLUSTER_DIR, and waits.
cluster_stop() {
  local d="${CLUSTER_DIR:-}" f pid
  [ -n "$d" ] || return 0
  for f in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    [ -s "$f" ] || continue
    pid=$(cat "$f")
    kill "$pid" 2>/dev/null || continue
    for _ in $(seq 1 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null || true
  done
}
