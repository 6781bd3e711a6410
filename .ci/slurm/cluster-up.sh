#!/usr/bin/env bash
# A 3-node Slurm cluster on this one machine, as separate hosts: each node
# (gl-n1..gl-n3) is a network namespace with its own address on a bridge
# this script creates, its own hostname (UTS namespace), its own slurmd
# spool and a node-local scratch directory mounted at $PREFIX/local in its
# own mount namespace. $PREFIX/shared stands for the cluster's shared file
# system. munged and slurmctld run in the root namespace, on the bridge's
# address. Traffic goes only to the addresses made here (NET.1, NET.11-13).
#
#   .ci/slurm/cluster-up.sh        # as root (namespaces need it); apt-gets what is missing
#   export SLURM_CONF=$PREFIX/etc/slurm.conf
#   .ci/slurm/cluster-down.sh      # by PID file and by name of what this made; safe twice
#
# Knobs: PREFIX (default /tmp/granlog-cluster), NET (default 10.213.0, a /24
# this script owns), CTLD_PORT (6827), SLURMD_PORT (6828), INSTALL=0.
# Ports, munge key and socket, slurm.conf and state all differ from the
# single-node up.sh (6817/6818, /etc/munge, /tmp/granlog-ci-slurm), so
# the two can run one after the other, or side by side.
#
# Exit 2: network namespaces are unavailable here (not root, no ip netns).
set -euo pipefail
PREFIX=${PREFIX:-/tmp/granlog-cluster}
NET=${NET:-10.213.0}
CTLD_PORT=${CTLD_PORT:-6827}
SLURMD_PORT=${SLURMD_PORT:-6828}
BR=glc-br0
NODES=(gl-n1 gl-n2 gl-n3)
CTL=$(hostname -s)           # slurmctld checks SlurmctldHost against its short hostname
t0=$(date +%s.%N)
say() { echo "[cluster-up] $*"; }

if [ "$(id -u)" != 0 ]; then echo "cluster-up.sh: network namespaces need root" >&2; exit 2; fi
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
   || ! command -v munged >/dev/null || ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then
  [ "${INSTALL:-1}" = 1 ] || { echo "cluster-up.sh: install slurmctld slurmd slurm-client munge iproute2 util-linux" >&2; exit 1; }
  export DEBIAN_FRONTEND=noninteractive
  # No init system: the postinst scripts cannot start services and say so.
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge iproute2 util-linux >/dev/null
fi
# Probe: can this machine make a network namespace at all?
if ! ip netns add glc-probe 2>/dev/null; then
  echo "cluster-up.sh: network namespaces are not available here (ip netns add failed)" >&2; exit 2
fi
ip netns del glc-probe

ETC=$PREFIX/etc; RUN=$PREFIX/run; LOG=$PREFIX/log; STATE=$PREFIX/state; MDIR=$PREFIX/munge
mkdir -p "$ETC" "$RUN" "$LOG" "$STATE/ctld" "$PREFIX/shared" "$PREFIX/local" "$MDIR"
chmod 755 "$PREFIX" "$ETC" "$RUN" "$LOG"
chmod 1777 "$PREFIX/shared"
# The shared file system is a mount point of its own, marked shared, and
# the nodes' copies are its slaves: what a test mounts under it later (a
# full tmpfs, a read-only bind) is seen by every node, as on a real site.
if ! mountpoint -q "$PREFIX/shared"; then mount --bind "$PREFIX/shared" "$PREFIX/shared"; fi
mount --make-shared "$PREFIX/shared"
chown -R slurm:slurm "$STATE/ctld" "$LOG"

# ---- network: a bridge with NET.1 (slurmctld), one veth per node
echo "$NET" > "$RUN/net"
if ! ip link show "$BR" >/dev/null 2>&1; then
  ip link add "$BR" type bridge
  ip addr add "$NET.1/24" dev "$BR"
fi
ip link set "$BR" up
for i in 1 2 3; do
  ns=glc-n$i; node=${NODES[$((i - 1))]}
  if ! ip netns list | grep -qw "$ns"; then
    ip netns add "$ns"
    ip link add "glc-v$i" type veth peer name eth0 netns "$ns"
    ip link set "glc-v$i" master "$BR" up
    ip -n "$ns" addr add "$NET.1$i/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set lo up
  fi
  mkdir -p "$PREFIX/nodes/$node/spool" "$PREFIX/nodes/$node/scratch"
  chmod 1777 "$PREFIX/nodes/$node/scratch"
done
# The nodes' /etc/hosts (bind-mounted over it in each node's mount namespace).
{ echo "127.0.0.1 localhost"; echo "$NET.1 $CTL"; for j in 1 2 3; do echo "$NET.1$j ${NODES[$((j - 1))]}"; done; } > "$ETC/hosts"
say "bridge $BR $NET.1/24, nodes ${NODES[*]} at $NET.11-13"

