#!/usr/bin/env python3
"""Throughput of the sweep runner's local pool on two cores: `granlog sweep
run --jobs 2` against `--jobs 1` on the same plan of small cells. The pool
runs each task as a whole run (placing, stepping, recording the default
channels, finishing the log) in a process of its own (`granlog sweep
task`), as the pool does. This is the ensemble a user gets from a sweep.

The plan is TASKS runs of the LAMMPS-matched small cell (`granlog bench`'s
small-0.08 or small-0.2 system), DURATION simulated seconds each. Rounds
alternate the two pool sizes, rerunning every task (--force); the figure is
the median over rounds of (particle-steps / wall s at --jobs 2) / (the same
at --jobs 1), each pair run back to back.

With --against OTHER (another granlog build), each round measures both
builds the same way, in alternating order, on the same plan, and prints
their speed-ups and the ratio of their --jobs 2 rates (this build / OTHER).

usage: python3 bench/sweep-scaling.py [ROUNDS] [--phi 0.2] [--tasks 8] [--duration 0.03] [--against OTHER]
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent

SPEC = """name = "sweep-scaling"
preset = "small-cell"
# The LAMMPS-matched system of `granlog bench` (src/bench.rs, lammps_matched).
set = [
  "contact.restitution=0.8",
  "contact.contact_time_s=1.8289114126852036e-5",
  "integration.steps_per_contact=47.6248",
  "integration.neighbour_skin_d=0.25",
  "particles.volume_fraction={phi}",
  "run.duration_s={duration}",
]
role = "eos"
skip_s = 0.0
[axes]
seeds = {tasks}
"""


def pool(granlog, plan, jobs):
    p = subprocess.run([granlog, "sweep", "run", str(plan), "--jobs", str(jobs), "--force", "--quiet", "--json"],
                       capture_output=True, text=True)
    # `sweep run` exits 1 when a task fails or goes unstable.
    if p.returncode != 0:
        sys.exit(f"sweep-scaling.py: granlog sweep run --jobs {jobs} exited with {p.returncode}:\n{p.stdout}{p.stderr}")
    r = json.loads(p.stdout)
    return r["particle_steps"] / r["wall_time_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rounds", nargs="?", type=int, default=6)
    ap.add_argument("--phi", type=float, default=0.2)
    ap.add_argument("--tasks", type=int, default=8)
    ap.add_argument("--duration", type=float, default=0.03, help="simulated seconds per run")
    ap.add_argument("--granlog", default=str(HERE.parent / "target/release/granlog"))
    ap.add_argument("--against", metavar="OTHER", help="a second granlog build, measured in the same rounds")
    a = ap.parse_args()
    if a.against:
        return compare(a)
    with tempfile.TemporaryDirectory() as tmp:
        spec = pathlib.Path(tmp) / "spec.toml"
        spec.write_text(SPEC.format(phi=a.phi, duration=a.duration, tasks=a.tasks))
        plan = pathlib.Path(tmp) / "plan"
        subprocess.run([a.granlog, "sweep", "plan", str(spec), "--dir", str(plan)], check=True, capture_output=True)
        print(f"{'round':>5} {'--jobs 1':>10} {'--jobs 2':>10} {'speed-up':>9}")
        ratios = []
        for k in range(a.rounds):
            # Alternate which pool size runs first in a round.
            if k % 2 == 0:
                one = pool(a.granlog, plan, 1)
                two = pool(a.granlog, plan, 2)
            else:
                two = pool(a.granlog, plan, 2)
                one = pool(a.granlog, plan, 1)
            ratios.append(two / one)
            print(f"{k + 1:>5} {one:>10.3e} {two:>10.3e} {two / one:>8.2f}x", flush=True)
    q = sorted(ratios)
    print(f"median speed-up over {len(q)} rounds: {statistics.median(q):.2f}x "
          f"(range {q[0]:.2f}-{q[-1]:.2f}x), {a.tasks} runs of {a.duration} s at phi {a.phi}")
    return 0


def compare(a):
    builds = [a.granlog, a.against]
    with tempfile.TemporaryDirectory() as tmp:
        spec = pathlib.Path(tmp) / "spec.toml"
        spec.write_text(SPEC.format(phi=a.phi, duration=a.duration, tasks=a.tasks))
        plan = pathlib.Path(tmp) / "plan"
        subprocess.run([a.granlog, "sweep", "plan", str(spec), "--dir", str(plan)], check=True, capture_output=True)
        print(f"{'round':>5} {'this 1':>10} {'this 2':>10} {'other 1':>10} {'other 2':>10} "
              f"{'this x':>7} {'other x':>7} {'this/other at 2':>16}")
        this_x, other_x, at_two = [], [], []
        for k in range(a.rounds):
            order = [(b, j) for b in (0, 1) for j in (1, 2)]
            if k % 2 == 1:
                order.reverse()
            rate = {}
            for b, j in order:
                rate[(b, j)] = pool(builds[b], plan, j)
            this_x.append(rate[(0, 2)] / rate[(0, 1)])
            other_x.append(rate[(1, 2)] / rate[(1, 1)])
            at_two.append(rate[(0, 2)] / rate[(1, 2)])
            print(f"{k + 1:>5} {rate[(0, 1)]:>10.3e} {rate[(0, 2)]:>10.3e} {rate[(1, 1)]:>10.3e} {rate[(1, 2)]:>10.3e} "
                  f"{this_x[-1]:>6.2f}x {other_x[-1]:>6.2f}x {at_two[-1]:>15.3f}x", flush=True)
    med = statistics.median
    print(f"medians over {a.rounds} rounds: this build {med(this_x):.2f}x, other {med(other_x):.2f}x, "
          f"this/other at --jobs 2 {med(at_two):.3f}x; {a.tasks} runs of {a.duration} s at phi {a.phi}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
