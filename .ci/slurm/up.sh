#!/usr/bin/env bash
# Single-node Slurm on 127.0.0.1 for granlog's CI and for trying sweeps on a
# laptop: munged, slurmctld and slurmd started in the background (no
# systemd, no cgroups, no accounting database) from a generated slurm.conf.
#
#   sudo .ci/slurm/up.sh        # as root: installs the Debian packages if missing;
#                               # daemons run as munge/slurm/root like a real site
#   .ci/slurm/up.sh             # as a user: packages must be installed; all runs as you
#   export SLURM_CONF=$PREFIX/etc/slurm.conf   # then sbatch/squeue/scontrol work
#   .ci/slurm/down.sh [--purge]
#
# Knobs: PREFIX (default /tmp/granlog-slurm[-$USER]), CPUS (default: slurmd -C),
# MAX_ARRAY_SIZE (default 1001, Slurm's own default), CTLD_PORT (6817),
# SLURMD_PORT (6818), INSTALL=0 to never apt-get.
set -euo pipefail

ME=$(id -un)
if [ "$(id -u)" = 0 ]; then MODE=root; PREFIX=${PREFIX:-/tmp/granlog-slurm}
else MODE=user; PREFIX=${PREFIX:-/tmp/granlog-slurm-$ME}; fi
CTLD_PORT=${CTLD_PORT:-6817}
SLURMD_PORT=${SLURMD_PORT:-6818}
MAX_ARRAY_SIZE=${MAX_ARRAY_SIZE:-1001}
NODE=$(hostname -s)          # slurmd finds its NodeName line by short hostname
t0=$(date +%s.%N)

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  if [ "$MODE" != root ] || [ "${INSTALL:-1}" != 1 ]; then
    echo "up.sh: install slurmctld slurmd slurm-client munge first (or run as root)" >&2; exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  # Without an init system the postinst scripts cannot start the services;
  # policy-rc.d says so and they carry on, which is what we want.
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
fi

ETC=$PREFIX/etc; RUN=$PREFIX/run; LOG=$PREFIX/log; STATE=$PREFIX/state
mkdir -p "$ETC" "$RUN" "$LOG" "$STATE/ctld" "$STATE/d"
chmod 755 "$PREFIX" "$ETC" "$RUN" "$LOG"

# ---- munge: one key, a socket the clients find without flags (root mode)
if [ "$MODE" = root ]; then
  SLURM_USER=slurm; SLURMD_USER=root
  MKEY=/etc/munge/munge.key; MRUN=/run/munge
  install -d -o munge -g munge -m 0755 "$MRUN"
  install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge /etc/munge
  [ -s "$MKEY" ] || dd if=/dev/urandom of="$MKEY" bs=1 count=1024 status=none
  chown munge:munge "$MKEY"; chmod 0400 "$MKEY"
  MLOG=/var/log/munge/munged.log; MSEED=/var/lib/munge/munged.seed
  chown -R slurm:slurm "$STATE/ctld" "$LOG"
else
  SLURM_USER=$ME; SLURMD_USER=$ME
  MRUN=$RUN/munge; mkdir -p "$MRUN" "$PREFIX/munge"; chmod 700 "$PREFIX/munge"
  MKEY=$PREFIX/munge/munge.key
  [ -s "$MKEY" ] || dd if=/dev/urandom of="$MKEY" bs=1 count=1024 status=none
  chmod 0400 "$MKEY"
  MLOG=$PREFIX/munge/munged.log; MSEED=$PREFIX/munge/munged.seed
fi
MSOCK=$MRUN/munge.socket.2
munge_ok() { munge -n -S "$MSOCK" 2>/dev/null | unmunge -S "$MSOCK" >/dev/null 2>&1; }
if [ -S "$MSOCK" ] && munge_ok; then
  echo "munged already running"
else
  margs=(--socket="$MSOCK" --key-file="$MKEY" --log-file="$MLOG" --seed-file="$MSEED" --pid-file="$MRUN/munged.pid")
  if [ "$MODE" = root ]; then runuser -u munge -- munged "${margs[@]}"; else munged "${margs[@]}"; fi
fi
for _ in $(seq 50); do munge_ok && break; sleep 0.1; done
munge_ok || { echo "up.sh: munge self-test failed; see $MLOG" >&2; exit 1; }

# ---- slurm.conf. slurmd -C gives the node's real sockets/cores/threads
# (a bare CPUs=N makes slurmd complain that they differ from the hardware).
if [ -n "${CPUS:-}" ]; then NODELINE="NodeName=$NODE CPUs=$CPUS"
else NODELINE=$(slurmd -C | head -1 | sed -E 's/ RealMemory=[0-9]+//'); fi
MEM=$(( $(awk '/MemTotal/{print $2}' /proc/meminfo) / 1024 - 512 ))
cat > "$ETC/slurm.conf" <<CONF
ClusterName=granlog-ci
SlurmctldHost=$NODE(127.0.0.1)
SlurmUser=$SLURM_USER
SlurmdUser=$SLURMD_USER
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MSOCK
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$STATE/ctld/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$LOG/jobcomp.log
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
MaxJobCount=50000
MaxArraySize=$MAX_ARRAY_SIZE
# Finished jobs stay visible to scontrol for 5 min (no accounting DB here).
MinJobAge=300
KillWait=5
InactiveLimit=0
SlurmdTimeout=60
$NODELINE NodeAddr=127.0.0.1 RealMemory=$MEM State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
export SLURM_CONF=$ETC/slurm.conf

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
# -c: a clean start, ignoring the job state of an earlier cluster in PREFIX.
alive "$STATE/ctld/slurmctld.pid" || slurmctld -f "$SLURM_CONF" -c
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.1; done
scontrol ping | grep -q 'is UP' || { echo "up.sh: slurmctld not up; $LOG/slurmctld.log:" >&2; tail -20 "$LOG/slurmctld.log" >&2; exit 1; }
alive "$RUN/slurmd.pid" || slurmd -f "$SLURM_CONF" -N "$NODE"
st=
for _ in $(seq 150); do
  st=$(sinfo -h -n "$NODE" -o %T 2>/dev/null || true)
  [ "$st" = idle ] && break; sleep 0.1
done
[ "$st" = idle ] || { echo "up.sh: node $NODE is '$st', not idle; $LOG/slurmd.log:" >&2; tail -20 "$LOG/slurmd.log" >&2; exit 1; }
sinfo
awk -v a="$t0" -v b="$(date +%s.%N)" -v m="$MODE" -v p="$PREFIX" 'BEGIN{printf "Slurm up in %.1f s (mode %s, prefix %s)\n", b-a, m, p}'
echo "export SLURM_CONF=$SLURM_CONF"
