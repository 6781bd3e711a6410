//! One sweep task, idempotent and requeue-safe: the run is written to a
//! temporary file of its own (`runs/.NAME.TAG.tmp`, TAG = Slurm job id or
//! host-pid), renamed onto the output only when finished. A rerun finds a
//! complete output and does nothing; a requeued or duplicated task never
//! writes into another one's file, and rename is atomic.

use super::check::{self, State};
use super::manifest::{Sweep, Task};
use crate::config;
use crate::error::{Error, Result};
use crate::record::{McapSink, Recorder};
use crate::run::{self, Progress, RunSummary};
use crate::step::Simulation;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A temporary file untouched for this long belongs to a dead run (a live
/// run closes an MCAP chunk at least every `sampling.flush_interval_s`).
pub const STALE_AFTER: Duration = Duration::from_secs(300);

#[derive(Debug)]
pub enum Outcome {
    /// The output was already complete; nothing ran.
    AlreadyComplete,
    Ran(Box<RunSummary>),
}

/// The result line of `sweep task --json`, which `sweep run`'s pool reads
/// back from each task process.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct TaskReport {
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
    pub summary: Option<RunSummary>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReportedOutcome {
    Ran,
    AlreadyComplete,
    Unstable,
    Failed,
}

impl TaskReport {
    pub fn new(index: usize, output: Option<String>, result: &Result<Outcome>) -> TaskReport {
        let (outcome, summary, error) = match result {
            Ok(Outcome::AlreadyComplete) => (ReportedOutcome::AlreadyComplete, None, None),
            Ok(Outcome::Ran(s)) => (ReportedOutcome::Ran, Some(RunSummary::clone(s)), None),
            Err(e @ Error::Unstable { .. }) => (ReportedOutcome::Unstable, None, Some(crate::error::with_causes(e))),
            Err(e) => (ReportedOutcome::Failed, None, Some(crate::error::with_causes(e))),
        };
        let exit_code = result.as_ref().err().map_or(0, Error::exit_code);
        TaskReport { index, output, outcome, exit_code, error, summary }
    }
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
fn tag() -> String {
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

fn checkpoint_every_s() -> Result<f64> {
    match std::env::var(CHECKPOINT_ENV) {
        Err(_) => Ok(CHECKPOINT_EVERY_S),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
            _ => Err(Error::config(CHECKPOINT_ENV, format!("'{v}' is not a number of seconds > 0"))),
        },
    }
}

/// Where a task records why its last attempt failed: beside the Slurm
/// outputs in `logs/`, not in `runs/`, which is what tends to be full or
/// read-only when a task fails.
pub fn failure_path(sweep: &Sweep, output: &Path) -> PathBuf {
    let name = output.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    sweep.dir.join("logs").join(format!(".{name}.failed"))
}

/// What `logs/.NAME.failed` holds (read by `sweep status`).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct FailureNote {
    pub error: String,
    pub host: String,
    #[serde(default)]
    pub slurm_job_id: Option<String>,
    pub unix_time_s: u64,
}

fn record_failure(sweep: &Sweep, output: &Path, e: &Error) {
    let note = FailureNote {
        error: crate::error::with_causes(e),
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
fn remove_dead_tmps(output: &Path) {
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
fn whole_partial(output: &Path, log: &Path, made: &mut Vec<PathBuf>) -> Result<PathBuf> {
    // The reader stores metadata as it meets it: read up to the `run`
    // record (granlog writes it before the first message).
    let mut reader = crate::replay::LogReader::open(log)?;
    while let Some(r) = reader.next_record()? {
        if matches!(r, crate::replay::LogRecord::Metadata { name, .. } if name == crate::schema::RUN_METADATA) {
            break;
        }
    }
    let run = reader.metadata.get(crate::schema::RUN_METADATA);
    let from = run.and_then(|m| Some((m.get("resumed_from_log")?.clone(), m.get("resumed_at_time_s")?.parse::<f64>().ok()?)));
    drop(reader);
    let Some((prev, t_s)) = from else { return Ok(log.to_path_buf()) };
    let prev_whole = whole_partial(output, Path::new(&prev), made)?;
    let (dir, prefix) = check::tmp_prefix(output);
    let joined = dir.join(format!("{prefix}{}-{}.joined", tag(), made.len()));
    made.push(joined.clone());
    super::resume::join(&prev_whole, log, crate::record::log_time_ns(t_s), &joined, false)?;
    Ok(joined)
}

/// Continues a stopped task from its checkpoint, if it left one that fits
/// its config and a readable log before it. None: nothing to continue
/// from (the task starts from zero).
fn try_resume(output: &Path, expected: &toml::Table, progress: Progress) -> Option<Result<Outcome>> {
    let ckpt = checkpoint_path(output);
    if !ckpt.exists() {
        return None;
    }
    let give_up = |why: String| {
        eprintln!("granlog: warning: {}: not continued from {} ({why}); running from the start", output.display(), ckpt.display());
        let _ = std::fs::remove_file(&ckpt);
        None
    };
    let payload = match crate::checkpoint::read(&ckpt) {
        Ok(p) => p,
        Err(e) => return give_up(e.to_string()),
    };
    let partial = PathBuf::from(&payload.log);
    let is_dead_tmp = check::tmp_files(output).iter().any(|(p, age)| *p == partial && !check::tmp_is_live(p, *age, STALE_AFTER));
    if !is_dead_tmp {
        if check::tmp_files(output).iter().any(|(p, _)| *p == partial) {
            // Its writer is alive: another process runs this task.
            return None;
        }
        return give_up(format!("its log {} is gone", partial.display()));
    }
    let same = toml::from_str::<toml::Table>(&payload.config_toml).ok().and_then(|t| {
        // The checkpoint holds the resolved config; compare the raw keys the task sets.
        let raw: crate::config::RawConfig = toml::from_str(&toml::to_string(&t).ok()?).ok()?;
        let table = toml::Table::try_from(&raw).ok()?;
        Some(check::config_difference(expected, &table).is_none())
    });
    if same != Some(true) {
        return give_up("its config differs from the task's".into());
    }
    let resumed = match Resumed::load(&ckpt, payload.event.is_some()) {
        Ok(r) => r,
        Err(e) => return give_up(e.to_string()),
    };
    // The whole log before the checkpoint, joined across earlier
    // continuations, must reach it; else the continuation would run to the
    // end only to fail its join (and again at every retry).
    let t0_ns = crate::record::log_time_ns(resumed.time_s());
    let mut made = Vec::new();
    let whole = whole_partial(output, &partial, &mut made)
        .and_then(|w| super::resume::last_log_time_ns(&w).map(|last| (w, last)));
    match whole {
        Ok((w, last)) if last >= t0_ns => Some(continue_run(output, &ckpt, &w, &made, resumed, t0_ns, progress)),
        Ok((_, last)) => {
            remove_all(&made);
            give_up(format!("its log ends at {:.6} s, before the checkpoint at {:.6} s", last as f64 * 1e-9, t0_ns as f64 * 1e-9))
        }
        Err(e) => {
            remove_all(&made);
            give_up(e.to_string())
        }
    }
}

/// Back-dates the temporary file of a writer that gave up (it is kept as
/// the log before a checkpoint), so that `sweep status` and the next
/// attempt, on any host and at once, take it for dead instead of live for
/// [`STALE_AFTER`]; the next attempt then continues from the checkpoint.
/// Changing a time stamp needs no space, so this works on a full disk.
fn mark_dead(tmp: &Path) {
    let _ = std::fs::File::options().write(true).open(tmp).and_then(|f| f.set_modified(std::time::UNIX_EPOCH));
}

fn remove_all(files: &[PathBuf]) {
    for f in files {
        let _ = std::fs::remove_file(f);
    }
}

/// Runs the continuation from the checkpoint and joins it onto `whole`, the
/// log up to the checkpoint (`made`: joined files to remove afterwards), at
/// `t0_ns`, the log time of the checkpoint's simulation.
fn continue_run(output: &Path, ckpt: &Path, whole: &Path, made: &[PathBuf], resumed: Resumed, t0_ns: u64, progress: Progress) -> Result<Outcome> {
    let every_s = checkpoint_every_s()?;
    let cfg = resumed.cfg().clone();
    let segment = tmp_path(output);
    let sink = McapSink::create(&segment, true)?;
    let rec = Recorder::new(sink, run::default_channels(&cfg), Duration::from_secs_f64(cfg.flush_interval_s))?;
    let mut hooks = crate::checkpoint::Hooks::new(&cfg, &segment, Some(every_s), Some(ckpt.to_path_buf()), true)?;
    hooks.in_metadata = false;
    let (sim, mut hooks) = resumed.into_engine(hooks);
    let result = sim.run(rec, progress, &mut hooks);
    // An unstable continuation keeps its log, as a fresh run does; its
    // error is returned once the log is joined.
    let outcome = match result {
        Ok((s, _)) => Ok(Outcome::Ran(Box::new(s))),
        Err(e @ Error::Unstable { .. }) => Err(e),
        Err(e) => {
            mark_dead(&segment);
            return Err(e);
        }
    };
    let joined = tmp_path(output).with_extension("joining");
    let res = super::resume::join(whole, &segment, t0_ns, &joined, true);
    remove_all(made);
    if res.is_err() {
        let _ = std::fs::remove_file(&joined);
    }
    res?;
    std::fs::rename(&joined, output).map_err(|e| Error::io(output, e))?;
    let _ = std::fs::remove_file(ckpt);
    let _ = std::fs::remove_file(&segment);
    remove_dead_tmps(output);
    outcome
}

/// The task's raw config as a TOML table (what its log must record).
pub fn expected_table(sweep: &Sweep, task: &Task) -> Result<toml::Table> {
    let raw = sweep.task_config(task)?;
    toml::Table::try_from(&raw).map_err(|e| Error::config("config", e.to_string()))
}

/// Runs task `index` unless its output is complete (or `force`). A failure
/// other than an unstable run is recorded for `sweep status`
/// ([`failure_path`]); the next attempt clears the record.
pub fn run_task(sweep: &Sweep, index: usize, force: bool, progress: Progress) -> Result<Outcome> {
    let task = sweep.task(index)?;
    let output = sweep.output_path(task);
    let raw = sweep.task_config(task)?;
    let expected = toml::Table::try_from(&raw).map_err(|e| Error::config("config", e.to_string()))?;
    if !force && check::inspect(&output, Some(&expected), None).state == State::Complete {
        return Ok(Outcome::AlreadyComplete);
    }
    let _ = std::fs::remove_file(failure_path(sweep, &output));
    let result = attempt(&output, raw, &expected, force, progress);
    if let Err(e) = &result
        && !matches!(e, Error::Unstable { .. })
    {
        record_failure(sweep, &output, e);
    }
    result
}

fn attempt(output: &Path, raw: crate::config::RawConfig, expected: &toml::Table, force: bool, progress: Progress) -> Result<Outcome> {
    let every_s = checkpoint_every_s()?;
    let cfg = config::resolve(raw)?;
    if let Some(parent) = output.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    if !force {
        if let Some(outcome) = try_resume(output, expected, &mut *progress) {
            return outcome;
        }
    }
    remove_dead_tmps(output);
    let tmp = tmp_path(output);
    let sim = Engine::new(cfg.clone())?;
    let sink = McapSink::create(&tmp, true)?;
    let rec = Recorder::new(sink, run::default_channels(&cfg), Duration::from_secs_f64(cfg.flush_interval_s))?;
    let ckpt = checkpoint_path(output);
    let every = (cfg.raw.run.duration_s > every_s).then_some(every_s);
    let mut hooks = crate::checkpoint::Hooks::new(&cfg, &tmp, every, every.map(|_| ckpt.clone()), true)?;
    hooks.in_metadata = false;
    match sim.run(rec, progress, &mut hooks) {
        Ok((summary, _)) => {
            std::fs::rename(&tmp, output).map_err(|e| Error::io(output, e))?;
            let _ = std::fs::remove_file(&ckpt);
            // A requeued run's predecessor (killed by Slurm) left its file behind.
            remove_dead_tmps(output);
            Ok(Outcome::Ran(Box::new(summary)))
        }
        // The log is finished up to the failure: keep it as the output so
        // status reports the task as unstable instead of rerunning it forever.
        Err(e @ Error::Unstable { .. }) => {
            std::fs::rename(&tmp, output).map_err(|e| Error::io(output, e))?;
            Err(e)
        }
        // Any other failure (a full disk, say): a checkpoint and the log
        // before it are what the next run continues from, so both stay.
        Err(e) => {
            if ckpt.exists() {
                mark_dead(&tmp);
            } else {
                let _ = std::fs::remove_file(&tmp);
            }
            Err(e)
        }
    }
}

/// A task's simulation, soft or event-driven (`engine.kind`): both write
/// the same log, checkpoints and continuations.
enum Engine {
    Soft(Box<Simulation>),
    Event(Box<crate::event::EventSim>),
}

impl Engine {
    fn new(cfg: config::RunConfig) -> Result<Self> {
        Ok(match cfg.engine {
            config::EngineKind::Event => Engine::Event(Box::new(crate::event::EventSim::new(cfg)?)),
            _ => Engine::Soft(Box::new(Simulation::new(cfg)?)),
        })
    }

    fn run(self, rec: Recorder<McapSink>, progress: Progress, hooks: &mut crate::checkpoint::Hooks) -> Result<(RunSummary, McapSink)> {
        match self {
            Engine::Soft(sim) => run::run_with(*sim, rec, progress, hooks),
            Engine::Event(sim) => {
                let (s, sink) = crate::event::run::run_with(*sim, rec, progress, Some(hooks))?;
                Ok((event_summary(&s), sink))
            }
        }
    }
}

/// A checkpoint of either engine, restored.
enum Resumed {
    Soft(Box<crate::checkpoint::Resumed>),
    Event(Box<crate::checkpoint::ResumedEvent>),
}

impl Resumed {
    fn load(ckpt: &Path, event: bool) -> Result<Self> {
        Ok(if event {
            Resumed::Event(Box::new(crate::checkpoint::resume_event(ckpt, &[])?))
        } else {
            Resumed::Soft(Box::new(crate::checkpoint::resume(ckpt, &[])?))
        })
    }
    fn time_s(&self) -> f64 {
        match self {
            Resumed::Soft(r) => r.sim.time_s(),
            Resumed::Event(r) => r.sim.time_s(),
        }
    }
    fn cfg(&self) -> &config::RunConfig {
        match self {
            Resumed::Soft(r) => &r.sim.cfg,
            Resumed::Event(r) => &r.sim.cfg,
        }
    }
    fn into_engine(self, hooks: crate::checkpoint::Hooks) -> (Engine, crate::checkpoint::Hooks) {
        match self {
            Resumed::Soft(r) => {
                let h = hooks.resumed_from(&r);
                (Engine::Soft(Box::new(r.sim)), h)
            }
            Resumed::Event(r) => {
                let h = hooks.resumed_from_event(&r);
                (Engine::Event(Box::new(r.sim)), h)
            }
        }
    }
}

/// An event run's summary in the soft run's shape (what `sweep task`
/// reports): observations count as steps, no contacts or kernels.
fn event_summary(s: &crate::event::run::EventRunSummary) -> RunSummary {
    let none = || "none (event engine)".to_string();
    RunSummary {
        n_particles: s.n_particles,
        steps: s.steps,
        sim_time_s: s.sim_time_s,
        wall_time_s: s.wall_time_s,
        particle_steps_per_s: (s.n_particles as f64 * s.steps as f64) / s.wall_time_s.max(1e-12),
        neighbour_rebuilds: 0,
        messages: s.messages,
        contact_steps_past_0p1_d: 0,
        contact_steps_past_0p2_d: 0,
        max_overlap_d: 0.0,
        timings: Default::default(),
        kernels: crate::step::kernels::Kernels {
            contact_search: none(),
            chosen_by: none(),
            streaming: none(),
            trial: Vec::new(),
            trial_entries: 0,
            step_trial: Vec::new(),
            step_trial_steps: 0,
        },
    }
}
