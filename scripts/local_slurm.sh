#!/usr/bin/env bash
# A private single-node Slurm cluster on localhost (munged + slurmctld + slurmd), all state in
# one folder, for testing `clothloop bench --slurm` for real (docs/benchmark.md "Sharding and
# Slurm"). Needs Debian's slurm-wlm and munge (apt-get install slurm-wlm munge) and root (slurmd
# starts job steps as the submitting user).
#
#   bash scripts/local_slurm.sh start DIR [CPUS]   # prints: export SLURM_CONF=DIR/slurm.conf
#   bash scripts/local_slurm.sh stop DIR           # stops the daemons started in DIR
#
# Nothing outside DIR is touched: its own munge key and socket, its own ports (chosen free),
# cgroup-free plugins (proctrack/linuxproc, task/none), no accounting.
set -euo pipefail
action=${1:?usage: local_slurm.sh start|stop DIR [CPUS]}
dir=${2:?usage: local_slurm.sh start|stop DIR [CPUS]}

stop() {
  for daemon in slurmd slurmctld munged; do
    pidfile="$dir/$daemon.pid"
    if [ -s "$pidfile" ]; then
      pid=$(cat "$pidfile")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$pidfile"
    fi
  done
}

if [ "$action" = stop ]; then stop; exit 0; fi
[ "$action" = start ] || { echo "local_slurm.sh: unknown action '$action'" >&2; exit 2; }
for tool in munged slurmctld slurmd sinfo; do
  command -v "$tool" >/dev/null || { echo "local_slurm.sh: $tool not installed (apt-get install slurm-wlm munge)" >&2; exit 3; }
done
[ "$(id -u)" -eq 0 ] || { echo "local_slurm.sh: must run as root" >&2; exit 3; }
cpus=${3:-$(nproc)}
mkdir -p "$dir"/{munge,state,spool}
dir=$(cd "$dir" && pwd)
# Unix socket paths (munge's, slurmd's job step sockets in its spool) are limited to 108 bytes.
[ ${#dir} -le 60 ] || { echo "local_slurm.sh: DIR must be at most 60 characters (unix sockets live in it): $dir" >&2; exit 2; }
chmod 700 "$dir/munge"

# A free TCP port pair: the first port p with p and p+1 both unused.
port=$((20000 + $$ % 20000))
while ss -ltn | awk '{print $4}' | grep -Eq ":($port|$((port + 1)))\$"; do port=$((port + 2)); done

dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/munge.seed"

cat > "$dir/slurm.conf" <<EOF
ClusterName=clothloop-local
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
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
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
SlurmdTimeout=30
MinJobAge=10
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$dir/slurm.conf"
slurmctld -i -f "$SLURM_CONF"
slurmd -N localhost -f "$SLURM_CONF"
# Ready when the node is idle (a few seconds).
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %t 2>/dev/null || true)
  [ "$state" = idle ] && { echo "export SLURM_CONF=$SLURM_CONF"; exit 0; }
  sleep 0.2
done
echo "local_slurm.sh: the node did not become idle (state '$state'); see $dir/*.log" >&2
stop
exit 1
