#!/usr/bin/env bash
# Analyse one finished long cell of the paper-amplitudes sweep into results/:
# coexistence, phases, correlate and work (10 s skipped), and its manifest entry as task-N.json.
# Usage: bash analyze-long.sh N SWEEP_DIR [GRANLOG]
#   N          the task's index in SWEEP_DIR/manifest.json (a long.toml sweep)
#   SWEEP_DIR  the planned sweep (its runs/ holds the log)
#   GRANLOG    the binary (default: granlog on PATH)
# The EOS each analyzer reads is results/eos-event-aXpY.csv of the task's amplitude with its
# phi >= 0.25 rows removed, as the equal areas use (README, "Decisions made on the way").
set -euo pipefail
n=$1; sweep=$2; g=${3:-granlog}
here=$(cd "$(dirname "$0")" && pwd); res=$here/results
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 - "$sweep/manifest.json" "$n" "$res/task-$n.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
t = next(t for t in m["tasks"] if t["index"] == int(sys.argv[2]))
json.dump({k: t[k] for k in ("index", "group", "parameters", "seed", "output")}, open(sys.argv[3], "w"), indent=1)
PY
log=$sweep/$(python3 -c "import json,sys; print(json.load(open('$res/task-$n.json'))['output'])")
tag=$(python3 -c "import json; a=json.load(open('$res/task-$n.json'))['parameters']['drive.amplitude_d']; print('a' + str(a).replace('.', 'p'))")
eos=$tmp/eos-cut.csv
python3 - "$res/eos-event-$tag.csv" "$eos" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
w = csv.DictWriter(open(sys.argv[2], "w", newline=""), fieldnames=rows[0].keys())
w.writeheader()
w.writerows(r for r in rows if float(r["phi"]) < 0.25)
PY
"$g" analyze coexistence "$log" --skip 10 --json --force --plot-interface "$res/interface-$n.png" > "$res/coexistence-$n.json"
"$g" analyze phases "$log" --eos "$eos" --skip 10 --json --force --output "$res/phases-$n.csv" --plot "$res/phases-$n.png" > "$res/phases-$n.json"
"$g" analyze correlate "$log" --skip 10 --json --force --plot "$res/corr-$n.png" > "$res/correlate-$n.json"
"$g" analyze work "$log" --eos "$eos" --skip 10 --json --force --plot "$res/work-$n.png" > "$res/work-$n.json"
python3 "$here/tabulate.py"
echo "analysed task $n ($log) into $res" >&2
