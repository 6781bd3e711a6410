//! A log must be readable by the stock Python `mcap` + `mcap-protobuf-support`
//! packages, with no granlog code. .ci/run installs them in .venv and sets
//! GRANLOG_PYTHON and GRANLOG_REQUIRE_PYTHON=1, so in CI this never skips.

mod common;
use std::process::Command;

fn python() -> Option<String> {
    if let Ok(p) = std::env::var("GRANLOG_PYTHON") {
        return Some(p);
    }
    let venv = concat!(env!("CARGO_MANIFEST_DIR"), "/.venv/bin/python");
    std::path::Path::new(venv).exists().then(|| venv.to_string())
}

#[test]
fn stock_python_mcap_decodes_every_message() {
    let Some(py) = python() else {
        assert!(std::env::var("GRANLOG_REQUIRE_PYTHON").is_err(), "GRANLOG_REQUIRE_PYTHON set but no Python found");
        eprintln!("SKIPPED: no GRANLOG_PYTHON and no .venv (run bash .ci/python-venv.sh)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.mcap");
    let out = Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.05", "--quiet", "--json", "--output"])
        .arg(&log)
        .args(["--set", "contact.contact_time_s=1e-4", "--set", "sampling.snapshot_interval_s=0.01"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info = Command::new(common::bin()).args(["info", "--json"]).arg(&log).output().unwrap();
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/read_log.py");
    let out = Command::new(&py).arg(script).arg(&log).output().unwrap();
    assert!(out.status.success(), "python failed: {}", String::from_utf8_lossy(&out.stderr));
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for t in info["topics"].as_array().unwrap() {
        let topic = t["topic"].as_str().unwrap();
        assert_eq!(got["counts"][topic], t["messages"], "{topic}: Python and granlog disagree");
    }
    assert_eq!(got["metadata"]["run"]["preset"], "small-cell");
    assert_eq!(got["attachments"][0], "config.toml");
    assert!(got["last"]["p_pa"].as_f64().unwrap() > 0.0);
}
