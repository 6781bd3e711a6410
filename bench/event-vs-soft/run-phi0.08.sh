#!/bin/bash
# Soft t_c series against the event engine, small cell, A = 2.1 d, eps 0.8.
B=${GRANLOG:-granlog}
mkdir -p ${OUT:-event-vs-soft-runs} && cd ${OUT:-event-vs-soft-runs}
common="--set sampling.snapshot_interval_s=0 --viewer off --quiet --force"
for phi in 0.08 0.2; do
  for tc in 1e-6 1e-7 1e-5; do
    nice -n 10 $B run --preset small-cell --engine event --duration 2.0 --set particles.volume_fraction=$phi --set engine.tc_time_s=$tc $common -o ev_${phi}_tc$tc.mcap --json > ev_${phi}_tc$tc.json
  done
  for ct in 2e-5 1e-5 5e-6; do
    nice -n 10 $B run --preset small-cell --duration 1.0 --set particles.volume_fraction=$phi --set contact.contact_time_s=$ct $common -o soft_${phi}_$ct.mcap --json > soft_${phi}_$ct.json
  done
done
for f in *.mcap; do nice -n 10 $B analyze eos --skip 0.3 --force -o ${f%.mcap}.csv $f > /dev/null 2>&1; done
echo done > ALLDONE
