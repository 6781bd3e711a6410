//! One sweep task, idempotent and requeue-safe: the run is written to a
//! temporary file of its own (`runs/.NAME.TAG.tmp`, TAG = Slurm job id or
//! host-pid), renamed onto the output only when finished. A rerun finds a
//! complete output and does nothing; a requeued or duplicated task never
//! writes into another one's file, and rename is atomic.
//!
//! This module keeps the books (file names, checkpoints, failure notes, the
//! `sweep task --json` report); the host's [`TaskRunner`] runs the task.

use crate::check::{self, State};
use crate::error::{Error, Result};
use crate::manifest::Sweep;
use crate::{Progress, TaskConfig, TaskJob, TaskRunner};
use granlog_analysis::replay::{LogReader, LogRecord};
use granlog_schema::error::with_causes;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A temporary file untouched for this long belongs to a dead run (a live
/// run closes an MCAP chunk at least every `sampling.flush_interval_s`).
pub const STALE_AFTER: Duration = Duration::from_secs(300);

#[derive(Debug)]
pub enum Outcome<S> {
    /// The output was already complete; nothing ran.
    AlreadyComplete,
    /// The runner ran it, with what it reported.
    Ran(Box<S>),
}

/// The result line of `sweep task --json`, which `sweep run`'s pool reads
/// back from each task process.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct TaskReport<S = ()> {
    pub index: usize,
    /// Relative to the sweep directory; None when the task could not be read.
    #[serde(default)]
    pub output: Option<String>,
    pub outcome: ReportedOutcome,
    /// The process's exit code, as without `--json`.
    #[serde(default)]
    pub exit_code: i32,
    #[serde(default)]
    pub error: Option<String>,
    /// Only written: the pool needs no more than the outcome.
    #[serde(default, skip_deserializing)]
    pub summary: Option<S>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReportedOutcome {
    Ran,
    AlreadyComplete,
    Unstable,
    Failed,
}

/// A progress line of `sweep task --progress-json`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct TaskProgress {
    pub progress_steps: u64,
    pub total_steps: u64,
    pub sim_time_s: f64,
}

/// `slurmJOB[rRESTARTS]-PID` inside a Slurm job (the restart count tells a
/// requeued job's files from its predecessor's), else `HOST-PID`.
pub fn tag() -> String {
    match check::SlurmIncarnation::current() {
        Some(inc) => format!("{}-{}", inc.tag(), std::process::id()),
        None => format!("{}-{}", check::host_tag(), std::process::id()),
    }
}

pub fn tmp_path(output: &Path) -> PathBuf {
    let (dir, prefix) = check::tmp_prefix(output);
    dir.join(format!("{prefix}{}.tmp", tag()))
}

/// The restart file of a task's run: `runs/.NAME.ckpt` (not a `.tmp`, so
/// no cleanup of dead temporary files removes it).
pub fn checkpoint_path(output: &Path) -> PathBuf {
    let (dir, prefix) = check::tmp_prefix(output);
    dir.join(format!("{prefix}ckpt"))
}

/// Simulated time between a task's checkpoints: runs shorter than this
/// are cheap to redo and write none.
pub const CHECKPOINT_EVERY_S: f64 = 1.0;

/// Overrides [`CHECKPOINT_EVERY_S`] (seconds of simulated time) for the
/// tasks of one `sweep task`/`sweep run`: a site that preempts often wants
/// them denser, CI wants them in a run of a fraction of a second. An
/// environment variable, so that it reaches array tasks through
/// `sbatch --export=ALL` without a replan.
pub const CHECKPOINT_ENV: &str = "GRANLOG_CHECKPOINT_EVERY_S";

/// The simulated time between a task's checkpoints: [`CHECKPOINT_ENV`] or
/// [`CHECKPOINT_EVERY_S`].
pub fn checkpoint_every_s() -> Result<f64> {
    match std::env::var(CHECKPOINT_ENV) {
        Err(_) => Ok(CHECKPOINT_EVERY_S),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
            _ => Err(Error::setting(CHECKPOINT_ENV, format!("'{v}' is not a number of seconds > 0"))),
        },
    }
}

/// Where a task records why its last attempt failed: beside the Slurm
/// outputs in `logs/`, not in `runs/`, which is what tends to be full or
/// read-only when a task fails.
pub(crate) fn failure_path(sweep: &Sweep, output: &Path) -> PathBuf {
    let name = output.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    sweep.dir.join("logs").join(format!(".{name}.failed"))
}

/// What `logs/.NAME.failed` holds (read by `sweep status`).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct FailureNote {
    pub error: String,
    pub host: String,
    #[serde(default)]
    pub slurm_job_id: Option<String>,
    pub unix_time_s: u64,
}

