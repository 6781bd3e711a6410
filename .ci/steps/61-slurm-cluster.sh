#!/usr/bin/env bash
# A 3-node Slurm cluster (.ci/slurm/cluster-up.sh: one network, UTS and
# mount namespace per node, a shared directory, node-local scratch) runs a
# 12-task sweep as a job array plus its collect job, and every node must
# have run tasks. Then the faults, each printing what was done and what
# was checked:
#   A  a node is lost mid-task, past a checkpoint: Slurm requeues the task,
#      it finishes on another node from its checkpoint, and its log has the
#      messages of an uninterrupted run (/stats.steps_per_wall_s masked);
#   B  two copies of one task at once: one complete result, nothing corrupt;
#   C  `sweep status` and `sweep collect` while a task runs;
#   D  a full shared disk (small tmpfs) and a read-only output directory.
# Without network namespaces the step says so and skips, or fails under
# GRANLOG_REQUIRE_SLURM_CLUSTER=1 (.ci/run sets it). Bounded by
# STEP_TIMEOUT (default 420 s); the cluster is torn down on every exit.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
export PREFIX=${CLUSTER_PREFIX:-/tmp/granlog-cluster}
STEP_TIMEOUT=${STEP_TIMEOUT:-420}
t_start=$(date +%s)
if [ -z "${GRANLOG_CI_CLUSTER_INNER:-}" ]; then
  exec env GRANLOG_CI_CLUSTER_INNER=1 timeout --kill-after=20 "$STEP_TIMEOUT" bash "$0" "$@"
fi
say() { echo "[61-cluster +$(( $(date +%s) - t_start ))s] $*"; }
fail() { echo "[61-cluster] FAIL: $*" >&2; exit 1; }
did() { echo "    done:    $*"; }
checked() { echo "    checked: $*"; }

