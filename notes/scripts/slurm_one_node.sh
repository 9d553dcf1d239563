#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying job sets by hand (the same configuration
# as tests/slurm_cluster.rs, which starts its own). Needs root and the Debian packages slurm-wlm
# and munge (.ci/run installs them).
#
#   notes/scripts/slurm_one_node.sh start DIR    # munged, slurmctld, slurmd; files in DIR
#   export SLURM_CONF=DIR/slurm.conf             # then sbatch, squeue, DIR2/submit.sh work
#   notes/scripts/slurm_one_node.sh stop DIR     # stops the three daemons by their pids
set -euo pipefail
PATH="$PATH:/usr/sbin:/sbin"
cmd=${1:?usage: slurm_one_node.sh start|stop DIR}
dir=$(realpath -m "${2:?usage: slurm_one_node.sh start|stop DIR}")

if [ "$cmd" = stop ]; then
  for d in slurmd slurmctld munged; do
    if [ -f "$dir/$d.bgpid" ]; then
      kill "$(cat "$dir/$d.bgpid")" 2>/dev/null || true
      rm -f "$dir/$d.bgpid"
      sleep 1
    fi
  done
  exit 0
fi
[ "$cmd" = start ] || { echo "slurm_one_node.sh: start or stop, not '$cmd'" >&2; exit 2; }
[ ! -e "$dir" ] || { echo "slurm_one_node.sh: $dir exists; give a new folder" >&2; exit 2; }
mkdir -p "$dir"/{munge,state,spool,log}
chmod 700 "$dir/munge"
mungekey --create --keyfile "$dir/munge/munge.key"
chmod 755 "$dir/munge"
munged --foreground --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/munged.seed" >"$dir/log/munged.out" 2>&1 &
echo $! >"$dir/munged.bgpid"
for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done

host=$(hostname -s)
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
mem=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
cat >"$dir/slurm.conf" <<EOF
ClusterName=kneadertest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$(port)
SlurmdPort=$(port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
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
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$dir/slurm.conf" >"$dir/log/slurmctld.out" 2>&1 &
echo $! >"$dir/slurmctld.bgpid"
slurmd -D -f "$dir/slurm.conf" -N "$host" >"$dir/log/slurmd.out" 2>&1 &
echo $! >"$dir/slurmd.bgpid"
for _ in $(seq 100); do
  [ "$(SLURM_CONF=$dir/slurm.conf sinfo -h -o %T 2>/dev/null)" = idle ] && break
  sleep 0.2
done
SLURM_CONF="$dir/slurm.conf" sinfo
echo "export SLURM_CONF=$dir/slurm.conf"