fn record_failure(sweep: &Sweep, output: &Path, e: &dyn std::error::Error) {
    let note = FailureNote {
        error: with_causes(e),
        host: std::fs::read_to_string("/proc/sys/kernel/hostname").map_or_else(|_| check::host_tag(), |h| h.trim().to_string()),
        slurm_job_id: std::env::var("SLURM_JOB_ID").ok().filter(|s| !s.is_empty()),
        unix_time_s: std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()),
    };
    let path = failure_path(sweep, output);
    let text = serde_json::to_string_pretty(&note).unwrap_or_default();
    let written = path.parent().map_or(Ok(()), std::fs::create_dir_all).and_then(|_| std::fs::write(&path, text));
    if let Err(w) = written {
        eprintln!("granlog: warning: could not record the failure in {}: {w}", path.display());
    }
}

/// Removes temporary files of `output` whose writer is gone, unless a
/// checkpoint of the task exists: then they hold the messages before it
/// (the partial log, and the segments of earlier continuations).
pub fn remove_dead_tmps(output: &Path) {
    if checkpoint_path(output).exists() {
        return;
    }
    for (p, age) in check::tmp_files(output) {
        if !check::tmp_is_live(&p, age, STALE_AFTER) {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// The whole log up to a checkpoint's time for the log `log` that the
/// checkpoint names: the log itself, or, when it is a continuation's
/// segment, that segment joined onto the whole log of the run it
/// continued (recursively). Returns the path to read (a joined file is
/// written beside the output, named in `made` for removal).
pub fn whole_partial(output: &Path, log: &Path, made: &mut Vec<PathBuf>) -> Result<PathBuf> {
    // The reader stores metadata as it meets it: read up to the `run`
    // record (granlog writes it before the first message).
    let mut reader = LogReader::open(log)?;
    while let Some(r) = reader.next_record()? {
        if matches!(r, LogRecord::Metadata { name, .. } if name == granlog_schema::RUN_METADATA) {
            break;
        }
    }
    let run = reader.metadata.get(granlog_schema::RUN_METADATA);
    let from = run.and_then(|m| Some((m.get("resumed_from_log")?.clone(), m.get("resumed_at_time_s")?.parse::<f64>().ok()?)));
    drop(reader);
    let Some((prev, t_s)) = from else { return Ok(log.to_path_buf()) };
    let prev_whole = whole_partial(output, Path::new(&prev), made)?;
    let (dir, prefix) = check::tmp_prefix(output);
    let joined = dir.join(format!("{prefix}{}-{}.joined", tag(), made.len()));
    made.push(joined.clone());
    crate::resume::join(&prev_whole, log, log_time_ns(t_s), &joined, false)?;
    Ok(joined)
}

/// Back-dates the temporary file of a writer that gave up (it is kept as
/// the log before a checkpoint), so that `sweep status` and the next
/// attempt, on any host and at once, take it for dead instead of live for
/// [`STALE_AFTER`]; the next attempt then continues from the checkpoint.
/// Changing a time stamp needs no space, so this works on a full disk.
pub fn mark_dead(tmp: &Path) {
    let _ = std::fs::File::options().write(true).open(tmp).and_then(|f| f.set_modified(std::time::UNIX_EPOCH));
}

pub fn remove_all(files: &[PathBuf]) {
    for f in files {
        let _ = std::fs::remove_file(f);
    }
}

/// The log time of a simulated time, as the recorder stamps messages (ns,
/// rounded): granlog-sim's `record::log_time_ns`, which this crate cannot
/// name; a checkpoint's time must map onto the very stamps of its log.
pub fn log_time_ns(time_s: f64) -> u64 {
    (time_s * 1e9).round().max(0.0) as u64
}

/// Runs task `index` through `runner` unless its output is complete (or
/// `force`). A failure other than an unstable run is recorded for `sweep
/// status` ([`failure_path`]); the next attempt clears the record.
pub fn run_task<R: TaskRunner>(
    sweep: &Sweep,
    config: &dyn TaskConfig,
    runner: &mut R,
    index: usize,
    force: bool,
    progress: Progress<'_>,
) -> Result<Outcome<R::Summary>> {
    let task = sweep.task(index)?;
    let output = sweep.output_path(task);
    let expected = sweep.task_table(config, task)?;
    if !force && check::inspect(&output, Some(&expected), None).state == State::Complete {
        return Ok(Outcome::AlreadyComplete);
    }
    let _ = std::fs::remove_file(failure_path(sweep, &output));
    let job = TaskJob { index, config: &expected, output: &output, checkpoint: checkpoint_path(&output), force };
    match runner.run(&job, progress) {
        Ok(s) => Ok(Outcome::Ran(Box::new(s))),
        Err(e) => {
            if !runner.is_unstable(&e) {
                record_failure(sweep, &output, &e);
            }
            Err(Error::Run(Box::new(e)))
        }
    }
}
