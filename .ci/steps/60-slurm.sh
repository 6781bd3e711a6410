#!/usr/bin/env bash
# A real Slurm: brings up a single-node cluster on 127.0.0.1 (.ci/slurm/up.sh),
# submits a 6-task sweep as job arrays plus a dependent collect job, checks
# every log, deletes one output, proves that `sweep status` reports it and
# that resubmitting the printed command recovers it, then tears down.
#
# MaxArraySize is set to 4 on this cluster, so `--array=0-5` would be refused
# and the sweep must go in as two arrays (OFFSET 0 and 4): the chunking is
# exercised for real. Every wait has a deadline; the whole step is bounded
# by STEP_TIMEOUT (default 600 s).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
export PREFIX=${SLURM_PREFIX:-/tmp/granlog-ci-slurm}
export MAX_ARRAY_SIZE=4
STEP_TIMEOUT=${STEP_TIMEOUT:-600}
t_start=$(date +%s)

if [ -z "${GRANLOG_CI_SLURM_INNER:-}" ]; then
  # Re-run under a hard time limit; the trap below still tears down.
  exec env GRANLOG_CI_SLURM_INNER=1 timeout --kill-after=20 "$STEP_TIMEOUT" bash "$0" "$@"
fi

say() { echo "[60-slurm +$(( $(date +%s) - t_start ))s] $*"; }
fail() { echo "[60-slurm] FAIL: $*" >&2; exit 1; }

