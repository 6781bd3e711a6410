#!/usr/bin/env python3
"""Cost of the live view (`granlog run --live`), and first-frame latency.

Runs the same case in three modes, interleaved round by round (plain,
--live with no client, --live with one client subscribed to everything;
the order rotates each round), and reports the run loop's wall time
(`wall_time_s` of `--json`) and the run process's CPU time (user + system,
all its threads, the live server's included) as medians and as the median
of each round's ratios against the plain run: on a shared machine absolute
rates drift between minutes, ratios of neighbours less, and CPU time far
less than wall time (it does not count the time spent waiting for a core).

Then the first-frame latency: a client connects to a running long cell
after DELAY s and waits for its first /points message.

The client is examples/live_client (build it with
`cargo build --release --example live_client`).

usage: python3 bench/live-overhead.py [--bin target/release/granlog]
        [--client target/release/examples/live_client] [--rounds 3] [--json]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile
import time

CASES = {
    # Snapshots far more often than a viewer draws: the thinning works.
    "small-dense-snapshots": ["--preset", "small-cell", "--duration", "0.3", "--viewer", "full",
                              "--set", "sampling.snapshot_interval_s=0.0005",
                              "--set", "viewer.scene_interval_s=0.0005"],
    # The paper's cell, big messages (1.1 MB /particles, /points, /scene).
    "long-cell-snapshots": ["--preset", "long-cell", "--duration", "0.02", "--viewer", "full",
                            "--set", "sampling.snapshot_interval_s=0.001",
                            "--set", "viewer.scene_interval_s=0.001"],
}


def wait_addr(err_path, proc, timeout=30.0):
    t = time.time()
    while time.time() - t < timeout:
        with open(err_path) as f:
            m = re.search(r"ws://[0-9.:]+", f.read())
        if m:
            return m.group(0)
        if proc.poll() is not None:
            raise RuntimeError("run ended before printing its live address")
        time.sleep(0.02)
    raise RuntimeError("no live address")


def run_once(a, case, mode, tmp):
    out = os.path.join(tmp, f"{mode}.mcap")
    cmd = [a.bin, "run", *CASES[case], "--threads", "1", "--quiet", "--json", "--force", "--output", out]
    if mode != "plain":
        cmd += ["--live", "127.0.0.1:0"]
    err_path = os.path.join(tmp, "err.txt")
    with open(err_path, "w") as err:
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
        client = None
        if mode == "client":
            addr = wait_addr(err_path, p)
            client = subprocess.Popen([a.client, addr, "600"], stdout=subprocess.PIPE, text=True)
        stdout = p.stdout.read()
        _, status, ru = os.wait4(p.pid, 0)
        if status != 0:
            raise RuntimeError(f"{cmd} failed")
        cpu_s = ru.ru_utime + ru.ru_stime
        received = None
        if client:
            rep = json.loads(client.communicate()[0])
            received = {t: v["messages"] for t, v in rep["topics"].items()}
    s = json.loads(stdout)
    return (s["wall_time_s"], cpu_s), received


def first_frame(a, delay_s, tmp):
    out = os.path.join(tmp, "ff.mcap")
    cmd = [a.bin, "run", "--preset", "long-cell", "--duration", "0.05", "--threads", "1", "--quiet",
           "--force", "--output", out, "--set", "sampling.snapshot_interval_s=0.002", "--live", "127.0.0.1:0"]
    err_path = os.path.join(tmp, "ff-err.txt")
    with open(err_path, "w") as err:
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        addr = wait_addr(err_path, p)
        time.sleep(delay_s)
        rep = json.loads(subprocess.run([a.client, addr, "60", "/points"], capture_output=True, text=True, check=True).stdout)
        p.kill()
        p.wait()
    return rep["connected_s"], rep["topics"]["/points"]["first_message_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release/granlog")
    ap.add_argument("--client", default="target/release/examples/live_client")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--first-frame", type=int, default=5, help="first-frame measurements")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    modes = ["plain", "live", "client"]
    result = {"cases": {}, "first_frame": []}
    with tempfile.TemporaryDirectory() as tmp:
        for case in a.cases.split(","):
            walls = {m: [] for m in modes}
            cpus = {m: [] for m in modes}
            ratios = {m: [] for m in modes[1:]}
            cpu_ratios = {m: [] for m in modes[1:]}
            received = None
            for r in range(a.rounds):
                order = modes[r % 3:] + modes[:r % 3]
                got = {}
                for m in order:
                    got[m], rec = run_once(a, case, m, tmp)
                    received = rec or received
                for m in modes:
                    walls[m].append(got[m][0])
                    cpus[m].append(got[m][1])
                for m in modes[1:]:
                    ratios[m].append(got[m][0] / got["plain"][0])
                    cpu_ratios[m].append(got[m][1] / got["plain"][1])
            result["cases"][case] = {
                "wall_s_median": {m: statistics.median(v) for m, v in walls.items()},
                "wall_s": walls,
                "ratio_to_plain_median": {m: statistics.median(v) for m, v in ratios.items()},
                "ratios": ratios,
                "cpu_s_median": {m: statistics.median(v) for m, v in cpus.items()},
                "cpu_s": cpus,
                "cpu_ratio_to_plain_median": {m: statistics.median(v) for m, v in cpu_ratios.items()},
                "cpu_ratios": cpu_ratios,
                "client_received": received,
            }
        for _ in range(a.first_frame):
            c, f = first_frame(a, 3.0, tmp)
            result["first_frame"].append({"connected_s": c, "first_points_s": f})
    if a.json:
        print(json.dumps(result, indent=1))
        return
    for case, r in result["cases"].items():
        print(f"{case}: wall s median plain {r['wall_s_median']['plain']:.2f}, live {r['wall_s_median']['live']:.2f}, "
              f"client {r['wall_s_median']['client']:.2f}; ratio medians live/plain "
              f"{r['ratio_to_plain_median']['live']:.3f} {r['ratios']['live']}, client/plain "
              f"{r['ratio_to_plain_median']['client']:.3f} {r['ratios']['client']}; CPU ratio medians live/plain "
              f"{r['cpu_ratio_to_plain_median']['live']:.3f}, client/plain {r['cpu_ratio_to_plain_median']['client']:.3f}; "
              f"client got {r['client_received']}")
    ff = [x["first_points_s"] for x in result["first_frame"]]
    print(f"first /points after connecting mid-run: median {statistics.median(ff)*1e3:.1f} ms, all {[round(x*1e3,1) for x in ff]} ms")


if __name__ == "__main__":
    main()
