#!/bin/bash
# compare.sh OLD NEW : event-engine logs of both binaries, topic by topic, steps_per_wall_s masked
OLD=$1; NEW=$2; D=/tmp/evcmp/out; rm -rf $D; mkdir -p $D
cases=(
 "s08|--preset small-cell --duration 0.4 --set particles.volume_fraction=0.08"
 "s20|--preset small-cell --duration 0.15 --set particles.volume_fraction=0.2"
 "s08tc|--preset small-cell --duration 0.3 --set particles.volume_fraction=0.08 --set engine.tc_time_s=1e-6"
 "cool|--preset cooling --duration 0.01"
 "long|--preset long-cell --duration 0.02 --set particles.volume_fraction=0.1"
 "pair|--preset pair"
)
fail=0
for c in "${cases[@]}"; do
  name=${c%%|*}; args=${c#*|}
  for b in old new; do
    bin=$OLD; [ $b = new ] && bin=$NEW
    nice -n 5 $bin run --engine event $args -o $D/$name-$b.mcap --force --json > $D/$name-$b.json 2>/dev/null || echo "run failed $name $b"
    for t in /stats /pressure /wall /interface; do
      $bin export --format csv --topic $t $D/$name-$b.mcap -o $D/$name-$b-${t#/}.csv --force >/dev/null 2>&1
    done
    $bin export --format csv --topic /pressure --profile $D/$name-$b.mcap -o $D/$name-$b-pprof.csv --force >/dev/null 2>&1
    $bin export --format csv --topic /density --profile $D/$name-$b.mcap -o $D/$name-$b-dens.csv --force >/dev/null 2>&1
    $bin export --format extxyz $D/$name-$b.mcap -o $D/$name-$b.xyz --force >/dev/null 2>&1
  done
  for f in stats pressure wall interface pprof dens; do
    python3 - "$D/$name-old-$f.csv" "$D/$name-new-$f.csv" <<'PY' || fail=1
import sys,csv
a=list(csv.reader(open(sys.argv[1]))); b=list(csv.reader(open(sys.argv[2])))
if not a and not b: sys.exit(0)
if not a or not b: print('MISSING',sys.argv[1]); sys.exit(1)
h=a[0]; mask=[k for k,x in enumerate(h) if 'wall_s' in x]
def m(r): return [x for k,x in enumerate(r) if k not in mask]
if len(a)!=len(b) or any(m(x)!=m(y) for x,y in zip(a,b)):
    bad=next((k for k,(x,y) in enumerate(zip(a,b)) if m(x)!=m(y)),None)
    print("DIFF",sys.argv[1],len(a),len(b),"first row",bad); sys.exit(1)
PY
  done
  cmp -s $D/$name-old.xyz $D/$name-new.xyz || { echo "DIFF xyz $name"; fail=1; }
  echo "$name: rows stats $(wc -l < $D/$name-new-stats.csv) xyz bytes $(wc -c < $D/$name-new.xyz) events $(python3 -c "import json;print(json.load(open('$D/$name-new.json')).get('events'))")"
done
echo "fail=$fail"
