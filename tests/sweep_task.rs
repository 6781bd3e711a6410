//! `sweep task`: runs the manifest's config into a temporary file renamed on
//! success; a rerun of a complete output does nothing; broken outputs and
//! stale temporary files of a killed run are replaced; unstable runs keep
//! their finished log and exit 3.

mod common;
use std::time::{Duration, SystemTime};
use common::sweeps::*;

#[test]
fn task_runs_the_manifest_config_once() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "t", "volume_fraction = [0.01, 0.02]\nseeds = [5]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let out = ok(granlog(&["sweep", "task", d, "--index", "1", "--quiet"]));
    assert!(out.contains("wrote runs/00001-t.mcap") || out.contains("wrote runs/00001-main.mcap"), "{out}");
    let m = manifest(&dir);
    let log = dir.join(m["tasks"][1]["output"].as_str().unwrap());
    assert!(log.is_file());
    assert!(tmp_files(&dir).is_empty(), "temporary file left: {:?}", tmp_files(&dir));
    assert!(!dir.join(m["tasks"][0]["output"].as_str().unwrap()).exists(), "only task 1 ran");

    // The same run made directly with `granlog run` gives the same pressure
    // (runs are deterministic for a config and seed).
    let direct = tmp.path().join("direct.mcap");
    ok(granlog(&[
        "run", "--preset", "small-cell", "--set", "contact.contact_time_s=1e-4", "--set", "run.duration_s=0.034",
        "--set", "sampling.snapshot_interval_s=0.017", "--set", "particles.volume_fraction=0.02", "--seed", "5",
        "--output", direct.to_str().unwrap(), "--quiet",
    ]));
    assert_eq!(mean_pressure(&log), mean_pressure(&direct));

    // Rerun: nothing happens, the file is untouched (and --json says so).
    let r: serde_json::Value = serde_json::from_str(&ok(granlog(&["sweep", "task", d, "--index", "1", "--quiet", "--json"]))).unwrap();
    assert_eq!(r["outcome"], "already_complete", "{r}");
    assert_eq!(r["index"], 1);
    assert!(r["summary"].is_null() && r["error"].is_null(), "{r}");
    let before = std::fs::metadata(&log).unwrap().modified().unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let out = ok(granlog(&["sweep", "task", d, "--index", "1", "--quiet"]));
    assert!(out.contains("is complete; nothing to do"), "{out}");
    assert_eq!(std::fs::metadata(&log).unwrap().modified().unwrap(), before);
    assert_eq!(std::fs::read(&log).unwrap(), bytes);

    // --force reruns into an identical-physics log.
    let r: serde_json::Value = serde_json::from_str(&ok(granlog(&["sweep", "task", d, "--index", "1", "--quiet", "--force", "--json"]))).unwrap();
    assert_eq!(r["outcome"], "ran", "{r}");
    assert_eq!(r["summary"]["steps"], m["tasks"][1]["steps"], "{r}");
    assert_eq!(mean_pressure(&log), mean_pressure(&direct));
}

#[test]
fn broken_outputs_and_stale_temporaries_are_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "b", "volume_fraction = [0.01, 0.02]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let m = manifest(&dir);
    let out0 = dir.join(m["tasks"][0]["output"].as_str().unwrap());
    // A truncated output (a run killed after its rename is impossible, but a
    // copy or a full disk can leave one) is rerun.
    ok(granlog(&["sweep", "task", d, "--index", "0", "--quiet"]));
    let p_full = mean_pressure(&out0);
    let full = std::fs::read(&out0).unwrap();
    std::fs::write(&out0, &full[..full.len() / 2]).unwrap();
    let out = ok(granlog(&["sweep", "task", d, "--index", "0", "--quiet"]));
    assert!(out.contains("wrote"), "{out}");
    // The same run again (bytes differ only in wall-clock rates in /stats).
    assert_eq!(mean_pressure(&out0), p_full);

    // A temporary file of a killed run, last written 10 minutes ago.
    let out1 = dir.join(m["tasks"][1]["output"].as_str().unwrap());
    let name = out1.file_name().unwrap().to_string_lossy().into_owned();
    let stale = dir.join("runs").join(format!(".{name}.slurm99-1.tmp"));
    let f = std::fs::File::create(&stale).unwrap();
    f.set_modified(SystemTime::now() - Duration::from_secs(600)).unwrap();
    drop(f);
    ok(granlog(&["sweep", "task", d, "--index", "1", "--quiet"]));
    assert!(out1.is_file());
    assert!(!stale.exists(), "stale temporary file not cleaned");
    assert!(tmp_files(&dir).is_empty());
}