DIR=$(mktemp -d /tmp/granlog-ci-sweep.XXXXXX)
teardown() {
  local rc=$?
  if [ $rc -ne 0 ]; then
    echo "---- diagnostics (exit $rc)" >&2
    [ -n "${SLURM_CONF:-}" ] && { squeue 2>/dev/null || true; }
    tail -n 20 "$PREFIX"/log/slurmctld.log "$PREFIX"/log/slurmd.log 2>/dev/null >&2 || true
    for f in "$DIR"/logs/*; do [ -e "$f" ] && { echo "== $f" >&2; tail -n 20 "$f" >&2; }; done
  fi
  bash "$ROOT/.ci/slurm/down.sh" --purge >/dev/null 2>&1 || true
  rm -rf "$DIR"
  exit $rc
}
trap teardown EXIT

say "build"
cargo build --release --quiet
BIN=$(cargo metadata --format-version 1 --no-deps 2>/dev/null | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')/release/granlog
[ -x "$BIN" ] || BIN=$ROOT/target/release/granlog
[ -x "$BIN" ] || fail "granlog binary not found"

say "bring up Slurm"
t0=$(date +%s.%N)
bash .ci/slurm/up.sh
export SLURM_CONF=$PREFIX/etc/slurm.conf
say "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "Slurm up in %.1f s (including any package install)", b-a}')"
scontrol show config | grep "MaxArraySize *= *4" >/dev/null || fail "MaxArraySize is not 4"
# The cluster itself refuses an array past MaxArraySize: chunking is needed.
if sbatch --array=0-5 --wrap=true -o /dev/null >/dev/null 2>&1; then fail "Slurm accepted --array=0-5 with MaxArraySize=4"; fi

# Wait until none of the given jobs is pending or running (deadline in s).
wait_jobs() {
  local deadline=$(( $(date +%s) + $1 )); shift
  local ids; ids=$(IFS=,; echo "$*")
  while [ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]; do
    [ "$(date +%s)" -lt "$deadline" ] || { squeue; fail "jobs $ids still queued after deadline"; }
    sleep 0.5
  done
}
job_field() { scontrol show job -o "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -1; }

say "plan"
"$BIN" sweep plan .ci/slurm/ci-sweep.toml --dir "$DIR" --max-array-size 4 > "$DIR/plan.txt"
cat "$DIR/plan.txt"
[ "$(grep -c -- '--array=' "$DIR/plan.txt")" = 2 ] || fail "expected 2 array chunks under MaxArraySize=4"
grep -q -- '--array=0-3 .*OFFSET=0 ' "$DIR/plan.txt" || fail "chunk 1 is not --array=0-3 with OFFSET=0"
grep -q -- '--array=0-1 .*OFFSET=4 ' "$DIR/plan.txt" || fail "chunk 2 is not --array=0-1 with OFFSET=4"
grep -q -- '--dependency=afterany:' "$DIR/plan.txt" || fail "collect does not depend on the arrays"

say "submit"
out=$(bash "$DIR/submit.sh")
echo "$out"
arrays=$(echo "$out" | awk '/^array/{print $2}')
collect=$(echo "$out" | awk '/^collect/{print $2}')
[ -n "$collect" ] || fail "no collect job id"
say "collect $collect right after submission: $(job_field "$collect" JobState) ($(job_field "$collect" Reason))"
# shellcheck disable=SC2086
wait_jobs 240 $arrays "$collect"
say "arrays and collect done"
for a in $arrays; do
  n_ok=$(scontrol show job -o "$a" | grep -c 'JobState=COMPLETED' || true)
  say "array $a: $n_ok tasks COMPLETED"
done
# afterany: collect started only once every array task had ended.
last_end=$(for a in $arrays; do scontrol show job -o "$a" | tr ' ' '\n' | sed -n 's/^EndTime=//p'; done | sort | tail -1)
c_start=$(job_field "$collect" StartTime)
say "last array task ended $last_end, collect started $c_start"
[[ ! "$c_start" < "$last_end" ]] || fail "collect started before the arrays ended"
[ "$(job_field "$collect" JobState)" = COMPLETED ] || fail "collect job $collect: $(job_field "$collect" JobState) $(job_field "$collect" ExitCode)"
[ "$(job_field "$collect" ExitCode)" = 0:0 ] || fail "collect job exit $(job_field "$collect" ExitCode)"

say "check every log"
"$BIN" sweep status "$DIR" || fail "status after the arrays is not complete"
n=0
for f in "$DIR"/runs/*.mcap; do
  "$BIN" info --json "$f" | grep '"status": "complete"' >/dev/null || fail "$f is not a complete log"
  n=$((n + 1))
done
[ "$n" = 6 ] || fail "expected 6 logs, found $n"
[ "$(ls "$DIR"/logs/*.out | wc -l)" -ge 7 ] || fail "expected a Slurm output per array task and collect"
[ "$(wc -l < "$DIR/collect/runs.csv")" = 7 ] || fail "collect/runs.csv should have a header and 6 rows"
grep -q ',complete,' "$DIR/collect/runs.csv" || fail "collect table has no complete rows"
[ -z "$(find "$DIR/runs" -name '*.tmp')" ] || fail "temporary files left behind"

say "delete task 5's output (second chunk, OFFSET 4) and check that status reports it"
victim=$(ls "$DIR"/runs/*.mcap | sed -n 6p)
mtime_other=$(stat -c %Y "$DIR"/runs/00000-main.mcap)
rm "$victim"
if "$BIN" sweep status "$DIR" > "$DIR/status.txt" 2>&1; then fail "status exited 0 with a missing output"; fi
cat "$DIR/status.txt"
grep -q -- '--array=5$' "$DIR/status.txt" || fail "status does not list --array=5"
resub=$(sed -n 's/^  \(sbatch .*\)$/\1/p' "$DIR/status.txt")
[ "$(echo "$resub" | wc -l)" = 1 ] || fail "expected one resubmission command"
echo "$resub" | grep -- '--array=1 .*OFFSET=4 ' >/dev/null || fail "resubmission should be array id 1 of the OFFSET=4 chunk"

say "resubmit: $resub"
jid=$(eval "$resub"); jid=${jid%%;*}
jc=$(sbatch --parsable --dependency=afterany:"$jid" "$DIR/collect.sbatch"); jc=${jc%%;*}
wait_jobs 120 "$jid" "$jc"
[ "$(job_field "$jc" ExitCode)" = 0:0 ] || fail "second collect exit $(job_field "$jc" ExitCode)"
"$BIN" sweep status "$DIR" || fail "status after resubmission is not complete"
[ -f "$victim" ] || fail "$victim not recovered"
[ "$(stat -c %Y "$DIR"/runs/00000-main.mcap)" = "$mtime_other" ] || fail "a complete output was rewritten"

say "rerun of a complete task is a no-op"
"$BIN" sweep task "$DIR" --index 0 --quiet | grep "is complete; nothing to do" >/dev/null || fail "task 0 rerun did something"

say "passed in $(( $(date +%s) - t_start )) s"
