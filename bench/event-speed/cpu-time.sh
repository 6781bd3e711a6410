#!/bin/bash
# CPU (user+sys) seconds: event engine old and new binaries alternating, and the soft engine (t_c = 2e-5 s), per round.
cd /tmp/evcpu
cases=("s08|1.2|0.06|--preset small-cell --set particles.volume_fraction=0.08"
       "s20|0.3|0.03|--preset small-cell --set particles.volume_fraction=0.2"
       "long|0.05|0.005|--preset long-cell --set particles.volume_fraction=0.1")
for r in 1 2 3; do
 for c in "${cases[@]}"; do
  IFS='|' read name ev soft args <<< "$c"
  for b in old new; do
    /usr/bin/time -f "$r $name event-$b $ev %U %S %e" -a -o times.txt /tmp/granlog-event-$b run --engine event $args --duration $ev --set engine.tc_time_s=1e-6 -o /tmp/evcpu/x.mcap --force --json > $name-$b-$r.json 2>/dev/null
  done
  /usr/bin/time -f "$r $name soft $soft %U %S %e" -a -o times.txt /tmp/granlog-event-new run --engine soft $args --duration $soft --set contact.contact_time_s=2e-5 --threads 1 -o /tmp/evcpu/y.mcap --force --json > $name-soft-$r.json 2>/dev/null
 done
done
echo done >> times.txt