#[test]
fn unstable_run_keeps_its_log_and_exits_3() {
    let tmp = tempfile::tempdir().unwrap();
    // 100 m/s starts overlap by ~v t_c / pi = 3 mm >> 0.2 d: unstable at once.
    let spec = tiny_spec(tmp.path(), "u", "\"init.velocity_std_m_per_s\" = [100.0]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let o = granlog(&["sweep", "task", d, "--index", "0", "--quiet"]);
    assert_eq!(o.status.code(), Some(3), "{:?}", text(&o));
    let log = dir.join(manifest(&dir)["tasks"][0]["output"].as_str().unwrap());
    assert!(log.is_file(), "the unstable log is kept as the output");
    assert!(tmp_files(&dir).is_empty());
    let o = granlog(&["sweep", "status", d, "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let st: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(st["unstable"], serde_json::json!([0]));
    // --json says so too, with the same exit code.
    let o = granlog(&["sweep", "task", d, "--index", "0", "--quiet", "--json", "--force"]);
    assert_eq!(o.status.code(), Some(3), "{:?}", text(&o));
    let r: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(r["outcome"], "unstable", "{r}");
    assert!(r["error"].as_str().unwrap().contains("numerical instability"), "{r}");
    assert_eq!(st["array"], "", "rerunning an unstable task gives the same result: not listed");
    // The local pool does not rerun it either, and says so.
    let o = granlog(&["sweep", "run", d, "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).0.contains("unstable (not rerun) 1"), "{:?}", text(&o));
    // collect says why the sweep is incomplete without an empty rerun list.
    let o = granlog(&["sweep", "collect", d, "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{:?}", text(&o));
    let err = text(&o).1;
    assert!(err.contains("1 of 1 tasks not complete (none to run again"), "{err}");
    assert!(!err.contains("--array=)"), "{err}");
}

#[test]
fn index_out_of_range_is_invalid_input() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "r", "volume_fraction = [0.01]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let o = granlog(&["sweep", "task", dir.to_str().unwrap(), "--index", "7"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("out of range"), "{:?}", text(&o));
}

#[test]
fn a_task_killed_mid_run_leaves_no_output_and_reruns() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = slow_spec(tmp.path(), "k", "volume_fraction = [0.01]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let log = dir.join(manifest(&dir)["tasks"][0]["output"].as_str().unwrap());
    let mut child = std::process::Command::new(bin()).args(["sweep", "task", d, "--index", "0", "--quiet"]).spawn().unwrap();
    // Wait until the run has written its temporary file, then SIGKILL it.
    let t0 = std::time::Instant::now();
    while tmp_files(&dir).is_empty() && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    assert!(child.try_wait().unwrap().is_none(), "the run finished before it could be killed; make it longer");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!log.exists(), "a killed run must not leave a complete-looking output");
    assert_eq!(tmp_files(&dir).len(), 1);
    // Its writer is dead: status says missing (not running) and lists it.
    let o = granlog(&["sweep", "status", d, "--json"]);
    let st: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(st["array"], "0", "{st}");
    // The rerun (a requeue) completes and removes the dead file.
    ok(granlog(&["sweep", "task", d, "--index", "0", "--quiet"]));
    assert!(log.is_file());
    assert!(tmp_files(&dir).is_empty(), "{:?}", tmp_files(&dir));
    ok(granlog(&["sweep", "status", d]));
}
