#!/usr/bin/env bash
# Install and start a one-node Slurm cluster on this (Debian) machine, for the farm test:
# slurm-wlm + munge from apt, a slurm.conf for `localhost` with all of this machine's CPUs in one
# default partition, munged as the `munge` user, slurmctld and slurmd as root (no systemd needed).
# Needs root. Idempotent: a cluster that already answers is left alone.
# Usage: scripts/slurm-up.sh        (prints "slurm up: ..." when the node accepts jobs)
set -euo pipefail

log() { echo "slurm-up: $*" >&2; }

if command -v sinfo >/dev/null 2>&1 && sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
  log "a Slurm cluster already answers: $(sinfo -h -o '%P %D %T' | head -1)"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  log "needs root (apt-get, daemons); run it as root or with sudo"
  exit 1
fi

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  log "installing slurm-wlm and munge (apt)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

# munge: a key, its run folder, the daemon as the munge user.
if [ ! -s /etc/munge/munge.key ]; then
  log "creating /etc/munge/munge.key"
  if command -v mungekey >/dev/null 2>&1; then
    mungekey --create --keyfile=/etc/munge/munge.key
  else
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 755 /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  log "starting munged"
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 1 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    sleep 0.1
  done
fi
munge -n | unmunge >/dev/null

# slurm.conf for this one node: its CPUs and 90 % of its memory.
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat >/etc/slurm/slurm.conf <<CONF
# Written by brume's scripts/slurm-up.sh: a one-node test cluster.
ClusterName=brume-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SchedulerParameters=defer_batch
MinJobAge=300
NodeName=localhost CPUs=${cpus} RealMemory=${mem_mb} State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
# Older/newer packages look in one or the other place.
[ -d /etc/slurm-llnl ] && ln -sf /etc/slurm/slurm.conf /etc/slurm-llnl/slurm.conf

if ! pgrep -x slurmctld >/dev/null; then
  log "starting slurmctld"
  /usr/sbin/slurmctld
fi
if ! pgrep -x slurmd >/dev/null; then
  log "starting slurmd"
  /usr/sbin/slurmd -N localhost
fi

for _ in $(seq 1 120); do
  state=$(sinfo -h -o '%T' 2>/dev/null | head -1 || true)
  case "$state" in
    idle | mixed | allocated)
      echo "slurm up: partition main, node localhost, ${cpus} CPUs, ${mem_mb} MB ($state)"
      exit 0
      ;;
  esac
  sleep 0.5
done
log "the node did not become idle within 60 s (state: ${state:-none}); logs:"
tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
exit 1
