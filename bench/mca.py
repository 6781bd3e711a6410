#!/usr/bin/env python3
"""Static throughput of granlog's hot loops on several microarchitectures.

usage: python3 bench/mca.py [BINARY] [--cpus skylake-avx512,icelake-server,znver3]

For each kernel it disassembles the function from the release binary, takes
its hottest loop (the longest range closed by a backward conditional branch:
the straight path of one iteration, 4 list entries for the vector contact
searches, 1 for the scalar one, 4 particles for the streaming loops) and
feeds it to llvm-mca for each CPU model. It prints the predicted cycles per
iteration and per entry or particle. llvm-mca models the core only (no cache
misses, no gather microcode on AMD beyond its tables), so it tells which
costs are the microarchitecture's, not what a run will measure; BENCHMARKS.md
sets the two side by side.
"""
import argparse
import re
import shutil
import subprocess
import sys

# (label, symbol regex, instruction that marks the right instance, work items per iteration)
KERNELS = [
    ("contact search, packed-avx2", r"search11packed_avx2", "vperm2f128", 4),
    ("contact search, gather-avx2", r"search11gather_avx2", "vgatherdpd", 4),
    ("contact search, scalar", r"search18entries_in_contact", "ucomisd", 1),
    # Unrolled: the work per iteration is counted from its stores (below).
    ("kick + drift (avx2 copy)", r"kick_drift_loop.*avx2_version", "ymm", None),
    ("pack positions (avx2)", r"search9pack_avx2", "vperm2f128", 4),
]


def functions(binary):
    out = subprocess.run(["nm", binary], capture_output=True, text=True, check=True).stdout
    syms = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in "tT":
            syms.append((int(parts[0], 16), parts[2]))
    syms.sort()
    return syms


def disassemble(binary, start, stop):
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", "-M", "intel", f"--start-address={start:#x}", f"--stop-address={stop:#x}", binary],
        capture_output=True, text=True, check=True).stdout
    insns = []
    for line in out.splitlines():
        m = re.match(r"\s+([0-9a-f]+):\s+(.*)$", line)
        if m:
            text = re.sub(r"\s*#.*$", "", m.group(2)).strip()
            text = re.sub(r"<[^>]*>", "", text).strip()
            insns.append((int(m.group(1), 16), text))
    return insns


def hottest_loop(insns, marker):
    """The innermost (shortest) [target, branch] range closed by a backward
    conditional branch that contains `marker` and more than a handful of
    instructions (not the loop that writes the found entries)."""
    best = None
    for k, (addr, text) in enumerate(insns):
        m = re.match(r"(j[a-z]+)\s+([0-9a-f]+)$", text)
        if not m or m.group(1) == "jmp":
            continue
        target = int(m.group(2), 16)
        if target >= addr:
            continue
        body = [t for a, t in insns if target <= a <= addr]
        if not any(marker in t for t in body) or len(body) < 10:
            continue
        if best is None or len(body) < len(best):
            best = body
    return best


def mca(body, cpu):
    # Branches inside the body become no-ops for the model: one straight iteration.
    lines = [t for t in body if not re.match(r"j[a-z]+\s", t) and not t.startswith("call")]
    asm = ".intel_syntax noprefix\n" + "\n".join(lines) + "\n"
    r = subprocess.run(["llvm-mca", f"-mcpu={cpu}", "-iterations=200", "-summary-view"], input=asm, capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip().splitlines()[:1]
    cycles = re.search(r"Total Cycles:\s+(\d+)", r.stdout)
    return int(cycles.group(1)) / 200 if cycles else None, None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary", nargs="?", default="target/release/granlog")
    ap.add_argument("--cpus", default="skylake-avx512,icelake-server,sapphirerapids,znver3")
    a = ap.parse_args()
    if not shutil.which("llvm-mca"):
        sys.exit("llvm-mca not found (apt-get install llvm)")
    syms = functions(a.binary)
    cpus = a.cpus.split(",")
    print(f"{'kernel':<30} {'insns':>5}  " + "  ".join(f"{c:>15}" for c in cpus))
    print(f"{'':<30} {'':>5}  " + "  ".join(f"{'cycles/item':>15}" for _ in cpus))
    for label, pattern, marker, items in KERNELS:
        best = None
        for k, (addr, name) in enumerate(syms):
            if not re.search(pattern, name):
                continue
            stop = syms[k + 1][0] if k + 1 < len(syms) else addr + 4096
            loop = hottest_loop(disassemble(a.binary, addr, stop), marker)
            # The instance with the most work per iteration (all axes periodic).
            if loop and (best is None or len(loop) > len(best)):
                best = loop
        if not best:
            print(f"{label:<30} (not found)")
            continue
        if items is None:
            # Six position and velocity stores per particle (four per vector).
            stores = sum(1 for t in best if re.match(r"vmovu?pd\s+YMMWORD PTR \[.*\],\s*ymm", t))
            items = 4 * stores / 6 if stores else 1
        cells = []
        for cpu in cpus:
            c, err = mca(best, cpu)
            cells.append(f"{c / items:>15.2f}" if c else f"{'n/a':>15}")
        print(f"{label:<30} {len(best):>5}  " + "  ".join(cells))


if __name__ == "__main__":
    main()
