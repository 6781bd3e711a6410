#!/usr/bin/env bash
# Analyzer end-to-end checks beyond `cargo test --release` (which already ran
# the analyzer tests, the Python snippet of docs/analysis.md included): the throughput
# benchmark on a short span, and a figure rendered through the CLI.
set -euo pipefail
cd "$(dirname "$0")/../.."
# Figures need a TrueType font (the image ships fonts-dejavu-core).
if [ ! -e /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] && [ -z "${GRANLOG_FONT:-}" ]; then
  apt-get update -qq && apt-get install -y -qq fonts-dejavu-core >/dev/null
fi
GRANLOG_BENCH_SECONDS=2 timeout 600 cargo bench --bench analyze_throughput
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bin=$(cargo build --release --message-format=json 2>/dev/null | sed -n 's/.*"executable":"\([^"]*granlog\)".*/\1/p' | tail -1)
[ -x "$bin" ] || bin=target/release/granlog
"$bin" run --preset small-cell --duration 0.3 --set 'cell.size_d=[10,10,16.4]' \
  --set contact.contact_time_s=1e-4 --output "$tmp/a.mcap" --quiet >/dev/null
"$bin" analyze eos "$tmp/a.mcap" --output "$tmp/eos.csv" --plot "$tmp/eos.png"
head -c 8 "$tmp/eos.png" | od -An -c | grep -q 'P   N   G' || { echo "eos.png is not a PNG" >&2; exit 1; }
# A monotonic EOS must exit 1 with the contract message.
printf 'v,P\n1,10\n2,5\n3,3.3\n4,2.5\n5,2\n6,1.7\n7,1.4\n' > "$tmp/mono.csv"
if "$bin" analyze maxwell "$tmp/mono.csv" 2>"$tmp/err"; then echo "maxwell accepted a monotonic curve" >&2; exit 1; fi
grep -q "no van der Waals loop" "$tmp/err"
echo "analysis step: ok"
