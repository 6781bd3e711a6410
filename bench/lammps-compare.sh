#!/usr/bin/env bash
# granlog against LAMMPS on the same system and the same start.
# Usage: bench/lammps-compare.sh [small-0.08|small-0.2|long-0.08] [steps] [procs] [rounds]
# Installs LAMMPS from Debian if missing; needs .venv (bash .ci/python-venv.sh).
# With rounds > 1 the two codes run alternately, rounds times each, and the
# ratio printed is the median of the rounds' ratios: on a shared machine one
# run of each can be 50% apart from the next.
set -euo pipefail
cd "$(dirname "$0")/.."
case_name=${1:-small-0.08}
steps=${2:-20000}
procs=${3:-1}
rounds=${4:-1}
case $case_name in
  small-0.08) preset=small-cell; phi=0.08; xbound=p; xwalls=0 ;;
  small-0.2)  preset=small-cell; phi=0.2;  xbound=p; xwalls=0 ;;
  long-0.08)  preset=long-cell;  phi=0.08; xbound=f; xwalls=1 ;;
  *) echo "unknown case $case_name" >&2; exit 2 ;;
esac
if ! command -v lmp >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq lammps >/dev/null
fi
[ -x .venv/bin/python ] || bash .ci/python-venv.sh
cargo build --release -q
granlog=target/release/granlog
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The anchor's system: k = 4000 N/m, dt = (1/60 s)/43400, skin 0.25 d.
# LAMMPS's gran/hooke does not clip the dashpot: its gamma_n = 23251.6 /s (pairs)
# and 16441.4 /s (plates) give eps = 0.799 and 0.803 there; granlog's clipped
# contacts get the same k and eps from eps = 0.8, t_c = 1.82891e-5 s.
common=(--set contact.restitution=0.8 --set contact.contact_time_s=1.8289114126852036e-5
        --set integration.steps_per_contact=47.6248 --set integration.neighbour_skin_d=0.25
        --set particles.volume_fraction=$phi --set viewer.level=off)
# A steady-state start: 0.1 s (6 periods, snapshot at phase 0).
$granlog run --preset $preset "${common[@]}" --duration 0.1 --set sampling.snapshot_interval_s=0.1 \
  --record default --quiet --output "$work/start.mcap" > /dev/null
.venv/bin/python bench/lammps/snapshot_to_data.py "$work/start.mcap" "$work/start.data"
derived=$($granlog config --preset $preset "${common[@]}" --json)
get() { echo "$derived" | .venv/bin/python -c "import json,sys; v=json.load(sys.stdin)['derived']['$1']; print(int(v) if float(v).is_integer() else v)"; }
n=$(get n_particles); m=$(get mass_kg); k=$(get pair_stiffness_n_per_m)
dt=$(get dt_s)
read -r lx _ lz < <(echo "$derived" | .venv/bin/python -c "import json,sys; c=json.load(sys.stdin)['config']; d=c['particles']['diameter_m']; s=c['cell']['size_d']; print(s[0]*d, s[1]*d, s[2]*d)")
d=610e-6
gn=23251.6; gwn=16441.4
amp=$(python3 -c "print(2.1 * $d)"); skin=$(python3 -c "print(0.25 * $d)")

if [ "$procs" -gt 1 ]; then launcher=(mpirun --allow-run-as-root --oversubscribe -np "$procs"); else launcher=(); fi
lammps_once() {
  "${launcher[@]}" lmp -in bench/lammps/in.vibrated -log "$work/lammps.log" -screen none \
    -var data "$work/start.data" -var xbound $xbound -var xwalls $xwalls -var kn "$k" -var gn "$gn" \
    -var gw "$gwn" -var skin "$skin" -var dt "$dt" -var A "$amp" -var period "$(python3 -c 'print(1/60)')" \
    -var H "$lz" -var Lx "$lx" -var steps "$steps" -var pave 0
  python3 -c "print($n * $steps / $(grep -m1 "^Loop time" "$work/lammps.log" | awk '{print $4}'))"
}
# One round: granlog's median of three, as `granlog bench` measures; more
# rounds: one measurement of each per round.
granlog_repeat=3; [ "$rounds" -gt 1 ] && granlog_repeat=1
granlog_once() {
  $granlog bench --case "$case_name" --threads "$procs" --warmup 0 --particle-steps "$(python3 -c "print($n * $steps)")" \
    --repeat "$granlog_repeat" --set init.placement=log --set init.start_log="$work/start.mcap" --set particles.count="$n" --json 2>/dev/null |
    .venv/bin/python -c "
import json, sys
r = json.load(sys.stdin)[0]
k = r['kernels']
trial = ', '.join(f\"{t['kernel']} {t['ns_per_entry']:.2f}\" for t in k['trial'])
steps = ', '.join(f\"{t['kernel']} {t['ns_per_particle_step']:.2f}\" for t in k.get('step_trial', []))
open('$work/kernels.txt', 'w').write(f\"contact search {k['contact_search']} ({k['chosen_by']}{'; ns per entry: ' + trial if trial else ''}{'; whole steps, ns per particle-step: ' + steps if steps else ''}), streaming {k['streaming']}\")
print(r['particle_steps_per_s'])"
}
lammps_rates=(); granlog_rates=()
for ((r = 0; r < rounds; r++)); do
  lammps_rates+=("$(lammps_once)")
  granlog_rates+=("$(granlog_once)")
done
read -r lammps_rate granlog_rate ratio ratios < <(python3 - "${lammps_rates[*]}" "${granlog_rates[*]}" <<'PY'
import statistics, sys
l, g = ([float(x) for x in a.split()] for a in sys.argv[1:3])
r = [b / a for a, b in zip(l, g)]
print(statistics.median(l), statistics.median(g), statistics.median(r), ",".join(f"{x:.2f}" for x in r))
PY
)
loop=$(grep -m1 "^Loop time" "$work/lammps.log")
median=""; [ "$rounds" -gt 1 ] && median="median of $rounds, "
echo "case $case_name: N = $n, $steps steps, $procs core(s), k = $k N/m, dt = $dt s"
echo "host: $(lscpu | sed -n 's/^Model name: *//p' | head -1), L2 $(lscpu | sed -n 's/^L2 cache: *//p' | head -1) = $(cat /sys/devices/system/cpu/cpu0/cache/index2/size 2>/dev/null || echo ?) per core, family $(sed -n 's/^cpu family\t*: //p' /proc/cpuinfo | head -1) model $(sed -n 's/^model\t*: //p' /proc/cpuinfo | head -1), $(nproc) CPU(s)"
echo "granlog kernels: $(cat "$work/kernels.txt")"
echo "LAMMPS ($(lmp -h | grep -m1 'Simulator' | sed 's/.*Simulator - //')): $(printf '%.3e' "$lammps_rate") particle-steps/s  (${median}last: $loop)"
echo "granlog $($granlog --version | awk '{print $2}'): $(printf '%.3e' "$granlog_rate") particle-steps/s"
if [ "$rounds" -gt 1 ]; then
  echo "ratio granlog / LAMMPS: $(printf '%.2f' "$ratio") (median of the rounds' ratios: $ratios)"
else
  echo "ratio granlog / LAMMPS: $(printf '%.2f' "$ratio")"
fi
