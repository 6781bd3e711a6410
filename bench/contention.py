#!/usr/bin/env python3
"""granlog's threads when something else runs on the machine: two builds side
by side, in the same rounds.

Each round, for each build (in alternating order) and each cell, measures
particle-steps/s of `granlog run ... --record minimal --viewer off --json`:
  - unloaded, on 1, 2 and 4 threads (4: oversubscribed on a 2-CPU host);
  - beside one busy process at normal priority (`sh -c 'while :; do :; done'`),
    on 1 and 2 threads;
  - beside one busy process at nice 19, on 1 and 2 threads;
  - two runs at once, on 2 threads each, against two runs at once on 1
    thread each (each run's rate, the mean of the two);
and, for the ensemble, `granlog bench --ensemble 2` (one cell, then two
single-threaded cells in one process) unloaded and beside each load.
Prints, per build, cell and case, the median over the rounds of the ratio
to the same case on 1 thread (measured in the same round, under the same
load), with the range, and writes every rate to --out as JSON. Beside each
rate it keeps what wall-clock rates on a shared host hide: the run's CPU
time and context switches (wait4) and phase timings, and on 2 or more
threads the governor's windows per width (`timings.team` of `run --json`);
the summary prints their medians for the 2- and 4-thread cases.

The loads are children of this script, so the scheduler treats them as it
treats the runs (one autogroup). The host line (`lscpu`) and the load
average at the start and end of every round are printed beside the results:
on a shared host the "unloaded" case is only as unloaded as the host was.

usage: python3 bench/contention.py [ROUNDS] [--build NAME=PATH [--build NAME=PATH]]
       [--cells long,small,ensemble] [--out FILE]
       (default: 5 rounds of this tree's release build, into
       bench/results/contention.json)
       python3 bench/contention.py --summarize FILE
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

CELLS = {
    "long": ["--preset", "long-cell", "--duration", "0.004"],
    "small": ["--preset", "small-cell", "--set", "particles.volume_fraction=0.2", "--duration", "0.02"],
}
ENSEMBLE = ["--case", "small-0.2", "--ensemble", "2", "--repeat", "1", "--particle-steps", "5e7", "--warmup", "500"]
LOADS = {
    "busy": ["sh", "-c", "while :; do :; done"],
    "nice19": ["nice", "-n", "19", "sh", "-c", "while :; do :; done"],
}


def host_line():
    out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    keys = {}
    for line in out.splitlines():
        k, _, v = line.partition(":")
        keys[k.strip()] = v.strip()
    return (f"{keys.get('Model name', '?')}, family {keys.get('CPU family', '?')} model {keys.get('Model', '?')}, "
            f"L2 {keys.get('L2 cache', '?')}, {os.cpu_count()} CPUs, affinity set {len(os.sched_getaffinity(0))}")


def start_run(granlog, cell, threads, out):
    cmd = [granlog, "run", *CELLS[cell], "--threads", str(threads), "--record", "minimal", "--viewer", "off",
           "--json", "--quiet", "--force", "-o", out]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)


def finish(proc):
    """(particle-steps/s, details) of a finished run: its CPU time and context switches (from wait4, which
    wall-clock figures on a shared host cannot show) and the thread governor's counters (`timings.team`)."""
    out = proc.stdout.read()
    _, status, ru = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.exit(f"a run failed (exit {proc.returncode})")
    res = json.loads(out)
    team = res.get("timings", {}).get("team")
    detail = {"cpu_s": ru.ru_utime + ru.ru_stime, "sys_s": ru.ru_stime, "voluntary_switches": ru.ru_nvcsw,
              "involuntary_switches": ru.ru_nivcsw, "wall_s": res["wall_time_s"], "steps": res["steps"],
              "phase_s": {k: v for k, v in res.get("timings", {}).items() if k.endswith("_s")}}
    if team:
        detail["team_windows"] = {str(w["threads"]): w["windows"] for w in team["by_width"]}
        detail["team_probes"], detail["team_switches"] = team["probes"], team["switches"]
    return res["particle_steps_per_s"], detail


def run(granlog, cell, threads, tmp):
    return finish(start_run(granlog, cell, threads, f"{tmp}/c-{cell}-{threads}.mcap"))


def pair(granlog, cell, threads, tmp):
    a = start_run(granlog, cell, threads, f"{tmp}/p-a.mcap")
    b = start_run(granlog, cell, threads, f"{tmp}/p-b.mcap")
    (ra, da), (rb, _) = finish(a), finish(b)
    return statistics.mean([ra, rb]), da


def ensemble(granlog):
    out = subprocess.run([granlog, "bench", *ENSEMBLE, "--json"], check=True, capture_output=True, text=True).stdout
    one, two = json.loads(out)
    return one["particle_steps_per_s"], two["particle_steps_per_s"]


