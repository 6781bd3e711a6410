#!/usr/bin/env bash
# Stops the daemons .ci/slurm/up.sh started (same PREFIX and mode), by their
# PID files only: TERM, then KILL after 10 s.
#   .ci/slurm/down.sh            # keep logs and state
#   .ci/slurm/down.sh --purge    # also remove PREFIX
set -uo pipefail
ME=$(id -un)
if [ "$(id -u)" = 0 ]; then PREFIX=${PREFIX:-/tmp/granlog-slurm}; MRUN=/run/munge
else PREFIX=${PREFIX:-/tmp/granlog-slurm-$ME}; MRUN=$PREFIX/run/munge; fi

pids=(); names=()
for spec in "slurmd:$PREFIX/run/slurmd.pid" "slurmctld:$PREFIX/state/ctld/slurmctld.pid" "munged:$MRUN/munged.pid"; do
  n=${spec%%:*}; f=${spec#*:}
  [ -s "$f" ] || continue
  p=$(cat "$f")
  if kill -0 "$p" 2>/dev/null; then kill -TERM "$p"; pids+=("$p"); names+=("$n"); fi
  rm -f "$f"
done
for i in "${!pids[@]}"; do
  p=${pids[$i]}
  for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$p" 2>/dev/null; then echo "${names[$i]} ($p) ignored TERM, sending KILL"; kill -KILL "$p"; fi
  echo "stopped ${names[$i]} (pid $p)"
done
rm -f "$MRUN/munge.socket.2" "$MRUN/munge.socket.2.lock"
if [ "${1:-}" = --purge ]; then rm -rf "$PREFIX"; echo "removed $PREFIX"; fi
exit 0