SHARED=$PREFIX/shared
REF=$(mktemp -d /tmp/granlog-cluster-ref.XXXXXX)   # uninterrupted reference runs, off the cluster
teardown() {
  local rc=$?
  if [ $rc -ne 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    echo "---- diagnostics (exit $rc)" >&2
    squeue 2>/dev/null >&2 || true; sinfo -N 2>/dev/null >&2 || true
    tail -n 15 "$PREFIX"/log/slurmctld.log >&2 2>/dev/null || true
    for f in "$SHARED"/*/logs/*.out; do [ -e "$f" ] && { echo "== $f" >&2; tail -n 8 "$f" >&2; }; done
  fi
  bash "$ROOT/.ci/slurm/cluster-down.sh" --purge >/dev/null 2>&1 || true
  rm -rf "$REF"
  exit $rc
}
trap teardown EXIT

say "build"
cargo build --release --quiet
BIN=$(cargo metadata --format-version 1 --no-deps 2>/dev/null | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')/release/granlog
[ -x "$BIN" ] || BIN=$ROOT/target/release/granlog
[ -x "$BIN" ] || fail "granlog binary not found"
PY=${GRANLOG_PYTHON:-$ROOT/.venv/bin/python}
[ -x "$PY" ] || { bash .ci/python-venv.sh; PY=$ROOT/.venv/bin/python; }

say "bring up the 3-node cluster"
t0=$(date +%s.%N)
set +e; bash .ci/slurm/cluster-up.sh; rc=$?; set -e
if [ $rc = 2 ]; then
  if [ "${GRANLOG_REQUIRE_SLURM_CLUSTER:-0}" = 1 ]; then fail "network namespaces are unavailable on this machine, and GRANLOG_REQUIRE_SLURM_CLUSTER=1"; fi
  say "SKIPPED: network namespaces are unavailable on this machine (set GRANLOG_REQUIRE_SLURM_CLUSTER=1 to fail instead)"
  exit 0
fi
[ $rc = 0 ] || fail "cluster-up.sh exited $rc"
export SLURM_CONF=$PREFIX/etc/slurm.conf
say "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "cluster up in %.1f s (including any package install)", b-a}')"

# ---- helpers
job_field() { scontrol show job -o "$1" | head -1 | tr ' ' '\n' | sed -n "s/^$2=//p" | head -1; }
wait_until() {   # DEADLINE_S DESCRIPTION COMMAND...: poll every 0.2 s
  local deadline=$(( $(date +%s) + $1 )) what=$2; shift 2
  until "$@"; do
    [ "$(date +%s)" -lt "$deadline" ] || { squeue >&2 || true; fail "timed out waiting for $what"; }
    sleep 0.2
  done
}
job_done() { [ -z "$(squeue -h -j "$1" 2>/dev/null)" ]; }
job_running() { [ "$(job_field "$1" JobState)" = RUNNING ]; }
output_of() { "$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]+"/manifest.json"))["tasks"][int(sys.argv[2])]["output"])' "$1" "$2"; }
steps_of() { "$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]+"/manifest.json"))["tasks"][int(sys.argv[2])]["steps"])' "$1" "$2"; }
# Submits task I of sweep DIR alone: the plan's sbatch line with --array=I
# (the chunk starts at 0 here), plus any extra sbatch options.
submit_index() {
  local dir=$1 i=$2; shift 2
  local cmd
  cmd=$(sed -n 's/^j0=\$(\(sbatch [^)]*\)).*/\1/p' "$dir/submit.sh" | sed -E "s/--array=[^ ]+/--array=$i/")
  [ -n "$cmd" ] || fail "no sbatch line in $dir/submit.sh"
  # shellcheck disable=SC2086
  local j; j=$(eval "${cmd/sbatch /sbatch $* }"); echo "${j%%;*}"
}
plan() { "$BIN" sweep plan "$1" --dir "$2" > "$2.plan.txt" 2>&1 || { cat "$2.plan.txt"; fail "plan $1"; }; }
same_messages() { "$PY" .ci/slurm/same-messages.py "$1" "$2"; }
complete_log() { local j; j=$("$BIN" info --json "$1") && [[ "$j" == *'"status": "complete"'* ]]; }
node_index() { echo "${1#gl-n}"; }

# ---- the sweep over three nodes
say "sweep: 12 tasks as a job array + collect over gl-n1..3"
S=$SHARED/sweep
plan .ci/slurm/cluster-sweep.toml "$S"
out=$(bash "$S/submit.sh"); echo "$out"
array=$(echo "$out" | awk '/^array/{print $2}'); collect=$(echo "$out" | awk '/^collect/{print $2}')
wait_until 180 "the sweep's array and collect" job_done "$array"
wait_until 60 "collect" job_done "$collect"
"$BIN" sweep status "$S" || fail "status after the sweep is not complete"
[ "$(job_field "$collect" ExitCode)" = 0:0 ] || fail "collect job $collect exited $(job_field "$collect" ExitCode)"
[ "$(ls "$S"/runs/*.mcap | wc -l)" = 12 ] || fail "expected 12 logs"
# Where each array task ran, from the controller, and from the job
# completion log the controller wrote as they ended.
scontrol show job -o "$array" | tr ' ' '\n' | sed -n 's/^NodeList=//p' | grep -v '^(null)$' | sort | uniq -c | tee "$S.hosts"
for n in gl-n1 gl-n2 gl-n3; do
  grep -q " $n\$" "$S.hosts" || fail "node $n ran no task of the sweep"
  grep -q "NodeList=$n " "$PREFIX/log/jobcomp.log" || fail "the job completion log has no job on $n"
done
checked "12 of 12 tasks complete, collect exit 0:0; every node ran tasks ($(awk '{printf "%s %s  ", $2, $1}' "$S.hosts"))"

export GRANLOG_CHECKPOINT_EVERY_S=0.1   # reaches the array tasks through --export=ALL
F=$SHARED/faults
plan .ci/slurm/cluster-faults.toml "$F"
plan .ci/slurm/cluster-faults.toml "$REF/faults"

# ---- A: a node lost mid-task
say "fault A: a node is lost while its task is past its first checkpoint"
out0=$(output_of "$F" 0); ckpt0=$F/runs/.$(basename "$out0").ckpt
ja=$(submit_index "$F" 0)
wait_until 60 "task 0 to pass a checkpoint" test -s "$ckpt0"
job_running "$ja" || fail "job $ja is not running at its first checkpoint"
lost=$(job_field "$ja" NodeList); li=$(node_index "$lost")
tmp_before=$(ls "$F"/runs/.*.tmp)
slurmd_pid=$(cat "$PREFIX/nodes/$lost/slurmd.pid")
kill -KILL "$slurmd_pid"
mapfile -t victims < <(ip netns pids "glc-n$li")
victim_cmds=$(for p in "${victims[@]}"; do tr '\0' ' ' < "/proc/$p/cmdline" 2>/dev/null | cut -c1-60; echo; done | grep -v '^$' | paste -sd';')
# Kill until the node is empty: what slurmstepd forked meanwhile goes too.
node_empty() {
  local left; left=$(ip netns pids "glc-n$li")
  [ -z "$left" ] && return 0
  # shellcheck disable=SC2086
  kill -KILL $left 2>/dev/null; return 1
}
wait_until 10 "the node's processes to die (left: $(ip netns pids "glc-n$li" | paste -sd' '))" node_empty
scontrol update nodename="$lost" state=down reason="ci: node lost"
did "job $ja ran task 0 on $lost; killed its slurmd ($slurmd_pid) and its processes (${victim_cmds:-none}) after checkpoint $(basename "$ckpt0"); marked $lost down"
wait_until 30 "job $ja to be requeued" sh -c "scontrol show job -o $ja | grep -q 'JobState=PENDING'"
# Slurm holds a requeued job back (Reason=BeginTime) before it may start
# again; an admin, or a user who owns the job, lets it go at once.
did "Slurm requeued job $ja: $(job_field "$ja" JobState) (Reason=$(job_field "$ja" Reason), StartTime=$(job_field "$ja" StartTime)); scontrol update jobid=$ja StartTime=now"
scontrol update jobid="$ja" StartTime=now
wait_until 60 "job $ja to run again on another node" \
  sh -c "[ \"\$(scontrol show job -o $ja | grep -o 'JobState=[A-Z]*')\" = JobState=RUNNING ] && ! scontrol show job -o $ja | grep -q ' NodeList=$lost '"
again=$(job_field "$ja" NodeList)
wait_until 120 "requeued job $ja to end" job_done "$ja"
[ "$(job_field "$ja" JobState)" = COMPLETED ] || fail "requeued job $ja: $(job_field "$ja" JobState) $(job_field "$ja" ExitCode)"
restarts=$(job_field "$ja" Restarts)
[ "${restarts:-0}" -ge 1 ] || fail "job $ja shows no restart"
jlog=$(ls "$F"/logs/*_0.out)
grep -q 'running from the start' "$jlog" && fail "the requeued task did not continue from its checkpoint: $(grep 'running from' "$jlog")"
ran=$(sed -n 's/^task 0: wrote .* (\([0-9]*\) steps.*/\1/p' "$jlog" | tail -1); total=$(steps_of "$F" 0)
[ -n "$ran" ] && [ "$ran" -lt "$total" ] || fail "the requeued task ran ${ran:-?} of $total steps: not from its checkpoint"
"$BIN" sweep task "$REF/faults" --index 0 --quiet >/dev/null
cmp_a=$(same_messages "$REF/faults/$out0" "$F/$out0") || fail "task 0's log differs from an uninterrupted run: $cmp_a"
[ ! -e "$ckpt0" ] && [ -z "$(ls "$F"/runs/.*.tmp 2>/dev/null)" ] || fail "checkpoint or temporary files left after task 0: $(ls -a "$F/runs")"
checked "Slurm requeued job $ja (Restarts=$restarts) onto $again; it ran $ran of $total steps (continued from the checkpoint; the killed run's $(basename "$tmp_before") taken for dead at once); log vs uninterrupted: $cmp_a; no checkpoint or temporary file left"
bash .ci/slurm/cluster-up.sh >/dev/null
[ "$(sinfo -h -n "$lost" -o %T)" = idle ] || fail "$lost did not return to service"
checked "$lost back in service after its slurmd restarted"

# ---- B: two copies of one task at once
say "fault B: two copies of task 1 at once, on two nodes"
out1=$(output_of "$F" 1)
jb1=$(submit_index "$F" 1 -w gl-n1); jb2=$(submit_index "$F" 1 -w gl-n2)
both_running() { job_running "$jb1" && job_running "$jb2"; }
wait_until 60 "both copies to run" both_running
wait_until 30 "two temporary files" sh -c "[ \$(ls '$F'/runs/.$(basename "$out1").*.tmp 2>/dev/null | wc -l) = 2 ]"
n_tmp=$(ls "$F"/runs/."$(basename "$out1")".*.tmp | wc -l)
did "jobs $jb1 (gl-n1) and $jb2 (gl-n2) ran task 1 at the same time, writing $n_tmp temporary files"
wait_until 120 "both copies to end" sh -c "[ -z \"\$(squeue -h -j $jb1,$jb2)\" ]"
for j in "$jb1" "$jb2"; do
  [ "$(job_field "$j" JobState)" = COMPLETED ] || fail "copy $j: $(job_field "$j" JobState) $(job_field "$j" ExitCode)"
done
[ "$(ls "$F"/runs/ | grep -c "^$(basename "$out1")\$")" = 1 ] || fail "not exactly one output of task 1"
complete_log "$F/$out1" || fail "task 1's output is not a complete log"
[ -z "$(ls -a "$F"/runs/ | grep "^\.$(basename "$out1")")" ] || fail "leftovers of task 1: $(ls -a "$F/runs")"
"$BIN" sweep task "$REF/faults" --index 1 --quiet >/dev/null
cmp_b=$(same_messages "$REF/faults/$out1" "$F/$out1") || fail "task 1's surviving log differs from an uninterrupted run: $cmp_b"
checked "both jobs COMPLETED; one output, a complete log; no temporary or checkpoint file left; vs uninterrupted: $cmp_b"

# ---- C: status and collect while a task runs
say "fault C: sweep status and sweep collect while task 2 runs"
out2=$(output_of "$F" 2)
jc=$(submit_index "$F" 2)
wait_until 60 "task 2 to write its log" sh -c "ls '$F'/runs/.$(basename "$out2").*.tmp >/dev/null 2>&1 && [ -s '$F/runs/.$(basename "$out2").ckpt' ]"
set +e
"$BIN" sweep status "$F" --json > "$F.status.json"; st_rc=$?
"$BIN" sweep collect "$F" > "$F.collect.txt" 2>&1; co_rc=$?
set -e
job_running "$jc" || fail "task 2 ended before status and collect were done: the check proves nothing"
did "ran sweep status --json and sweep collect from the login node while job $jc ran task 2 on $(job_field "$jc" NodeList)"
state2=$("$PY" -c 'import json,sys; d=json.load(open(sys.argv[1])); print([t["state"] for t in d["per_task"] if t["index"]==2][0])' "$F.status.json")
[ "$state2" = running ] || fail "status calls running task 2 '$state2'"
[ $st_rc != 0 ] || fail "status exited 0 while a task runs"
row2=$(grep '^2,' "$F/collect/runs.csv" || true)
echo "$row2" | grep -q ',running,' || fail "collect's row of task 2 is not 'running': $row2"
[ $co_rc != 0 ] || fail "collect exited 0 with a task still running"
checked "status: task 2 running (exit $st_rc); collect: row 'running', no values taken from the half-written log, exit $co_rc ($(tail -1 "$F.collect.txt" | cut -c1-100))"
wait_until 120 "task 2 to end" job_done "$jc"
"$BIN" sweep status "$F" >/dev/null || fail "faults sweep not complete once task 2 ended"
"$BIN" sweep collect "$F" >/dev/null 2>&1 || fail "collect failed on the complete faults sweep"
grep -q '^2,.*,complete,' "$F/collect/runs.csv" || fail "collect's row of task 2 is not complete after the run"
checked "after the run: status complete, collect exit 0, row 2 complete"

# ---- D: a full shared disk, a read-only output directory
say "fault D1: the shared disk fills up under task 1"
FULL=$SHARED/full
plan .ci/slurm/cluster-faults.toml "$FULL"
size_kb=$(( $(stat -c %s "$F/$out0") * 3 / 2 / 1024 ))
mkdir -p "$FULL/runs"; mount -t tmpfs -o size=${size_kb}k granlog-ci-full "$FULL/runs"
jd0=$(submit_index "$FULL" 0); wait_until 120 "task 0 on the small disk" job_done "$jd0"
[ "$(job_field "$jd0" JobState)" = COMPLETED ] || fail "task 0 did not fit on the ${size_kb} kB disk"
sum0=$(sha256sum < "$FULL/$out0")
jd1=$(submit_index "$FULL" 1); wait_until 120 "task 1 on the full disk" job_done "$jd1"
did "runs/ on a ${size_kb} kB tmpfs (1.5 logs): task 0 fit (job $jd0); task 1 (job $jd1) ran into the full disk"
[ "$(job_field "$jd1" JobState)" = FAILED ] || fail "task 1 on a full disk: $(job_field "$jd1" JobState), not FAILED"
grep -q 'No space left on device' "$(ls "$FULL"/logs/*_1.out)" || fail "task 1's Slurm log does not say the disk is full"
set +e; "$BIN" sweep status "$FULL" > "$FULL.status.txt"; st_rc=$?; set -e
grep -E '^ +1 +failed .*No space left on device' "$FULL.status.txt" >/dev/null || { cat "$FULL.status.txt"; fail "status does not name task 1 failed with the cause"; }
st_json=$("$BIN" sweep status "$FULL" --json || true)
[ "$(sha256sum < "$FULL/$out0")" = "$sum0" ] && [[ "$st_json" == *'"complete": 1,'* ]] || fail "task 0's recorded log was lost or changed"
[ -s "$FULL/runs/.$(basename "$out1").ckpt" ] || fail "task 1's checkpoint was lost"
checked "job FAILED, its log says 'No space left on device'; status (exit $st_rc): '$(grep -E '^ +1 +failed' "$FULL.status.txt" | sed 's/  */ /g' | cut -c1-150)...'; task 0 unchanged; task 1's checkpoint kept"
mount -o remount,size=8m "$FULL/runs"
resub=$(sed -n 's/^  \(sbatch .*\)$/\1/p' "$FULL.status.txt")
jd1b=$(eval "$resub"); jd1b=${jd1b%%;*}
wait_until 120 "the resubmitted tasks" job_done "$jd1b"
"$BIN" sweep status "$FULL" >/dev/null || fail "resubmitting what status printed did not complete the sweep"
grep -q 'running from the start' "$FULL"/logs/*_1.out && fail "task 1 did not continue from its checkpoint after the disk was freed"
[ "$(sha256sum < "$FULL/$out0")" = "$sum0" ] || fail "task 0 was rewritten"
checked "disk grown, status's command resubmitted (job $jd1b): sweep complete, task 1 continued from its checkpoint, task 0 untouched"
umount "$FULL/runs"

say "fault D2: the output directory turns read-only"
RO=$SHARED/ro
plan .ci/slurm/cluster-sweep.toml "$RO"
ro0=$(output_of "$RO" 0)
# A file system of its own, remounted read-only as a whole (a per-mount
# read-only bind would not reach the nodes' copies of the mount).
mkdir -p "$RO/runs"; mount -t tmpfs -o size=8m granlog-ci-ro "$RO/runs"
jr0=$(submit_index "$RO" 0); wait_until 60 "task 0 on the writable disk" job_done "$jr0"
[ "$(job_field "$jr0" JobState)" = COMPLETED ] || fail "task 0 on a writable disk: $(job_field "$jr0" JobState)"
sumr=$(sha256sum < "$RO/$ro0")
mount -o remount,ro "$RO/runs"
jr=$(submit_index "$RO" 1); wait_until 60 "task 1 on a read-only runs/" job_done "$jr"
did "task 0 written (job $jr0), then runs/ remounted read-only; job $jr ran task 1"
[ "$(job_field "$jr" JobState)" = FAILED ] || fail "task 1 on a read-only disk: $(job_field "$jr" JobState)"
grep -q 'Read-only file system' "$(ls "$RO"/logs/*_1.out)" || fail "task 1's Slurm log does not say the file system is read-only"
set +e; "$BIN" sweep status "$RO" > "$RO.status.txt"; set -e
grep -E '^ +1 +failed .*Read-only file system' "$RO.status.txt" >/dev/null || { cat "$RO.status.txt"; fail "status does not name task 1 failed on a read-only file system"; }
[ "$(sha256sum < "$RO/$ro0")" = "$sumr" ] || fail "task 0's log changed"
complete_log "$RO/$ro0" || fail "task 0's log is no longer complete"
checked "job FAILED, its log says 'Read-only file system'; status: '$(grep -E '^ +1 +failed' "$RO.status.txt" | sed 's/  */ /g' | cut -c1-150)...'; task 0's log unchanged and complete"
umount "$RO/runs"

say "passed in $(( $(date +%s) - t_start )) s"
