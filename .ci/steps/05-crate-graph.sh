#!/usr/bin/env bash
# The analysis wing never depends on the simulator: granlog-analysis's and
# granlog-sweep's dependency trees must not contain granlog-sim (ARCHITECTURE.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
# Its tests too (dev edges): they write their synthetic logs with the mcap crate.
tree=$(cargo tree -p granlog-analysis --edges normal,build,dev --prefix none)
if grep -q '^granlog-sim ' <<<"$tree"; then
  echo "FAIL: granlog-analysis depends on granlog-sim" >&2
  cargo tree -p granlog-analysis -i granlog-sim >&2 || true
  exit 1
fi
echo "ok: granlog-analysis does not depend on granlog-sim"
# The sweep crate runs jobs without knowing what they compute: the binary
# supplies the simulation behind its TaskConfig and TaskRunner traits.
tree=$(cargo tree -p granlog-sweep --edges normal,build --prefix none)
if grep -q '^granlog-sim ' <<<"$tree"; then
  echo "FAIL: granlog-sweep depends on granlog-sim" >&2
  cargo tree -p granlog-sweep -i granlog-sim >&2 || true
  exit 1
fi
echo "ok: granlog-sweep does not depend on granlog-sim"
# The Python package reads logs as the analysis wing does, never through the simulator.
tree=$(cargo tree -p granlog-python --edges normal,build --prefix none)
if grep -q '^granlog-sim ' <<<"$tree"; then
  echo "FAIL: granlog-python depends on granlog-sim" >&2
  exit 1
fi
echo "ok: granlog-python does not depend on granlog-sim"
