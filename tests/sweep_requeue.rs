//! Sweep tasks under Slurm's faults, as .ci/steps/61-slurm-cluster.sh
//! meets them on a real cluster: a task requeued after its node died
//! continues from its predecessor's checkpoint although that one's
//! temporary file is still fresh (and on another host), and a task that
//! fails past a checkpoint (a full disk) is reported as failed with its
//! cause, then continued by the next attempt.

mod common;
use common::sweeps::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CKPT_ENV: (&str, &str) = ("GRANLOG_CHECKPOINT_EVERY_S", "0.1");

/// 0.5 s of a dilute small cell, checkpointed every 0.1 s of simulated time.
fn spec(dir: &Path) -> PathBuf {
    let text = "preset = \"small-cell\"\nset = [\"contact.contact_time_s=1e-4\", \"run.duration_s=0.5\", \
                \"sampling.flush_interval_s=0.05\", \"sampling.snapshot_interval_s=0.1\"]\n[axes]\nvolume_fraction = [0.05]\n";
    let p = dir.join("requeue.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn assert_same_messages(a: &Path, b: &Path) {
    let (ma, mb) = (log_messages(a), log_messages(b));
    assert_eq!(ma.len(), mb.len(), "message counts");
    for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
        assert!(x == y, "message {i} ({} at {} ns) differs", x.0, x.1);
    }
}

/// Sweep directories `ref` (an uninterrupted run of task 0) and `run`,
/// with the output path and checkpoint of task 0 in `run`.
fn setup(d: &Path) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let s = spec(d);
    let (a, b) = (d.join("ref"), d.join("run"));
    plan(&s, &a, &[]);
    plan(&s, &b, &[]);
    ok(granlog_env(&["sweep", "task", a.to_str().unwrap(), "--index", "0", "--quiet"], &[CKPT_ENV]));
    let out = manifest(&b)["tasks"][0]["output"].as_str().unwrap().to_string();
    let name = Path::new(&out).file_name().unwrap().to_string_lossy().into_owned();
    let ckpt = b.join("runs").join(format!(".{name}.ckpt"));
    (a.join(&out), b.clone(), b.join(&out), ckpt)
}

fn task_command(dir: &Path, job: &str) -> Command {
    let mut c = Command::new(bin());
    c.args(["sweep", "task", dir.to_str().unwrap(), "--index", "0", "--quiet"])
        .env(CKPT_ENV.0, CKPT_ENV.1)
        .env("SLURM_JOB_ID", job)
        .env_remove("SLURM_RESTART_COUNT")
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

fn status_of_task0(dir: &Path) -> serde_json::Value {
    let o = Command::new(bin()).args(["sweep", "status", dir.to_str().unwrap(), "--json"]).env_remove("SLURM_JOB_ID").output().unwrap();
    let st: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    st["per_task"][0].clone()
}

fn steps_ran(stdout: &str) -> u64 {
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    r["summary"]["steps"].as_u64().unwrap()
}

#[test]
fn a_requeued_slurm_task_continues_from_the_checkpoint_its_killed_predecessor_left() {
    let d = tempfile::tempdir().unwrap();
    let (reference, b, output, ckpt) = setup(d.path());
    // Slurm job 4242 runs task 0 and its node dies after a checkpoint.
    let mut child = task_command(&b, "4242").spawn().unwrap();
    let start = Instant::now();
    while !ckpt.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the task ended before its first checkpoint");
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint within 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let tmps = tmp_files(&b);
    assert_eq!(tmps.len(), 1, "{tmps:?}");
    assert!(tmps[0].contains(".slurm4242-"), "{tmps:?}");
    // From a login node the fresh file of a job elsewhere looks live.
    assert_eq!(status_of_task0(&b)["state"], "running");
    // Slurm requeues job 4242 (same id, SLURM_RESTART_COUNT=1), often on
    // another node, long before the dead file is STALE_AFTER old.
    let o = granlog_env(
        &["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet", "--json"],
        &[CKPT_ENV, ("SLURM_JOB_ID", "4242"), ("SLURM_RESTART_COUNT", "1")],
    );
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    let total = manifest(&b)["tasks"][0]["steps"].as_u64().unwrap();
    let ran = steps_ran(&stdout);
    assert!(ran < total, "ran {ran} of {total} steps: the requeued task started over instead of continuing");
    assert!(tmp_files(&b).is_empty() && !ckpt.exists(), "{:?}", tmp_files(&b));
    assert_same_messages(&reference, &output);
}

#[test]
fn a_task_failing_past_a_checkpoint_is_reported_failed_and_the_next_attempt_continues() {
    let d = tempfile::tempdir().unwrap();
    let (reference, b, output, ckpt) = setup(d.path());
    // The log may not grow past 120 kB (writes fail with EFBIG, as on a
    // full disk), well after the first checkpoints; checkpoints are smaller.
    let o = Command::new("bash")
        .args(["-c", "trap '' XFSZ; ulimit -f 120; exec \"$0\" \"$@\"", bin()])
        .args(["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet"])
        .env(CKPT_ENV.0, CKPT_ENV.1)
        .env("SLURM_JOB_ID", "5001")
        .env_remove("SLURM_RESTART_COUNT")
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert!(!o.status.success(), "the task did not fail: {err}");
    assert!(err.contains("File too large"), "{err}");
    assert!(ckpt.exists() && tmp_files(&b).len() == 1, "the checkpoint and its log stay: {:?}", tmp_files(&b));
    // status names the task failed with the cause, at once and from anywhere.
    let t = status_of_task0(&b);
    assert_eq!(t["state"], "failed", "{t}");
    let reason = t["reason"].as_str().unwrap();
    assert!(reason.contains("File too large") && reason.contains("Slurm job 5001"), "{reason}");
    // A resubmission (another job) continues from the checkpoint.
    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet", "--json"], &[CKPT_ENV, ("SLURM_JOB_ID", "5002")]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("running from the start"), "{err}");
    let total = manifest(&b)["tasks"][0]["steps"].as_u64().unwrap();
    assert!(steps_ran(&stdout) < total, "the next attempt started over");
    assert_eq!(status_of_task0(&b)["state"], "complete");
    assert!(!b.join("logs").join(format!(".{}.failed", output.file_name().unwrap().to_string_lossy())).exists(), "the failure record outlived the success");
    assert_same_messages(&reference, &output);
}

#[test]
fn a_bad_checkpoint_interval_is_a_named_error() {
    let d = tempfile::tempdir().unwrap();
    let s = spec(d.path());
    let b = d.path().join("run");
    plan(&s, &b, &[]);
    let o = granlog_env(&["sweep", "task", b.to_str().unwrap(), "--index", "0", "--quiet"], &[("GRANLOG_CHECKPOINT_EVERY_S", "-1")]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("GRANLOG_CHECKPOINT_EVERY_S") && err.contains("-1"), "{err}");
    let t = status_of_task0(&b);
    assert_eq!(t["state"], "failed", "{t}");
}
