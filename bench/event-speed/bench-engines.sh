#!/bin/bash
# Alternates the event engine before (old) and after (new) within each round.
cd /tmp/evbench
for r in 1 2 3; do
  for b in old new; do
    echo "round $r $b start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> log.txt
    /tmp/granlog-event-$b bench --engines --repeat 1 --event-seconds 0.2 --json > r$r-$b.json 2> r$r-$b.err
    echo "round $r $b end $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> log.txt
  done
done
echo done >> log.txt