class Load:
    def __init__(self, name):
        self.proc = subprocess.Popen(LOADS[name]) if name in LOADS else None

    def __enter__(self):
        time.sleep(0.2)  # let the scheduler place it
        return self

    def __exit__(self, *_):
        if self.proc:
            self.proc.kill()
            self.proc.wait()


def one_round(builds, cells, tmp, k):
    """({build: {cell: {case: rate}}}, the same with each run's details) for one round; builds and thread
    counts alternate in order."""
    res = {b: {c: {} for c in cells} for b in builds}
    det = {b: {c: {} for c in cells} for b in builds}
    order = list(builds) if k % 2 == 0 else list(reversed(builds))
    for load in ["none", "busy", "nice19"]:
        with Load(load):
            for b in order:
                for cell in cells:
                    if cell == "ensemble":
                        one, two = ensemble(builds[b])
                        res[b][cell][f"{load}/1"], res[b][cell][f"{load}/2"] = one, two
                        continue
                    threads = [1, 2, 4] if load == "none" else [1, 2]
                    for t in threads if k % 2 == 0 else reversed(threads):
                        res[b][cell][f"{load}/{t}"], det[b][cell][f"{load}/{t}"] = run(builds[b], cell, t, tmp)
    for b in order:
        for cell in cells:
            if cell != "ensemble":
                for t in (1, 2):
                    res[b][cell][f"pair/{t}"], det[b][cell][f"pair/{t}"] = pair(builds[b], cell, t, tmp)
    return res, det


RATIOS = [  # (label, numerator, denominator)
    ("unloaded, 2 threads / 1", "none/2", "none/1"),
    ("busy process, 2 / 1", "busy/2", "busy/1"),
    ("nice-19 process, 2 / 1", "nice19/2", "nice19/1"),
    ("4 threads / 1 (oversubscribed)", "none/4", "none/1"),
    ("4 threads / 2 threads", "none/4", "none/2"),
    ("two runs at once, 2 threads each / 1 each", "pair/2", "pair/1"),
    ("1 thread: busy / unloaded", "busy/1", "none/1"),
]
ENSEMBLE_RATIOS = [
    ("unloaded, ensemble 2 / 1 cell", "none/2", "none/1"),
    ("busy process, ensemble 2 / 1", "busy/2", "busy/1"),
    ("nice-19 process, ensemble 2 / 1", "nice19/2", "nice19/1"),
]


def summary(rounds, builds, cells, details=None):
    lines = []
    for cell in cells:
        lines.append(f"\n{cell}:")
        ratios = ENSEMBLE_RATIOS if cell == "ensemble" else RATIOS
        lines.append(f"  {'case':<44}" + "".join(f"{b:>26}" for b in builds))
        for label, num, den in ratios:
            row = f"  {label:<44}"
            for b in builds:
                r = [x[b][cell][num] / x[b][cell][den] for x, _ in rounds]
                row += f"{statistics.median(r):>9.2f}x ({min(r):.2f}-{max(r):.2f})".rjust(26)
            lines.append(row)
        one = "none/1"
        row = f"  {'1 thread, unloaded, particle-steps/s':<44}"
        for b in builds:
            r = [x[b][cell][one] for x, _ in rounds]
            row += f"{statistics.median(r):>9.3e} ({min(r):.2e}-{max(r):.2e})".rjust(26)
        lines.append(row)
        lines += [f"  {label:<44}" + "".join(c.rjust(56) for c in cols) for label, cols in detail_rows(details, builds, cell)]
    return "\n".join(lines)


DETAIL_CASES = [("unloaded, 2 threads", "none/2"), ("4 threads", "none/4"), ("busy process, 2 threads", "busy/2")]


def detail_rows(details, builds, cell):
    """Rows of what wall-clock rates hide, medians over the rounds: the share of the governor's windows on
    each width, and CPU seconds and voluntary context switches per 1000 steps."""
    if not details or cell == "ensemble":
        return []
    rows = []
    for label, case in DETAIL_CASES:
        runs = {b: [d[b][cell][case] for d in details if case in d.get(b, {}).get(cell, {})] for b in builds}
        if not any(runs.values()):
            continue
        cols = []
        for b in builds:
            r = runs[b]
            if not r:
                cols.append("-")
                continue
            widths = sorted({w for d in r for w in d.get("team_windows", {})}, key=int)
            share = lambda d, w: d["team_windows"].get(w, 0) / max(1, sum(d["team_windows"].values()))
            windows = "/".join(f"{100 * statistics.median(share(d, w) for d in r):.0f}" for w in widths) if widths else "-"
            cpu = statistics.median(1000 * d["cpu_s"] / d["steps"] for d in r)
            vcs = statistics.median(1000 * d["voluntary_switches"] / d["steps"] for d in r)
            cols.append(f"{windows}% on {'/'.join(widths) or '-'}; {cpu:.3f} cpu-s, {vcs:.0f} vcsw /1k steps")
        rows.append((f"{label}: governor windows, CPU", cols))
    return rows


