#!/usr/bin/env bash
# Brings up a one-node Slurm cluster on this machine (slurmctld and slurmd on localhost) from
# Debian's slurm-wlm and munge, as root, with its own configuration, state and ports under
# $SP120_SLURM_DIR (default /tmp/sp120-slurm), so that it never touches a Slurm already here.
# Prints the SLURM_CONF line the clients need. Idempotent: a running cluster is left as it is.
#   eval "$(bash tests/slurm/up.sh)"; sinfo; bash tests/slurm/down.sh
set -euo pipefail
dir="${SP120_SLURM_DIR:-/tmp/sp120-slurm}"
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"

if [ "$(id -u)" != 0 ]; then
  echo "tests/slurm/up.sh: must run as root (it starts munged, slurmctld and slurmd)" >&2
  exit 1
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >&2 || {
    apt-get update -q >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >&2
  }
fi

if [ -f "$conf" ] && sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
  echo "export SLURM_CONF=$conf"
  exit 0
fi

# munge: the key the package made (or a new one), the daemon on its usual socket.
if [ ! -s /etc/munge/munge.key ]; then
  runuser -u munge -- mungekey --create --keyfile=/etc/munge/munge.key >&2
fi
mkdir -p /run/munge && chown munge:munge /run/munge
if ! munge -n </dev/null >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged >&2
fi
munge -n </dev/null | unmunge >/dev/null

node="$(hostname -s)"
mkdir -p "$dir/state" "$dir/spool"
cat >"$conf" <<CONF
# One node, no accounting, no cgroups: only what a job array with a dependency needs.
ClusterName=sp120
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=${SP120_SLURMCTLD_PORT:-6917}
SlurmdPort=${SP120_SLURMD_PORT:-6918}
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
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
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -f "$conf" >&2
slurmd -f "$conf" -N "$node" >&2
for _ in $(seq 60); do
  if sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
    echo "export SLURM_CONF=$conf"
    exit 0
  fi
  sleep 1
done
echo "tests/slurm/up.sh: the node did not come up in 60 s" >&2
sinfo >&2 || true
tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
exit 1
