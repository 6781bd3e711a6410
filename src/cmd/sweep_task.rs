//! `granlog sweep task`'s runner: one task's simulation in this process,
//! soft or event-driven, written as granlog-sweep's books say (a temporary
//! file renamed when done, checkpoints every simulated second, a stopped
//! run continued from its checkpoint and joined onto its partial log).

use granlog::config;
use granlog::error::{Error, Result};
use granlog::record::{McapSink, Recorder};
use granlog::run::{self, Progress, RunSummary};
use granlog::step::Simulation;
use granlog::sweep::task::{STALE_AFTER, checkpoint_every_s, log_time_ns, mark_dead, remove_all, remove_dead_tmps, tmp_path, whole_partial};
use granlog::sweep::{check, resume};
use granlog_sweep::{TaskJob, TaskRunner};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Runs a sweep's task with granlog-sim.
pub struct SimRunner;

impl TaskRunner for SimRunner {
    type Summary = RunSummary;
    type Error = Error;
    fn run(&mut self, job: &TaskJob<'_>, progress: Progress<'_>) -> Result<RunSummary> {
        attempt(job, progress)
    }
    fn is_unstable(&self, e: &Error) -> bool {
        e.is_unstable()
    }
}

/// Continues a stopped task from its checkpoint, if it left one that fits
/// its config and a readable log before it. None: nothing to continue
/// from (the task starts from zero).
fn try_resume(output: &Path, ckpt: &Path, expected: &toml::Table, progress: Progress) -> Option<Result<RunSummary>> {
    let ckpt = ckpt.to_path_buf();
    if !ckpt.exists() {
        return None;
    }
    let give_up = |why: String| {
        eprintln!("granlog: warning: {}: not continued from {} ({why}); running from the start", output.display(), ckpt.display());
        let _ = std::fs::remove_file(&ckpt);
        None
    };
    let payload = match granlog::checkpoint::read(&ckpt) {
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
        let raw: granlog::config::RawConfig = toml::from_str(&toml::to_string(&t).ok()?).ok()?;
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
    let t0_ns = log_time_ns(resumed.time_s());
    let mut made = Vec::new();
    let whole = whole_partial(output, &partial, &mut made)
        .and_then(|w| resume::last_log_time_ns(&w).map(|last| (w, last)))
        .map_err(Error::from);
    match whole {
        Ok((w, last)) if last >= t0_ns => Some(continue_run(output, &ckpt, &w, &made, resumed, t0_ns, progress)),
        Ok((_, last)) => {
            remove_all(&made);
            give_up(format!("its log ends at {:.6} s, before the checkpoint at {:.6} s", last as f64 * 1e-9, t0_ns as f64 * 1e-9))
        }
        // Out of space while joining the log before the checkpoint: that is
        // this attempt's failure, not the checkpoint's, so it and its log
        // stay for the next attempt (giving up would delete hours of run).
        Err(e) if is_out_of_space(&e) => {
            remove_all(&made);
            mark_dead(&partial);
            Some(Err(e))
        }
        Err(e) => {
            remove_all(&made);
            give_up(e.to_string())
        }
    }
}

/// Whether `e` comes from a full disk or quota (ENOSPC, EDQUOT) anywhere in
/// its chain of sources.
fn is_out_of_space(e: &(dyn std::error::Error + 'static)) -> bool {
    let mut cur = Some(e);
    while let Some(x) = cur {
        if let Some(io) = x.downcast_ref::<std::io::Error>()
            && matches!(io.kind(), std::io::ErrorKind::StorageFull | std::io::ErrorKind::QuotaExceeded)
        {
            return true;
        }
        cur = x.source();
    }
    false
}

/// Runs the continuation from the checkpoint and joins it onto `whole`, the
/// log up to the checkpoint (`made`: joined files to remove afterwards), at
/// `t0_ns`, the log time of the checkpoint's simulation.
fn continue_run(output: &Path, ckpt: &Path, whole: &Path, made: &[PathBuf], resumed: Resumed, t0_ns: u64, progress: Progress) -> Result<RunSummary> {
    let every_s = checkpoint_every_s()?;
    let cfg = resumed.cfg().clone();
    let segment = tmp_path(output);
    let sink = McapSink::create(&segment, true)?;
    let rec = Recorder::new(sink, run::default_channels(&cfg), Duration::from_secs_f64(cfg.flush_interval_s))?;
    let mut hooks = granlog::checkpoint::Hooks::new(&cfg, &segment, Some(every_s), Some(ckpt.to_path_buf()), true)?;
    hooks.in_metadata = false;
    let (sim, mut hooks) = resumed.into_engine(hooks);
    let result = sim.run(rec, progress, &mut hooks);
    // An unstable continuation keeps its log, as a fresh run does; its
    // error is returned once the log is joined.
    let outcome = match result {
        Ok((s, _)) => Ok(s),
        Err(e) if e.is_unstable() => Err(e),
        Err(e) => {
            mark_dead(&segment);
            return Err(e);
        }
    };
    let joined = tmp_path(output).with_extension("joining");
    let res = resume::join(whole, &segment, t0_ns, &joined, true);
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

/// Runs the task, or continues it from its checkpoint (unless `force`).
fn attempt(job: &TaskJob<'_>, progress: Progress) -> Result<RunSummary> {
    let (output, expected, ckpt) = (job.output, job.config, &job.checkpoint);
    let every_s = checkpoint_every_s()?;
    let cfg = config::resolve(granlog::sweep::raw_config(expected)?)?;
    if let Some(parent) = output.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    if !job.force {
        if let Some(outcome) = try_resume(output, ckpt, expected, &mut *progress) {
            return outcome;
        }
    }
    remove_dead_tmps(output);
    let tmp = tmp_path(output);
    let sim = Engine::new(cfg.clone())?;
    let sink = McapSink::create(&tmp, true)?;
    let rec = Recorder::new(sink, run::default_channels(&cfg), Duration::from_secs_f64(cfg.flush_interval_s))?;
    let every = (cfg.raw.run.duration_s > every_s).then_some(every_s);
    let mut hooks = granlog::checkpoint::Hooks::new(&cfg, &tmp, every, every.map(|_| ckpt.clone()), true)?;
    hooks.in_metadata = false;
    match sim.run(rec, progress, &mut hooks) {
        Ok((summary, _)) => {
            std::fs::rename(&tmp, output).map_err(|e| Error::io(output, e))?;
            let _ = std::fs::remove_file(ckpt);
            // A requeued run's predecessor (killed by Slurm) left its file behind.
            remove_dead_tmps(output);
            Ok(summary)
        }
        // The log is finished up to the failure: keep it as the output so
        // status reports the task as unstable instead of rerunning it forever.
        Err(e) if e.is_unstable() => {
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
    Event(Box<granlog::event::EventSim>),
}

impl Engine {
    fn new(cfg: config::RunConfig) -> Result<Self> {
        Ok(match cfg.engine {
            config::EngineKind::Event => Engine::Event(Box::new(granlog::event::EventSim::new(cfg)?)),
            _ => Engine::Soft(Box::new(Simulation::new(cfg)?)),
        })
    }

    fn run(self, rec: Recorder<McapSink>, progress: Progress, hooks: &mut granlog::checkpoint::Hooks) -> Result<(RunSummary, McapSink)> {
        match self {
            Engine::Soft(sim) => Ok(run::run_with(*sim, rec, progress, hooks)?),
            Engine::Event(sim) => {
                let (s, sink) = granlog::event::run::run_with(*sim, rec, progress, Some(hooks))?;
                Ok((event_summary(&s), sink))
            }
        }
    }
}

/// A checkpoint of either engine, restored.
enum Resumed {
    Soft(Box<granlog::checkpoint::Resumed>),
    Event(Box<granlog::checkpoint::ResumedEvent>),
}

impl Resumed {
    fn load(ckpt: &Path, event: bool) -> Result<Self> {
        Ok(if event {
            Resumed::Event(Box::new(granlog::checkpoint::resume_event(ckpt, &[])?))
        } else {
            Resumed::Soft(Box::new(granlog::checkpoint::resume(ckpt, &[])?))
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
    fn into_engine(self, hooks: granlog::checkpoint::Hooks) -> (Engine, granlog::checkpoint::Hooks) {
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
fn event_summary(s: &granlog::event::run::EventRunSummary) -> RunSummary {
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
        kernels: granlog::step::kernels::Kernels {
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

#[cfg(test)]
mod tests {
    use super::is_out_of_space;

    #[test]
    fn a_full_disk_is_found_through_the_mcap_and_sweep_errors() {
        // The chain a failed join of the log before a checkpoint has.
        let join = |os: i32| {
            let mcap = granlog_analysis::Error::Mcap { path: "x.joined".into(), source: mcap::McapError::Io(std::io::Error::from_raw_os_error(os)) };
            granlog::error::Error::from(granlog_sweep::Error::from(mcap))
        };
        assert!(is_out_of_space(&join(28)), "{}", join(28));
        assert!(is_out_of_space(&join(122)), "{}", join(122));
        assert!(!is_out_of_space(&join(5)), "{}", join(5));
    }
}
