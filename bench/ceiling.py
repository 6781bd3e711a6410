#!/usr/bin/env python3
"""Ensemble speed-up on two cores, next to what this machine gives two
independent programs at the same moment.

Two independent cells share nothing, so their ensemble speed-up falls short
of 2x mainly where the machine does: a second vCPU that is not a full core,
turbo that drops when both are busy, a neighbour on the host. This script
gauges that with a probe that shares nothing with anything (bench/ceiling.c:
a leapfrog-like streaming loop over as much memory as the cell's state; a
reference for the machine's state, not a bound for granlog's gather-heavy
loops), and, in the same rounds, two ways of running cells side by side:
  - in one process: `granlog bench --ensemble 2` (one cell per thread);
  - as two processes: two `granlog bench --threads 1` at once (as
    `granlog sweep run --jobs 2` runs its tasks).
Each figure is (sum of the two rates) / (one alone's rate), where "one
alone" is the mean of a run just before and one just after (on this host
single runs move by 10-20% from one to the next). The in-process ensemble
sums its copies' rates over the window in which both run; two processes (and
the probe) each report their own whole run, so the slower one may run alone
for a short tail. The ensemble and the two processes go in alternating
order from round to round, and the last line is the median of their ratio
within a round.

usage: python3 bench/ceiling.py [ROUNDS] [--case CASE] [--granlog PATH]
"""
import argparse
import json
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
PARTICLES = {"small-0.08": 1002, "small-0.2": 2506, "long-0.08": 23053}
BYTES_PER_PARTICLE = 261  # measured resident state, BENCHMARKS.md


def build_probe(tmp):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        sys.exit("ceiling.py: needs a C compiler (apt-get install gcc)")
    exe = pathlib.Path(tmp) / "ceiling"
    subprocess.run([cc, "-O3", "-march=native", "-o", str(exe), str(HERE / "ceiling.c")], check=True)
    return exe


def probe(exe, kib, passes, copies):
    procs = [subprocess.Popen([str(exe), str(kib), str(passes)], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True) for _ in range(copies)]
    return [float(p.communicate()[0].split()[1]) for p in procs]


def granlog_rates(granlog, case, steps, copies):
    cmd = [granlog, "bench", "--case", case, "--threads", "1", "--repeat", "1",
           "--particle-steps", str(steps), "--json"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
             for _ in range(copies)]
    out = []
    for p in procs:
        text, _ = p.communicate()
        if p.returncode != 0:
            sys.exit(f"ceiling.py: {' '.join(cmd)} exited with {p.returncode}")
        out.append(json.loads(text)[0]["particle_steps_per_s"])
    return out


def in_process(granlog, case, steps):
    """Summed rate of an in-process ensemble of two cells."""
    out = subprocess.run([granlog, "bench", "--case", case, "--ensemble", "2", "--repeat", "1",
                          "--particle-steps", str(steps), "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)[1]["particle_steps_per_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rounds", nargs="?", type=int, default=10)
    ap.add_argument("--case", default="small-0.2", choices=sorted(PARTICLES))
    ap.add_argument("--granlog", default=str(HERE.parent / "target/release/granlog"))
    ap.add_argument("--particle-steps", type=float, default=1.5e8,
                    help="per granlog measurement (about a second on one core)")
    a = ap.parse_args()
    kib = max(1, PARTICLES[a.case] * BYTES_PER_PARTICLE // 1024)
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_probe(tmp)
        # Size the probe to about a second, like the granlog measurements.
        rate = probe(exe, kib, max(1, 20_000_000 // (kib * 64)), 1)[0]
        passes = max(1, int(rate / (kib * 64)))
        print(f"case {a.case}: probe over {kib} KiB, {passes} passes", file=sys.stderr)
        print(f"{'round':>5} {'machine':>8} {'ensemble':>9} {'2 procs':>8} {'ens/procs':>9}")
        rows = []
        for k in range(a.rounds):
            before = probe(exe, kib, passes, 1)[0]
            pair = sum(probe(exe, kib, passes, 2))
            machine = pair / statistics.mean([before, probe(exe, kib, passes, 1)[0]])
            before = granlog_rates(a.granlog, a.case, a.particle_steps, 1)[0]
            # Alternate which of the two goes first: in a fixed order one of
            # them would always run right after the same thing.
            if k % 2 == 0:
                ensemble = in_process(a.granlog, a.case, a.particle_steps)
                procs = sum(granlog_rates(a.granlog, a.case, a.particle_steps, 2))
            else:
                procs = sum(granlog_rates(a.granlog, a.case, a.particle_steps, 2))
                ensemble = in_process(a.granlog, a.case, a.particle_steps)
            single = statistics.mean([before, granlog_rates(a.granlog, a.case, a.particle_steps, 1)[0]])
            ensemble, procs = ensemble / single, procs / single
            rows.append((machine, ensemble, procs))
            print(f"{k + 1:>5} {machine:>7.2f}x {ensemble:>8.2f}x {procs:>7.2f}x {ensemble / procs:>8.3f}", flush=True)
    med = [statistics.median(r[i] for r in rows) for i in range(3)]
    print(f"medians over {len(rows)} rounds: machine {med[0]:.2f}x, ensemble {med[1]:.2f}x, "
          f"two processes {med[2]:.2f}x")
    rel = statistics.median(r[1] / r[0] for r in rows)
    print(f"ensemble / machine, median of rounds: {rel:.3f}")
    q = sorted(r[1] / r[2] for r in rows)
    print(f"ensemble / two processes, median of rounds: {statistics.median(q):.3f} "
          f"(quartiles {q[len(q) // 4]:.3f}-{q[(3 * len(q)) // 4]:.3f}, {sum(x < 1 for x in q)} of {len(q)} below 1)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
