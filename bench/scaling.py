#!/usr/bin/env python3
"""Two-core scaling of the long cell, measured against what the machine gives
two independent copies of it at the same moment.

On a shared or virtual machine the second core does not always deliver a
full core: then no code can scale, and a speed-up alone says little. Each
round measures, back to back:
  - the long cell on 1 and on 2 threads (`granlog bench --threads 1 --threads 2`);
  - one and two independent copies of it (`granlog bench --ensemble 2`),
and prints both ratios, and the median of their quotient: the share of the
host's two cores the team gets. Rounds where the copies reach (nearly) 2x
are the ones where the machine had two free cores.

usage: python3 bench/scaling.py [ROUNDS] [--granlog PATH] [--case CASE]
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys


def bench(granlog, case, extra):
    # Two rounds, in both orders (granlog bench alternates them), so that
    # neither variant is always the first run of the process.
    out = subprocess.run([granlog, "bench", "--case", case, "--repeat", "2", "--json", *extra],
                         check=True, capture_output=True, text=True).stdout
    return [statistics.mean(r["repeats"]) for r in json.loads(out)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rounds", nargs="?", type=int, default=10)
    ap.add_argument("--granlog", default=str(pathlib.Path(__file__).resolve().parent.parent / "target/release/granlog"))
    ap.add_argument("--case", default="long-0.08")
    ap.add_argument("--quiet-above", type=float, default=1.9,
                    help="a round counts as quiet when two independent copies reach this speed-up")
    a = ap.parse_args()
    print(f"{'round':>5} {'1 thread':>10} {'2 threads':>10} {'speed-up':>9} {'copies x2':>10}")
    rows = []
    for k in range(a.rounds):
        one, two = bench(a.granlog, a.case, ["--threads", "1", "--threads", "2"])
        single, pair = bench(a.granlog, a.case, ["--ensemble", "2"])
        rows.append((two / one, pair / single))
        print(f"{k + 1:>5} {one:>10.3e} {two:>10.3e} {two / one:>8.2f}x {pair / single:>9.2f}x", flush=True)
    quiet = [s for s, e in rows if e >= a.quiet_above]
    print(f"median speed-up, all {len(rows)} rounds: {statistics.median(s for s, _ in rows):.2f}x "
          f"(independent copies: {statistics.median(e for _, e in rows):.2f}x)")
    # Each round's speed-up over what two copies reached in the same round:
    # how much of the host's two cores the team gets, whatever the host does.
    print(f"median of the rounds' speed-up / copies: {statistics.median(s / e for s, e in rows):.3f}")
    if quiet:
        print(f"median speed-up, {len(quiet)} quiet rounds (copies >= {a.quiet_above}x): {statistics.median(quiet):.2f}x")
    else:
        print(f"no quiet round: two independent copies never reached {a.quiet_above}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
