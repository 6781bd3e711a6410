#!/usr/bin/env bash
# Takes down what .ci/slurm/cluster-up.sh made (same PREFIX): the slurmds,
# slurmctld and munged by their PID files (TERM, then KILL after 10 s), any
# process still inside a node's network namespace (a job's, listed by
# `ip netns pids`), the namespaces glc-n1..3, the veths and the bridge
# glc-br0. Safe to run twice; exits 0.
#   .ci/slurm/cluster-down.sh            # keep logs and state in PREFIX
#   .ci/slurm/cluster-down.sh --purge    # also remove PREFIX
set -uo pipefail
PREFIX=${PREFIX:-/tmp/granlog-cluster}
BR=glc-br0

stop_pids() {   # NAME PID...: TERM, wait up to 10 s, then KILL
  local name=$1; shift
  [ $# -gt 0 ] || return 0
  kill -TERM "$@" 2>/dev/null
  for _ in $(seq 100); do
    local left=0
    for p in "$@"; do kill -0 "$p" 2>/dev/null && left=1; done
    [ $left = 0 ] && break; sleep 0.1
  done
  for p in "$@"; do
    if kill -0 "$p" 2>/dev/null; then echo "$name ($p) ignored TERM, sending KILL"; kill -KILL "$p"; fi
  done
  echo "stopped $name (pid $*)"
}
pid_of() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null && cat "$1"; }

for i in 1 2 3; do
  node=gl-n$i
  p=$(pid_of "$PREFIX/nodes/$node/slurmd.pid") && stop_pids "slurmd $node" "$p"
  rm -f "$PREFIX/nodes/$node/slurmd.pid"
  if ip netns list 2>/dev/null | grep -qw "glc-n$i"; then
    # What is left in the node (a job's slurmstepd and task) goes with it.
    mapfile -t left < <(ip netns pids "glc-n$i" 2>/dev/null)
    [ ${#left[@]} -gt 0 ] && stop_pids "processes of $node" "${left[@]}"
    ip netns del "glc-n$i" && echo "removed namespace glc-n$i"
  fi
  ip link del "glc-v$i" 2>/dev/null && echo "removed glc-v$i"
done
p=$(pid_of "$PREFIX/state/ctld/slurmctld.pid") && stop_pids slurmctld "$p"
rm -f "$PREFIX/state/ctld/slurmctld.pid"
p=$(pid_of "$PREFIX/munge/munged.pid") && stop_pids munged "$p"
rm -f "$PREFIX/munge/munged.pid" "$PREFIX/munge/munge.socket.2" "$PREFIX/munge/munge.socket.2.lock"
ip link del "$BR" 2>/dev/null && echo "removed bridge $BR"
# A tmpfs a test mounted under the shared directory goes too.
if [ -d "$PREFIX" ]; then
  findmnt -rn -o TARGET | grep "^$PREFIX/" | sort -r | while read -r m; do umount "$m" && echo "unmounted $m"; done
fi
if [ "${1:-}" = --purge ]; then rm -rf "$PREFIX"; echo "removed $PREFIX"; fi
exit 0
