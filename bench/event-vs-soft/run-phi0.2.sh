#!/bin/bash
B=${GRANLOG:-granlog}
mkdir -p ${OUT:-event-vs-soft-runs} && cd ${OUT:-event-vs-soft-runs}
common="--set sampling.snapshot_interval_s=0 --viewer off --quiet --force"
phi=0.2
nice -n 10 $B run --preset small-cell --engine event --duration 1.3 --set particles.volume_fraction=$phi $common -o ev_${phi}_tc1e-6.mcap --json > ev_${phi}_tc1e-6.json
for ct in 2e-5 1e-5; do
  nice -n 10 $B run --preset small-cell --duration 0.8 --set particles.volume_fraction=$phi --set contact.contact_time_s=$ct $common -o soft_${phi}_$ct.mcap --json > soft_${phi}_$ct.json
done
nice -n 10 $B run --preset small-cell --engine event --duration 1.3 --set particles.volume_fraction=$phi --set engine.tc_time_s=1e-7 $common -o ev_${phi}_tc1e-7.mcap --json > ev_${phi}_tc1e-7.json
nice -n 10 $B run --preset small-cell --engine event --duration 1.3 --set particles.volume_fraction=$phi --set engine.tc_time_s=1e-5 $common -o ev_${phi}_tc1e-5.mcap --json > ev_${phi}_tc1e-5.json
echo done > ALLDONE2
