#!/usr/bin/env bash
# Rerun reads our logs: `rerun mcap check` finds no issue, `rerun mcap convert`
# then `rerun rrd verify` succeed, and /points arrives as Points3D (also /tf
# as Transform3D and /log as TextLog). examples/rerun_export.py then writes
# each log as an .rrd with the particles as spheres, the plates as boxes and
# the plots of run.json, which must verify and hold those archetypes. The
# rerun binary comes with the rerun-sdk wheel (the current release); without
# it this step is skipped, loudly.
set -euo pipefail
cd "$(dirname "$0")/../.."
RERUN_SDK_VERSION=0.46.1
[ -x .venv/bin/python ] || bash .ci/python-venv.sh
if ! timeout 600 .venv/bin/pip install -q --disable-pip-version-check "rerun-sdk==$RERUN_SDK_VERSION"; then
  echo "SKIP 40-rerun: the rerun-sdk $RERUN_SDK_VERSION wheel could not be installed here; Rerun compatibility NOT checked"
  exit 0
fi
rerun=.venv/bin/rerun
if ! "$rerun" --version >/dev/null 2>&1; then
  echo "SKIP 40-rerun: rerun-sdk installed but its rerun binary does not run; Rerun compatibility NOT checked"
  exit 0
fi
"$rerun" --version
"$rerun" analytics disable >/dev/null 2>&1 || true
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bash .ci/viewer/record-logs.sh "$work"
fail=0
for log in "$work"/small.mcap "$work"/small64.mcap "$work"/long.mcap; do
  name=$(basename "$log" .mcap)
  echo "-- $name: rerun mcap check"
  timeout 120 "$rerun" mcap check --full "$log" | tee "$work/$name.check"
  # Each topic row reads "<status> <id> <chunks> <topic> <issues>"; all must be ok.
  if awk '$4 ~ /^\// && $1 != "ok" {bad=1} END {exit !bad}' "$work/$name.check"; then
    echo "FAIL: rerun mcap check reports issues for $name"; fail=1
  fi
  grep -q '/points' "$work/$name.check" || { echo "FAIL: /points missing from the check of $name"; fail=1; }
  echo "-- $name: rerun mcap convert + rrd verify"
  timeout 120 "$rerun" mcap convert --timeline-type duration --application-id granlog -o "$work/$name.rrd" "$log" 2>"$work/$name.convert.err" \
    || { cat "$work/$name.convert.err"; echo "FAIL: convert $name"; fail=1; continue; }
  timeout 120 "$rerun" rrd verify "$work/$name.rrd" || { echo "FAIL: rrd verify $name"; fail=1; }
  timeout 120 "$rerun" rrd print "$work/$name.rrd" > "$work/$name.print" 2>/dev/null
  for want in '/points .*Points3D:positions' '/tf .*Transform3D:translation' '/log .*TextLog:text'; do
    if grep -Eq -- "- $want" "$work/$name.print"; then
      echo "ok: $want"
    else
      echo "FAIL: $name.rrd has no chunk matching '$want'"; grep -E -- '- /(points|tf|log) ' "$work/$name.print" || true; fail=1
    fi
  done
  echo "-- $name: examples/rerun_export.py"
  timeout 300 .venv/bin/python examples/rerun_export.py "$log" "$work/$name.export.rrd" \
    || { echo "FAIL: rerun_export.py $name"; fail=1; continue; }
  timeout 120 "$rerun" rrd verify "$work/$name.export.rrd" || { echo "FAIL: rrd verify $name.export"; fail=1; }
  timeout 120 "$rerun" rrd print "$work/$name.export.rrd" > "$work/$name.export.print" 2>/dev/null
  wants=('/cell/particles .*Points3D:positions Points3D:radii' '/cell/plates/bottom .*Boxes3D:centers' '/cell/plates/top .*Boxes3D:centers'
         '/plots/pressure .*Scalars:scalars' '/plots/temperature/T .*Scalars:scalars' '/log .*TextLog:text' '/viewport .*ViewportBlueprint')
  [ "$name" = long ] && wants+=('/plots/interface/center .*Scalars:scalars')
  for want in "${wants[@]}"; do
    if grep -Eq -- "- $want" "$work/$name.export.print"; then
      echo "ok: export $want"
    else
      echo "FAIL: $name.export.rrd has no chunk matching '$want'"; fail=1
    fi
  done
done
[ "$fail" = 0 ] && echo "40-rerun: all Rerun checks passed"
exit "$fail"
