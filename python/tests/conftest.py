"""Fixtures: fresh small-cell, long-cell and killed logs made by the granlog binary.

GRANLOG_BIN names the binary (default: target/release/granlog of this
checkout). With GRANLOG_REQUIRE_PYTHON_PKG=1 (CI) a missing piece (the
binary, ovito, pyarrow) fails the suite instead of skipping its tests.
"""

import importlib
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REQUIRE = os.environ.get("GRANLOG_REQUIRE_PYTHON_PKG") == "1"

# Fast contacts (t_c = 1e-4 s) and short runs: seconds of CPU each.
FAST = ["--set", "contact.contact_time_s=1e-4"]


def need(module: str):
    """Imports `module`, or skips (fails under GRANLOG_REQUIRE_PYTHON_PKG=1)."""
    if REQUIRE:
        return importlib.import_module(module)
    return pytest.importorskip(module)


@pytest.fixture(scope="session")
def granlog_bin() -> str:
    b = os.environ.get("GRANLOG_BIN", str(ROOT / "target" / "release" / "granlog"))
    if not Path(b).exists():
        if REQUIRE:
            pytest.fail(f"no granlog binary at {b} (cargo build --release, or set GRANLOG_BIN)")
        pytest.skip(f"no granlog binary at {b}")
    return b


def run(bin_: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([bin_, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"granlog {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def cli_json(bin_: str, *args: str):
    return json.loads(run(bin_, *args).stdout)


@pytest.fixture(scope="session")
def logs(tmp_path_factory, granlog_bin):
    d = tmp_path_factory.mktemp("logs")
    small = d / "small.mcap"
    run(granlog_bin, "run", "--preset", "small-cell", "--duration", "0.4", "--quiet", "--output", str(small),
        *FAST, "--set", "sampling.snapshot_interval_s=0.1")
    long = d / "long.mcap"
    run(granlog_bin, "run", "--preset", "long-cell", "--duration", "0.3", "--quiet", "--output", str(long), *FAST,
        "--set", "cell.size_d=[60,6,16.4]", "--set", 'init.placement="slab"', "--set", "sampling.snapshot_interval_s=0.15")
    return {"dir": d, "small": small, "long": long}


@pytest.fixture(scope="session")
def killed(tmp_path_factory, granlog_bin):
    """A run killed with SIGKILL after some chunks were flushed (as tests/kill_recover.rs makes them)."""
    d = tmp_path_factory.mktemp("killed")
    out = d / "killed.mcap"
    p = subprocess.Popen([granlog_bin, "run", "--preset", "small-cell", "--duration", "30", "--quiet", "--output", str(out),
                          *FAST, "--set", "sampling.flush_interval_s=0.05", "--set", "sampling.window_s=0.002"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    # Wait until a few chunks (beyond the header and config) are on disk.
    while time.time() < deadline and (not out.exists() or out.stat().st_size < 60_000):
        time.sleep(0.05)
    time.sleep(0.3)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert out.exists(), "the killed run left no log"
    return out
