#!/usr/bin/env bash
# A single-node Slurm on this machine, for tests and measurements: munged,
# slurmctld and slurmd as plain background processes (no systemd), with
# every file under DIR (DIR and the folders above it must be searchable by
# all users: munged checks its socket's path).
#
#   bash scripts/slurm/local_cluster.sh start DIR [CPUS]   # CPUS declared (default 8)
#   export SLURM_CONF=DIR/slurm.conf                       # then sbatch, squeue, ...
#   bash scripts/slurm/local_cluster.sh stop DIR
#
# Needs Debian's slurmctld slurmd slurm-client munge (22.05). Runs as root
# (SlurmUser=root). `stop` kills exactly the processes `start` recorded.
set -euo pipefail
command=${1:?start or stop}
dir=${2:?a directory for the cluster files}
cpus=${3:-8}

stop() {
  for name in slurmd slurmctld munged; do
    if [ -f "$dir/$name.pid.own" ]; then
      pid=$(cat "$dir/$name.pid.own")
      kill "$pid" 2> /dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2> /dev/null || true
      rm -f "$dir/$name.pid.own"
    fi
  done
}

if [ "$command" = stop ]; then
  stop
  exit 0
fi
[ "$command" = start ] || { echo "usage: $0 start|stop DIR [CPUS]" >&2; exit 2; }

mkdir -p "$dir"/{state,spool,log,munge}
dir=$(cd "$dir" && pwd)
host=$(hostname)
# A fresh key for this cluster only.
head -c 1024 /dev/urandom > "$dir/munge/munge.key"
chmod 600 "$dir/munge/munge.key"
cat > "$dir/slurm.conf" << CONF
ClusterName=rtxlocal
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmctldPort=${SLURMCTLD_PORT:-16817}
SlurmdPort=${SLURMD_PORT:-16818}
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerParameters=batch_sched_delay=0
SlurmdParameters=config_overrides
MinJobAge=600
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf

# Daemons in the foreground of their own background processes, output to
# files (a caller reading a pipe would otherwise hang), PIDs recorded.
munged --foreground --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/seed" > "$dir/log/munged.out" 2>&1 &
echo $! > "$dir/munged.pid.own"
for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done
if ! kill -0 "$(cat "$dir/munged.pid.own")" 2> /dev/null; then
  # munged refuses a socket whose folders are not searchable by all.
  echo "local_cluster: munged did not start:" >&2
  tail -n 3 "$dir/log/munged.out" >&2
  stop
  exit 1
fi
slurmctld -D -i > "$dir/log/slurmctld.out" 2>&1 &
echo $! > "$dir/slurmctld.pid.own"
slurmd -D > "$dir/log/slurmd.out" 2>&1 &
echo $! > "$dir/slurmd.pid.own"
for _ in $(seq 300); do
  if timeout 5 sinfo -h -o %t 2> /dev/null | grep -qx idle; then
    echo "export SLURM_CONF=$dir/slurm.conf"
    exit 0
  fi
  sleep 0.1
done
echo "local_cluster: the node did not come up; logs in $dir/log" >&2
tail -n 20 "$dir"/log/*.out >&2 || true
stop
exit 1
