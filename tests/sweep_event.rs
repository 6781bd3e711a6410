//! An event-engine sweep task runs through `granlog sweep task` like a soft
//! one; killed after a checkpoint, it continues from it and its log holds
//! the same messages as a task that was never stopped.

mod common;
use common::sweeps::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const EVERY: (&str, &str) = ("GRANLOG_CHECKPOINT_EVERY_S", "0.5");

fn spec(dir: &Path) -> std::path::PathBuf {
    let text = "preset = \"small-cell\"\nset = [\"engine.kind=event\", \"run.duration_s=3\", \"sampling.flush_interval_s=0.05\", \
                \"sampling.snapshot_interval_s=0.25\"]\n[axes]\nvolume_fraction = [0.08]\n";
    let p = dir.join("event.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_killed_event_task_continues_from_its_checkpoint_with_the_same_messages() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let s = spec(d.path());
    plan(&s, &a, &[]);
    plan(&s, &b, &[]);
    ok(granlog_env(&["sweep", "task", a.to_str().unwrap(), "--index", "0", "--quiet"], &[EVERY]));
    let out = manifest(&b)["tasks"][0]["output"].as_str().unwrap().to_string();
    let output = b.join(&out);
    let name = output.file_name().unwrap().to_string_lossy().into_owned();
    let ckpt = output.with_file_name(format!(".{name}.ckpt"));
    let mut child = Command::new(bin())
        .args(["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet"])
        .env_remove("SLURM_JOB_ID")
        .env(EVERY.0, EVERY.1)
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !ckpt.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the task ended before its checkpoint");
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint within 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!output.exists() && ckpt.exists(), "the task finished before the kill");

    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet", "--json"], &[("SLURM_JOB_ID", ""), EVERY]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let total = manifest(&b)["tasks"][0]["steps"].as_u64().unwrap();
    let ran = report["summary"]["steps"].as_u64().unwrap();
    eprintln!("continuation ran {ran} of {total} observations");
    assert!(ran < total, "ran {ran} of {total}: not continued from the checkpoint");
    assert!(!ckpt.exists() && tmp_files(&b).is_empty());
    let (ma, mb) = (log_messages(&a.join(&out)), log_messages(&output));
    assert_eq!(ma.len(), mb.len());
    for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
        assert_eq!((&x.0, x.1), (&y.0, y.1), "message {i}");
        assert!(x.2 == y.2, "message {i} ({} at {} ns) differs", x.0, x.1);
    }
}
