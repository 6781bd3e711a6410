#!/usr/bin/env bash
# Results are types end to end (CODE_STYLE.md): no `serde_json::Value` and
# no `json!` in library or binary code. The live server's protocol messages
# (src/live/) are the one exception; tests may build fixtures with `json!`.
set -euo pipefail
cd "$(dirname "$0")/../.."
hits=$(grep -rnE 'serde_json::(Value|Map|json)\b|\bjson!\(|serde_json::to_value|use serde_json::\{[^}]*\bValue\b' \
  --include='*.rs' src crates python/src 2>/dev/null \
  | grep -vE '^src/live/|/tests/|_tests\.rs:' \
  | grep -vE '^[^:]+:[0-9]+:\s*//' || true)
if [ -n "$hits" ]; then
  echo "untyped JSON outside src/live/ (use the result's own type):" >&2
  echo "$hits" >&2
  exit 1
fi
echo "typed JSON: no serde_json::Value or json! outside src/live/"
