#!/usr/bin/env bash
# Opens fresh logs with each layout of viewer-config/ in the Lichtblick web
# app (headless Debian chromium, ../shared/viewer-kit), screenshots every
# panel into target/viewer/, and fails if a 3D panel draws no particles, a
# plot has no data, or the console or the Alerts tab reports an error. Then
# checks the live view: a `granlog run --live` serves particles to a client.
# Without the kit, node or chromium this step is skipped, loudly.
set -euo pipefail
cd "$(dirname "$0")/../.."
start=$(date +%s)
kit=""
for k in ../shared/viewer-kit ../../shared/viewer-kit; do
  if [ -f "$k/run.sh" ]; then kit=$k; break; fi
done
if [ -z "$kit" ]; then
  echo "SKIP 45-lichtblick: ../shared/viewer-kit not found; the layouts are NOT checked in a real viewer"
  exit 0
fi
if ! command -v node >/dev/null 2>&1; then
  apt-get install -y -q nodejs npm >/dev/null 2>&1 || true
fi
if ! [ -x /usr/lib/chromium/chromium ] && ! command -v chromium >/dev/null 2>&1; then
  (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q chromium >/dev/null 2>&1) || true
fi
if ! command -v node >/dev/null 2>&1 || { ! [ -x /usr/lib/chromium/chromium ] && ! command -v chromium >/dev/null 2>&1; }; then
  echo "SKIP 45-lichtblick: node or chromium could not be installed; the layouts are NOT checked in a real viewer"
  exit 0
fi
out=target/viewer
rm -rf "$out"
mkdir -p "$out"
bash .ci/viewer/record-logs.sh "$out/logs"
# The layout's camera is set for the full 460 d long cell (record-logs.sh's
# long.mcap is a 140 d cut): two windows of it, about 30 s on one core.
"${CARGO_TARGET_DIR:-target}/release/granlog" run --preset long-cell --duration 0.034 --viewer full \
  --set viewer.scene_interval_s=0.01 --set sampling.snapshot_interval_s=0.01 --quiet --force \
  --output "$out/logs/long460.mcap" >/dev/null
fail=0
check() { # name log layout [options]
  local name=$1 log=$2 layout=$3
  shift 3
  echo "-- $name: $layout on $(basename "$log")"
  local t0
  t0=$(date +%s)
  if timeout 600 bash "$kit/run.sh" "$log" "$layout" "$out/$name" "$@"; then
    echo "PASS $name ($(( $(date +%s) - t0 )) s), screenshots in $out/$name/"
  else
    echo "FAIL $name ($(( $(date +%s) - t0 )) s): see $out/$name/summary.txt"
    fail=1
  fi
}
check long-run "$out/logs/long460.mcap" viewer-config/run.json
check long-coexistence "$out/logs/long.mcap" viewer-config/coexistence.json
check small-run "$out/logs/small.mcap" viewer-config/run-small.json

echo "-- live view"
bin="${CARGO_TARGET_DIR:-target}/release/granlog"
client="${CARGO_TARGET_DIR:-target}/release/examples/live_client"
cargo build --release --quiet --example live_client
"$bin" run --preset small-cell --duration 0.3 --set contact.contact_time_s=1e-4 --quiet --force \
  --output "$out/logs/live.mcap" --live 127.0.0.1:0 >/dev/null 2>"$out/live.err" &
pid=$!
addr=""
for _ in $(seq 100); do
  addr=$(grep -o 'ws://[0-9.:]*' "$out/live.err" || true)
  [ -n "$addr" ] && break
  sleep 0.1
done
if [ -z "$addr" ]; then
  echo "FAIL live: no live address printed"; cat "$out/live.err"; fail=1
else
  timeout 120 "$client" "$addr" 100 > "$out/live.json" || true
  if python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); p=r["topics"]["/points"]; sys.exit(0 if p["messages"]>0 and p["bytes"]>0 else 1)' "$out/live.json"; then
    echo "PASS live: particles arrived ($out/live.json)"
  else
    echo "FAIL live: no /points arrived"; cat "$out/live.json"; fail=1
  fi
fi
wait "$pid" || { echo "FAIL live: the run failed"; fail=1; }
echo "45-lichtblick finished in $(( $(date +%s) - start )) s"
exit $fail
