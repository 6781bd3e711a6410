#!/usr/bin/env bash
# The viewer channels' schema records match the official Foxglove schemas
# (PyPI foxglove-schemas-protobuf) field for field, so Foxglove and Lichtblick
# recognise them. Skipped, loudly, if that package cannot be installed.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -x .venv/bin/python ] || bash .ci/python-venv.sh
if ! timeout 300 .venv/bin/pip install -q --disable-pip-version-check "foxglove-schemas-protobuf==0.4.0"; then
  echo "SKIP 41-foxglove-schemas: foxglove-schemas-protobuf could not be installed; schemas NOT compared"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bash .ci/viewer/record-logs.sh "$work" >/dev/null
.venv/bin/python .ci/viewer/compare_foxglove_schemas.py "$work"/small.mcap "$work"/long.mcap
