#!/usr/bin/env python3
"""Paired comparison of two granlog binaries on one case: is B faster than A?

On a shared or virtual machine one binary's throughput drifts by 10-20%
within minutes, so two medians measured one after the other say little.
This runs short measurements of A and B alternately (A B, B A, A B, ...)
and reports the median of the ratios B/A of the adjacent pairs, with their
quartiles. Run it once with the same binary as A and B to see what this
machine resolves (an A/A run on the development VM: 0.998, quartiles
0.959-1.056).

usage: python3 bench/ab.py A_BINARY B_BINARY [--pairs 30] [--case long-0.08]
                           [--threads 2 | --ensemble 2] [--particle-steps 6e7]
"""
import argparse
import json
import statistics
import subprocess


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--pairs", type=int, default=30)
    ap.add_argument("--case", default="long-0.08")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ensemble", type=int, help="compare ensembles of this many cells instead of thread counts")
    ap.add_argument("--particle-steps", default="6e7")
    a = ap.parse_args()
    variant = ["--ensemble", str(a.ensemble)] if a.ensemble else ["--threads", str(a.threads)]

    def rate(binary):
        out = subprocess.run([binary, "bench", "--case", a.case, *variant, "--repeat", "1",
                              "--particle-steps", a.particle_steps, "--warmup", "500", "--json"],
                             check=True, capture_output=True, text=True).stdout
        # With --ensemble the last row is the ensemble of N.
        return json.loads(out)[-1]["particle_steps_per_s"]

    ra, rb = [], []
    for k in range(a.pairs):
        if k % 2 == 0:
            ra.append(rate(a.a))
            rb.append(rate(a.b))
        else:
            rb.append(rate(a.b))
            ra.append(rate(a.a))
    ratios = [b / x for x, b in zip(ra, rb)]
    q = statistics.quantiles(ratios, n=4)
    print(f"{a.case} {' '.join(variant)}: A {statistics.median(ra):.3e}, B {statistics.median(rb):.3e} particle-steps/s; "
          f"B/A paired median {statistics.median(ratios):.3f} (quartiles {q[0]:.3f}..{q[2]:.3f}, {a.pairs} pairs)")


if __name__ == "__main__":
    main()