# ---- munge: a key and socket of this cluster's own (not /etc/munge)
MKEY=$MDIR/munge.key; MSOCK=$MDIR/munge.socket.2
[ -s "$MKEY" ] || dd if=/dev/urandom of="$MKEY" bs=1 count=1024 status=none
chown -R munge:munge "$MDIR"; chmod 0700 "$MDIR"; chmod 0400 "$MKEY"
chmod 0755 "$MDIR"   # clients (slurmd, sbatch) reach the socket; munged wants the key dir not writable by others
munge_ok() { munge -n -S "$MSOCK" 2>/dev/null | unmunge -S "$MSOCK" >/dev/null 2>&1; }
alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
if ! munge_ok; then
  runuser -u munge -- munged --socket="$MSOCK" --key-file="$MKEY" --log-file="$MDIR/munged.log" \
    --seed-file="$MDIR/munged.seed" --pid-file="$MDIR/munged.pid"
fi
for _ in $(seq 50); do munge_ok && break; sleep 0.1; done
munge_ok || { echo "cluster-up.sh: munge self-test failed; see $MDIR/munged.log" >&2; exit 1; }

# ---- slurm.conf: CPUs=1 per node (2 real cores shared by 3 nodes);
# config_overrides makes slurmd take the configured size, not the hardware's.
cat > "$ETC/slurm.conf" <<CONF
ClusterName=granlog-cluster
SlurmctldHost=$CTL($NET.1)
SlurmUser=slurm
SlurmdUser=root
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MSOCK
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$PREFIX/nodes/%n/spool
SlurmctldPidFile=$STATE/ctld/slurmctld.pid
SlurmdPidFile=$PREFIX/nodes/%n/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$PREFIX/nodes/%n/slurmd.log
SlurmdParameters=config_overrides
TmpFS=$PREFIX/local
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
JobRequeue=1
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
MaxArraySize=1001
# Finished jobs stay visible to scontrol for the whole CI step (no accounting DB).
MinJobAge=1800
KillWait=2
InactiveLimit=0
SlurmdTimeout=30
NodeName=gl-n1 NodeAddr=$NET.11 CPUs=1 RealMemory=2048 TmpDisk=1024 State=UNKNOWN
NodeName=gl-n2 NodeAddr=$NET.12 CPUs=1 RealMemory=2048 TmpDisk=1024 State=UNKNOWN
NodeName=gl-n3 NodeAddr=$NET.13 CPUs=1 RealMemory=2048 TmpDisk=1024 State=UNKNOWN
PartitionName=cluster Nodes=gl-n[1-3] Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
export SLURM_CONF=$ETC/slurm.conf

alive "$STATE/ctld/slurmctld.pid" || slurmctld -f "$SLURM_CONF" -c
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.1; done
scontrol ping | grep -q 'is UP' || { echo "cluster-up.sh: slurmctld not up:" >&2; tail -20 "$LOG/slurmctld.log" >&2; exit 1; }

# A node's slurmd, and every job it starts, live in the node's network,
# UTS and mount namespaces: hostname gl-nX, $PREFIX/local = its own scratch
# (mounts made there stay in the node; mounts under $PREFIX/shared come in).
start_node() {
  local i=$1 node=${NODES[$(($1 - 1))]}
  alive "$PREFIX/nodes/$node/slurmd.pid" && return 0
  # nsenter, not `ip netns exec`: the latter remounts /sys, hiding the
  # cgroup file system slurmd wants to see.
  nsenter --net="/run/netns/glc-n$i" unshare --uts --mount --propagation slave sh -c '
    hostname "$1" && mount --bind "$2/nodes/$1/scratch" "$2/local" && mount --bind "$2/etc/hosts" /etc/hosts &&
    exec slurmd -f "$3" -N "$1"' sh "$node" "$PREFIX" "$SLURM_CONF"
}
for i in 1 2 3; do start_node "$i"; done
# Run again after a node was lost (its slurmd killed, the node marked down),
# this is the admin's fix: the node's slurmd is back, so it returns to service.
for n in "${NODES[@]}"; do
  if sinfo -h -n "$n" -o %T 2>/dev/null | grep -qx 'down\|drained\|draining'; then
    # slurmd may register in between and return the node to service itself,
    # and resuming an idle node is refused: only a node still down is an error.
    if ! scontrol update nodename="$n" state=resume 2>/dev/null &&
      sinfo -h -n "$n" -o %T 2>/dev/null | grep -qx 'down\|drained\|draining'; then
      echo "cluster-up.sh: $n stays down after state=resume" >&2; exit 1
    fi
  fi
done
wait_idle() {
  local st=
  for _ in $(seq 200); do
    st=$(sinfo -h -N -o '%N %T' 2>/dev/null | awk '$2 !~ /^(idle|allocated|mixed|completing)$/' | head -1)
    [ -z "$st" ] && return 0; sleep 0.1
  done
  echo "cluster-up.sh: a node is not up: $st" >&2; return 1
}
wait_idle || { for n in "${NODES[@]}"; do tail -5 "$PREFIX/nodes/$n/slurmd.log" >&2 || true; done; exit 1; }
sinfo -N -o '%N %T %c %o'
awk -v a="$t0" -v b="$(date +%s.%N)" -v p="$PREFIX" 'BEGIN{printf "[cluster-up] 3 nodes up in %.1f s (prefix %s)\n", b-a, p}'
echo "export SLURM_CONF=$SLURM_CONF"
