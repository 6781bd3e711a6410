#!/usr/bin/env python3
"""Simulated cache misses of granlog's kernels for the caches of other hosts.

usage: python3 bench/cachegrind.py [BINARY] [--cases small-0.2,long-0.08]
       [--kernels scalar,gather-avx2,packed-avx2] [--json]

`valgrind --tool=cachegrind` runs `granlog bench` under a simulated L1 data
cache and a last level set to each host's L2 (cachegrind models two levels:
what misses this "LL" misses the core's private L2, and goes to L3 on every
host measured). The counts are instructions and simulated misses, not
seconds: the same on any machine, whatever else it runs, so they show which
costs follow the cache sizes, not how fast a host is. For each case, host
and contact-search kernel it prints, per particle-step of the whole process
(start-up, placement and the kernel trial included, under 3% here), the
instructions, L1d misses and L2 misses, and the same for the contact search
alone (the functions of the kernel, as cg_annotate names them).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

# label, L1d (bytes, ways), L2 (bytes, ways): from each host's `lscpu` and
# its vendor's documentation of the ways.
HOSTS = [
    ("AMD EPYC Zen 3 (512 KiB L2)", (32768, 8), (524288, 8)),
    ("Xeon Skylake-SP (1 MiB L2)", (32768, 8), (1048576, 16)),
    ("Xeon, 2 MiB L2 (Sapphire Rapids class)", (49152, 12), (2097152, 16)),
]

# The functions of each contact-search kernel in cg_annotate's output.
SEARCH = {
    "scalar": r"search::entries_in_contact\b",
    "gather-avx2": r"search::avx2::gather_avx2",
    "packed-avx2": r"search::avx2::packed_avx2",
}

PARTICLE_STEPS = {"small-0.2": 5e6, "small-0.08": 5e6, "long-0.08": 2e7}


def run(binary, case, kernel, host, outdir):
    label, d1, ll = host
    out = os.path.join(outdir, f"cg-{case}-{kernel}-{d1[0]}-{ll[0]}.out")
    steps = PARTICLE_STEPS.get(case, 1e7)
    cmd = [
        "valgrind", "--tool=cachegrind", "--cache-sim=yes",
        f"--I1=32768,8,64", f"--D1={d1[0]},{d1[1]},64", f"--LL={ll[0]},{ll[1]},64",
        f"--cachegrind-out-file={out}",
        binary, "bench", "--case", case, "--threads", "1", "--contact-search", kernel,
        "--repeat", "1", "--particle-steps", f"{steps:g}", "--warmup", "100", "--json",
    ]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"cachegrind failed for {case} {kernel} {label}:\n{p.stderr[-2000:]}")
    bench = json.loads(p.stdout)
    result = bench[0] if isinstance(bench, list) else bench
    ps = result["n_particles"] * result["steps"]
    ann = subprocess.run(["cg_annotate", "--show=Ir,D1mr,D1mw,DLmr,DLmw", out], capture_output=True, text=True).stdout
    total = None
    search = [0, 0, 0, 0, 0]
    for line in ann.splitlines():
        if "PROGRAM TOTALS" in line and total is None:
            total = counts(line)
        elif re.search(SEARCH[kernel], line):
            c = counts(line)
            search = [a + b for a, b in zip(search, c)]
    os.remove(out)
    per = lambda c: {"instructions": c[0] / ps, "l1d_misses": (c[1] + c[2]) / ps, "l2_misses": (c[3] + c[4]) / ps}
    return {"case": case, "kernel": kernel, "host": label, "particle_steps": ps, "total": per(total), "search": per(search)}


def counts(line):
    """The five counts at the start of a cg_annotate row (a zero has no percentage)."""
    vals = []
    for tok in line.split():
        if re.fullmatch(r"[\d,]+", tok):
            vals.append(int(tok.replace(",", "")))
        elif not re.fullmatch(r"\(\s*[\d.]+%\)|\(|[\d.]+%\)", tok):
            break
        if len(vals) == 5:
            break
    return (vals + [0] * 5)[:5]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binary", nargs="?", default="target/release/granlog")
    ap.add_argument("--cases", default="small-0.2,long-0.08")
    ap.add_argument("--kernels", default="scalar,gather-avx2,packed-avx2")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    for tool in ("valgrind", "cg_annotate"):
        if not shutil.which(tool):
            sys.exit(f"{tool} not found (Debian package valgrind)")
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for case in a.cases.split(","):
            for host in HOSTS:
                for kernel in a.kernels.split(","):
                    print(f"cachegrind: {case} {kernel} {host[0]}", file=sys.stderr)
                    rows.append(run(a.binary, case, kernel, host, d))
    if a.json:
        print(json.dumps(rows, indent=1))
        return
    print("| case | caches of | kernel | instr./particle-step | L1d misses | L2 misses | search: instr. | search: L1d misses | search: L2 misses |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        t, s = r["total"], r["search"]
        print(f"| {r['case']} | {r['host']} | {r['kernel']} | {t['instructions']:.0f} | {t['l1d_misses']:.2f} | {t['l2_misses']:.3f} "
              f"| {s['instructions']:.0f} | {s['l1d_misses']:.2f} | {s['l2_misses']:.3f} |")


if __name__ == "__main__":
    main()
