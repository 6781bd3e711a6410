#!/usr/bin/env python3
"""Link runs made by the sweeps of small.toml, long.toml and tc.toml into a directory
planned by `granlog reproduce --protocol paper-amplitudes --dir ALL --plan-only`.

Each existing task is matched to the protocol's task with the same group kind, parameters and
seed (not by index), and its log is symlinked under the protocol task's output name; a log
already there is left alone. `granlog sweep status ALL` then checks every linked log against its
task's config.

Usage: python3 link-runs.py ALL SWEEP_DIR [SWEEP_DIR ...]
"""
import json
import os
import sys
from pathlib import Path


def key(task, group):
    def num(v):
        # A cell size is a list of numbers, the other axes single ones.
        return tuple(round(float(x), 12) for x in v) if isinstance(v, list) else round(float(v), 12)

    params = tuple(sorted((k, num(v)) for k, v in task["parameters"].items()))
    return (group, params, task["seed"])


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    dest = Path(sys.argv[1])
    want = {}
    for t in json.loads((dest / "manifest.json").read_text())["tasks"]:
        want.setdefault(key(t, t["group"]), t)
    linked = missing = 0
    for src in map(Path, sys.argv[2:]):
        for t in json.loads((src / "manifest.json").read_text())["tasks"]:
            log = src / t["output"]
            if not log.exists():
                continue
            # small.toml/long.toml groups have the protocol's names; tc.toml's "tc" as well
            target = want.get(key(t, t["group"]))
            if target is None:
                missing += 1
                print(f"no protocol task for {src}/{t['output']} ({t['group']}, {t['parameters']}, seed {t['seed']})", file=sys.stderr)
                continue
            out = dest / target["output"]
            out.parent.mkdir(parents=True, exist_ok=True)
            if not out.exists() and not out.is_symlink():
                os.symlink(log.resolve(), out)
                linked += 1
    print(f"linked {linked} logs into {dest}; {missing} without a matching protocol task")


if __name__ == "__main__":
    main()
