#!/usr/bin/env bash
# No function over 80 lines outside tests (CODE_STYLE.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
python3 .ci/function-length.py
