#!/usr/bin/env bash
# Records the small logs the viewer CI steps check, into directory $1:
# small.mcap (small cell, viewer full, float32 points), small64.mcap (float64
# points) and long.mcap (a shortened long cell with an interface). About 10 s.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=$1
mkdir -p "$out"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/granlog"
soft=(--set contact.contact_time_s=1e-4 --set viewer.scene_interval_s=0.01 --viewer full --quiet --force)
timeout 120 "$bin" run --preset small-cell --duration 0.05 "${soft[@]}" --output "$out/small.mcap" >/dev/null
timeout 120 "$bin" run --preset small-cell --duration 0.02 "${soft[@]}" --set viewer.precision=float64 \
  --set sampling.snapshot_interval_s=0.01 --output "$out/small64.mcap" >/dev/null
timeout 180 "$bin" run --preset long-cell --duration 0.034 "${soft[@]}" --set 'cell.size_d=[140,6,16.4]' \
  --set particles.volume_fraction=0.11 --set init.placement=slab --set sampling.snapshot_interval_s=0.01 \
  --output "$out/long.mcap" >/dev/null
ls -l "$out"
