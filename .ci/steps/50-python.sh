#!/usr/bin/env bash
# The granlog Python package: installed into the project's venv with the
# README's own command (CI runs in a fresh clone, so this is the
# fresh-clone check of it), then python/tests: fresh small-cell, long-cell
# and killed logs, the analyzers against --json, exports read by pyarrow
# and OVITO, examples/notebook.ipynb run by nbclient. Nothing may skip.
set -euo pipefail
cd "$(dirname "$0")/../.."
start=$(date +%s)
bash .ci/python-venv.sh
# Libraries OVITO's module loads to read files (present in the Debian base image).
missing=()
for pair in libdbus-1.so.3:libdbus-1-3 libexpat.so.1:libexpat1 libz.so.1:zlib1g libbz2.so.1.0:libbz2-1.0; do
  ldconfig -p | grep -q "${pair%%:*}" || missing+=("${pair#*:}")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get update -qq && apt-get install -y -qq "${missing[@]}" >/dev/null
fi
.venv/bin/pip install -q --disable-pip-version-check -r .ci/requirements-python.txt
echo "-- test dependencies installed in $(( $(date +%s) - start )) s"

cmd=$(grep -m1 -oE 'pip install \./python' README.md || true)
[ -n "$cmd" ] || { echo "README.md has no 'pip install ./python' line" >&2; exit 1; }
t0=$(date +%s)
(source .venv/bin/activate && $cmd -q --disable-pip-version-check)
echo "-- '$cmd' built and installed the package in $(( $(date +%s) - t0 )) s"
# Imported from the venv, not from the source tree.
(cd /tmp && "$OLDPWD/.venv/bin/python" -c 'import granlog; print("granlog", granlog.__version__, "from", granlog.__file__)')

bin=$(cargo build --release --message-format=json 2>/dev/null | sed -n 's/.*"executable":"\([^"]*granlog\)".*/\1/p' | tail -1)
[ -x "$bin" ] || bin=target/release/granlog
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
GRANLOG_REQUIRE_PYTHON_PKG=1 GRANLOG_BIN="$bin" timeout 900 .venv/bin/python -m pytest -q -p no:cacheprovider python/tests
echo "python step: ok in $(( $(date +%s) - start )) s"
