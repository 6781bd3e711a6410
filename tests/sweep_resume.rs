//! A sweep task killed after a checkpoint continues from it when run again,
//! and its log holds the same messages as a task that was never stopped.

mod common;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use common::sweeps::*;

/// 1.6 s of a dilute small cell (t_c = 7e-5 s): one checkpoint at 1 s.
fn spec(dir: &Path) -> std::path::PathBuf {
    spec_with(dir, 1.6, 0.05)
}

/// `duration_s` of the same cell, its chunks closed by the clock every
/// `flush_s` of wall time (checkpoints every 1 s of simulated time).
fn spec_with(dir: &Path, duration_s: f64, flush_s: f64) -> std::path::PathBuf {
    let text = format!(
        "preset = \"small-cell\"\nset = [\"contact.contact_time_s=7e-5\", \"run.duration_s={duration_s}\", \
         \"sampling.flush_interval_s={flush_s}\", \"sampling.snapshot_interval_s=0.25\"]\n[axes]\nvolume_fraction = [0.01]\n"
    );
    let p = dir.join(format!("resume-{duration_s}-{flush_s}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn kill_after_checkpoint(dir: &Path, ckpt: &Path, checkpoints: usize) {
    let mut child = Command::new(bin())
        .args(["sweep", "task", dir.to_str().unwrap(), "--index", "0", "--quiet"])
        .env_remove("SLURM_JOB_ID")
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut seen = 0;
    let mut last = None;
    while seen < checkpoints {
        let m = std::fs::metadata(ckpt).and_then(|m| m.modified()).ok();
        if m.is_some() && m != last {
            seen += 1;
            last = m;
        }
        assert!(child.try_wait().unwrap().is_none(), "the task ended before its checkpoint");
        assert!(start.elapsed() < Duration::from_secs(300), "no checkpoint within 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Let it run on past the checkpoint, so the partial log has messages after it.
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn a_killed_task_continues_from_its_checkpoint_with_the_same_messages() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let s = spec(d.path());
    plan(&s, &a, &[]);
    plan(&s, &b, &[]);
    // Reference: never stopped.
    ok(granlog_env(&["sweep", "task", a.to_str().unwrap(), "--index", "0", "--quiet"], &[]));
    let out = manifest(&b)["tasks"][0]["output"].as_str().unwrap().to_string();
    let output = b.join(&out);
    let name = output.file_name().unwrap().to_string_lossy().into_owned();
    let ckpt = output.with_file_name(format!(".{name}.ckpt"));
    kill_after_checkpoint(&b, &ckpt, 1);
    assert!(!output.exists() && ckpt.exists());
    assert_eq!(tmp_files(&b).len(), 1, "the partial log is kept beside the checkpoint");
    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet", "--json"], &[("SLURM_JOB_ID", "")]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    // Only the steps after the checkpoint ran again.
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let total = manifest(&b)["tasks"][0]["steps"].as_u64().unwrap();
    let ran = report["summary"]["steps"].as_u64().unwrap();
    assert!(ran < total * 2 / 3, "ran {ran} of {total} steps: not continued from the checkpoint at 1 s of 1.6 s");
    assert!(!ckpt.exists(), "the checkpoint is removed once the task is complete");
    assert!(tmp_files(&b).is_empty(), "{:?}", tmp_files(&b));
    let (ma, mb) = (log_messages(&a.join(&out)), log_messages(&output));
    assert_eq!(ma.len(), mb.len());
    for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
        assert_eq!((&x.0, x.1), (&y.0, y.1), "message {i}");
        assert!(x.2 == y.2, "message {i} ({} at {} ns) differs", x.0, x.1);
    }
    // Status counts it complete; its config is the task's.
    let st = ok(granlog(&["sweep", "status", b.to_str().unwrap(), "--json"]));
    let st: serde_json::Value = serde_json::from_str(&st).unwrap();
    assert_eq!(st["complete"], 1, "{st}");
}

/// The task's output and checkpoint paths in sweep directory `dir`.
fn output_and_checkpoint(dir: &Path) -> (String, std::path::PathBuf, std::path::PathBuf) {
    let out = manifest(dir)["tasks"][0]["output"].as_str().unwrap().to_string();
    let output = dir.join(&out);
    let name = output.file_name().unwrap().to_string_lossy().into_owned();
    let ckpt = output.with_file_name(format!(".{name}.ckpt"));
    (out, output, ckpt)
}

fn same_messages(a: &Path, b: &Path) {
    let (ma, mb) = (log_messages(a), log_messages(b));
    assert_eq!(ma.len(), mb.len());
    assert_eq!(mb.first().map(|m| m.1), Some(0), "the joined log starts at t = 0");
    for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
        assert_eq!((&x.0, x.1), (&y.0, y.1), "message {i}");
        assert!(x.2 == y.2, "message {i} ({} at {} ns) differs", x.0, x.1);
    }
}

/// With a flush interval longer than the run, only the checkpoints close
/// chunks: a task killed right after its checkpoint still has a log that
/// reaches it, and continues (before, the continuation ran to the end and
/// then failed its join, at every retry).
#[test]
fn a_checkpoint_names_a_log_that_reaches_it_whatever_the_flush_interval() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let s = spec_with(d.path(), 1.6, 600.0);
    plan(&s, &a, &[]);
    plan(&s, &b, &[]);
    ok(granlog_env(&["sweep", "task", a.to_str().unwrap(), "--index", "0", "--quiet"], &[]));
    let (out, output, ckpt) = output_and_checkpoint(&b);
    kill_after_checkpoint(&b, &ckpt, 1);
    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet"], &[("SLURM_JOB_ID", "")]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    same_messages(&a.join(&out), &output);
}

/// Killed after its first checkpoint, then its continuation killed after
/// the second: the third run joins all three pieces, from t = 0.
#[test]
fn a_task_stopped_twice_joins_every_piece_from_the_start() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let s = spec_with(d.path(), 2.6, 0.05);
    plan(&s, &a, &[]);
    plan(&s, &b, &[]);
    ok(granlog_env(&["sweep", "task", a.to_str().unwrap(), "--index", "0", "--quiet"], &[]));
    let (out, output, ckpt) = output_and_checkpoint(&b);
    kill_after_checkpoint(&b, &ckpt, 1);
    // The continuation rewrites the checkpoint at 2 s: the first change it makes.
    kill_after_checkpoint(&b, &ckpt, 2);
    assert_eq!(tmp_files(&b).len(), 2, "both pieces are kept beside the checkpoint: {:?}", tmp_files(&b));
    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet"], &[("SLURM_JOB_ID", "")]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    same_messages(&a.join(&out), &output);
    assert!(tmp_files(&b).is_empty(), "{:?}", tmp_files(&b));
}
