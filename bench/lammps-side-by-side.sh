#!/usr/bin/env bash
# granlog against LAMMPS on all three cases of BENCHMARKS.md ("Hosts and
# kernels"), one core each, ROUNDS alternating rounds per case (default 5),
# printed and saved to bench/results/lammps-side-by-side.txt.
# Usage: bash bench/lammps-side-by-side.sh [ROUNDS]
# Needs what bench/lammps-compare.sh needs (it installs Debian's lammps with
# apt-get when `lmp` is missing, so run it as root or install lammps first).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
out=bench/results/lammps-side-by-side.txt
mkdir -p bench/results
{
  echo "# bash bench/lammps-side-by-side.sh $rounds, $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
  bash bench/lammps-compare.sh small-0.08 20000 1 "$rounds"
  bash bench/lammps-compare.sh small-0.2 20000 1 "$rounds"
  bash bench/lammps-compare.sh long-0.08 4000 1 "$rounds"
} | tee "$out"
