#!/usr/bin/env bash
# The analysis wing never depends on the simulator: the normal and build
# dependency trees of these crates must not contain granlog-sim
# (ARCHITECTURE.md). granlog-analysis reads logs; granlog-sweep runs jobs
# without knowing what they compute (the binary supplies the simulation
# behind its TaskConfig and TaskRunner traits); granlog-repro is the paper's
# science, given the simulator's configs through its Simulator trait; the
# Python package reads logs as the analysis wing does.
set -euo pipefail
cd "$(dirname "$0")/../.."
# granlog-analysis's tests too (dev edges): they write their synthetic logs
# with the mcap crate, not the simulator's recorder.
for crate in granlog-analysis granlog-sweep granlog-repro granlog-python; do
  edges=normal,build
  [ "$crate" = granlog-analysis ] && edges=normal,build,dev
  tree=$(cargo tree -p "$crate" --edges "$edges" --prefix none)
  if grep -q '^granlog-sim ' <<<"$tree"; then
    echo "FAIL: $crate depends on granlog-sim (edges $edges)" >&2
    cargo tree -p "$crate" -i granlog-sim --edges "$edges" >&2 || true
    exit 1
  fi
  echo "ok: $crate does not depend on granlog-sim (edges $edges)"
done
