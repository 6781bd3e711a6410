#!/usr/bin/env bash
# The README's test command, timed per test binary: runs `cargo test
# --release` (extra arguments are passed on), then writes docs/test-times.md
# with the host, the build time, and each binary's wall time as libtest
# reports it ("finished in"), slowest first. Fails if the tests fail, and
# then writes nothing.
# Usage: bash .ci/test-times.sh [CARGO TEST ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp)
trap 'rm -f "$log"' EXIT
start=$(date +%s)
# Compile first, so that the build's time is apart from the tests'.
cargo test --release --no-run "$@" 2>&1 | tail -n 3
built=$(date +%s)
cargo test --release "$@" 2>&1 | tee "$log"
end=$(date +%s)
host="$(lscpu | sed -n 's/^Model name: *//p' | head -1), family $(sed -n 's/^cpu family\t*: //p' /proc/cpuinfo | head -1) model $(sed -n 's/^model\t*: //p' /proc/cpuinfo | head -1), L2 $(lscpu | sed -n 's/^L2 cache: *//p' | head -1), $(nproc) CPUs"
python3 - "$log" "$host" "$((built - start))" "$((end - built))" "$(date -u '+%Y-%m-%d %H:%M UTC')" "$(cut -d' ' -f1-3 /proc/loadavg)" <<'PY' > docs/test-times.md
import re, sys
log, host, build_s, test_s, when, load = sys.argv[1:]
rows, current = [], None
# cargo names an integration test by its path in its own package, and runs
# a package's unit tests first: the last library seen says whose tests/ it is.
package_dir = {"granlog": "", "granlog_schema": "crates/schema/", "granlog_sim": "crates/sim/",
               "granlog_analysis": "crates/analysis/", "granlog_sweep": "crates/sweep/", "granlog_repro": "crates/repro/"}
prefix = ""
for line in open(log, encoding="utf-8", errors="replace"):
    # "Running tests/x.rs (target/release/deps/x-HASH)", "Running unittests
    # src/lib.rs (target/release/deps/granlog_sim-HASH)", "Doc-tests granlog_sim"
    m = re.match(r"\s*Running (?:unittests )?(\S+) \((?:.*/)?([^/]+?)(?:-[0-9a-f]+)?\)", line)
    if m:
        if m.group(1) == "src/lib.rs":
            prefix = package_dir.get(m.group(2), prefix)
        current = prefix + m.group(1) if m.group(1).startswith("tests/") else f"{m.group(2)} {m.group(1)}"
        continue
    m = re.match(r"\s*Doc-tests (\S+)", line)
    if m:
        current = f"{m.group(1)} doc-tests"
        continue
    m = re.match(r"test result: \w+\. (\d+) passed; (\d+) failed; (\d+) ignored.*finished in ([\d.]+)s", line)
    if m and current:
        rows.append((float(m.group(4)), current, int(m.group(1)), int(m.group(3))))
        current = None
rows.sort(reverse=True)
print("# Test suite wall time\n")
print("Written by `bash .ci/test-times.sh` (the README's `cargo test --release`,")
print("timed per test binary as libtest reports it). The goal: the whole")
print("command on a fresh clone within 10 minutes on 2 cores.\n")
print(f"Host: {host}; {when}; load average at the end {load} (a shared host")
print("makes every figure longer than on an idle one).\n")
print(f"- build of the test binaries (`cargo test --release --no-run`): {build_s} s")
print(f"- running them: {test_s} s, of which the binaries below {sum(r[0] for r in rows):.1f} s\n")
print("| test binary | wall time (s) | tests | ignored |")
print("|---|---|---|---|")
for t, name, passed, ignored in rows:
    print(f"| `{name}` | {t:.2f} | {passed} | {ignored} |")
PY
echo "wrote docs/test-times.md (build $((built - start)) s, tests $((end - built)) s)" >&2