def markdown(rounds, builds, cells, details=None):
    """The summary as a Markdown table: one row per cell and case, one column per build."""
    lines = ["| cell | case | " + " | ".join(builds) + " |", "|---|---|" + "---|" * len(builds)]
    for cell in cells:
        for label, num, den in ENSEMBLE_RATIOS if cell == "ensemble" else RATIOS:
            row = f"| {cell} | {label} |"
            for b in builds:
                r = [x[b][cell][num] / x[b][cell][den] for x, _ in rounds]
                row += f" {statistics.median(r):.2f}x ({min(r):.2f}-{max(r):.2f}) |"
            lines.append(row)
        row = f"| {cell} | 1 thread (1 cell), unloaded, particle-steps/s |"
        for b in builds:
            r = [x[b][cell]["none/1"] for x, _ in rounds]
            row += f" {statistics.median(r):.2e} ({min(r):.2e}-{max(r):.2e}) |"
        lines.append(row)
        for label, cols in detail_rows(details, builds, cell):
            lines.append(f"| {cell} | {label} | " + " | ".join(cols) + " |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rounds", nargs="?", type=int, default=5)
    ap.add_argument("--build", action="append", default=[], metavar="NAME=PATH",
                    help="a granlog binary to measure (give two to compare them); default: this tree's release build")
    ap.add_argument("--cells", default="long,small,ensemble")
    ap.add_argument("--duration-scale", type=float, default=1.0, metavar="X",
                    help="multiply each cell's simulated --duration by X: the default runs (~1 s of wall time) "
                         "sit inside the thread governor's first probing windows; X = 10 measures the width it settles on")
    ap.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent / "results" / "contention.json"),
                    help="write every rate of every round here (JSON), after each round (default: %(default)s)")
    ap.add_argument("--summarize", metavar="FILE", help="print the summary of a file --out wrote, and measure nothing")
    ap.add_argument("--markdown", action="store_true", help="with --summarize: also as a Markdown table")
    a = ap.parse_args()
    root = pathlib.Path(__file__).resolve().parent.parent
    builds = dict(b.split("=", 1) for b in a.build) or {"this": str(root / "target/release/granlog")}
    cells = a.cells.split(",")
    if a.duration_scale <= 0:
        ap.error("--duration-scale must be > 0")
    for args in CELLS.values():
        i = args.index("--duration") + 1
        args[i] = repr(float(args[i]) * a.duration_scale)
    if len(os.sched_getaffinity(0)) != 2:
        print(f"note: the cases are meant for 2 CPUs; this process may use {len(os.sched_getaffinity(0))}", file=sys.stderr)
    host = host_line()
    print(f"host: {host}", flush=True)
    tmp = pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / f"granlog-contention-{os.getpid()}"
    tmp.mkdir(parents=True, exist_ok=True)
    rounds, details = [], []
    if a.summarize:
        saved = json.loads(pathlib.Path(a.summarize).read_text())
        rounds = [(r["rates"], r["load_average"]) for r in saved["rounds"]]
        details = [r["details"] for r in saved["rounds"] if "details" in r]
        builds = dict.fromkeys(rounds[0][0])
        cells = [c for c in cells if c in next(iter(rounds[0][0].values()))]
        print(f"\nmedians over {len(rounds)} rounds (range), host: {saved['host']}")
        print(summary(rounds, builds, cells, details))
        if a.markdown:
            print("\n" + markdown(rounds, builds, cells, details))
        return 0
    for k in range(a.rounds):
        before = os.getloadavg()[0]
        res, det = one_round(builds, cells, tmp, k)
        loads = (before, os.getloadavg()[0])
        rounds.append((res, loads))
        details.append(det)
        print(f"round {k + 1}: load average {loads[0]:.2f} -> {loads[1]:.2f}; " + "; ".join(
            f"{b} long 2/1 unloaded {res[b]['long']['none/2'] / res[b]['long']['none/1']:.2f}x busy "
            f"{res[b]['long']['busy/2'] / res[b]['long']['busy/1']:.2f}x" for b in builds if "long" in cells), flush=True)
        if a.out:  # after every round, so that a stopped run keeps what it measured
            pathlib.Path(a.out).write_text(json.dumps({"host": host, "duration_scale": a.duration_scale, "rounds": [
                {"rates": r, "load_average": l, "details": d} for (r, l), d in zip(rounds, details)]}, indent=1))
    print(f"\nmedians over {len(rounds)} rounds (range), host: {host}")
    print(summary(rounds, builds, cells, details))
    for f in tmp.glob("*.mcap"):
        f.unlink()
    tmp.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
