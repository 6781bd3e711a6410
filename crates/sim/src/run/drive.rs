//! The run loop both engines share: the log's start, a batch of steps up
//! to the schedule's next stop, what is due there (observe, record, snapshot,
//! checkpoint, flush, progress), and the log's end. An [`Engine`] supplies
//! the dynamics and its few messages of its own; the observer, the recorder
//! and the schedule are the same for both.

use super::schedule::{Due, Schedule};
use super::{Progress, RunHooks};
use crate::config::{self, RunConfig};
use crate::error::{Error, Result};
use crate::observe::{Observer, WindowMessages};
use crate::physics::PlateState;
use crate::record::viewer::LogLevel;
use crate::record::{Recorder, Sink};
use crate::schema::meta::{RunEnd, RunMetadata, RunStatus, StartTime};
use crate::schema::{CONFIG_ATTACHMENT, RUN_END_METADATA, RUN_METADATA, v1};
use crate::state::SimState;
use std::time::{Duration, Instant};

/// A simulation the run loop can drive.
pub trait Engine {
    fn cfg(&self) -> &RunConfig;
    /// The state at the last whole step (the event engine: observation).
    fn state(&self) -> &SimState;
    fn plate(&self) -> &PlateState;
    fn time_s(&self) -> f64;
    /// Adds the engine's keys to the `run` record (kernels, provenance).
    fn describe(&self, meta: &mut RunMetadata);
    /// What happens when in this engine's run into `rec`.
    fn schedule<S: Sink>(&self, rec: &Recorder<S>) -> Schedule {
        Schedule::for_run(self.cfg(), rec)
    }
    /// Advances `steps` steps, handing each step's sums to `obs`; stops
    /// early, on a whole step, with the instability it found.
    fn advance(&mut self, steps: u64, obs: &mut Observer) -> Result<(), Error>;
    /// Hands the particles to the observer; false if they are not finite.
    fn observe(&mut self, obs: &mut Observer) -> bool;
    /// /stats at t = 0.
    fn initial_stats(&mut self, obs: &mut Observer) -> v1::Stats;
    /// The window's messages, ending now.
    fn finish_window(&mut self, obs: &mut Observer, steps_per_wall_s: f64) -> WindowMessages;
    /// Time spent observing and recording, for the engine's phase timings.
    fn spent(&mut self, _observe: Duration, _record: Duration) {}
    /// How far the run got, for the log's last line ("step N", "N events").
    fn reached(&self) -> String;
}

/// What the loop counted.
pub struct Tally {
    pub start_step: u64,
    pub wall: Duration,
    /// Contact-steps past 0.1 d and 0.2 d, from the windows' /stats.
    pub deep: [u64; 2],
    pub max_overlap_d: f64,
    pub failure: Option<Error>,
}

/// The `run` record, the config and the viewer's first frame, durable
/// before the first step: a run killed at once still leaves a log that
/// says what it was.
fn start_log<E: Engine, S: Sink>(eng: &E, rec: &mut Recorder<S>, hooks: &mut dyn RunHooks<E>) -> Result<()> {
    let cfg = eng.cfg();
    let mut meta = cfg.metadata();
    eng.describe(&mut meta);
    let origin = rec.time_origin_ns();
    if origin > 0 {
        let start = std::time::UNIX_EPOCH + Duration::from_nanos(origin);
        meta.start = Some(StartTime { start_time: humantime::format_rfc3339_nanos(start).to_string(), start_time_ns: origin });
    }
    hooks.run_metadata(&mut meta.extra);
    rec.metadata(RUN_METADATA, &meta.to_map())?;
    let toml = config::to_toml(cfg)?;
    rec.attachment(CONFIG_ATTACHMENT, "application/toml", toml.as_bytes())?;
    let (state, plate) = (eng.state(), eng.plate());
    rec.start_viewer(cfg, state.step, eng.time_s(), plate.z_m, &state.particles)?;
    if let Some(s) = hooks.recorder_state() {
        rec.restore(s);
    }
    rec.flush()
}

/// /wall now, for a driven cell.
fn wall_message<E: Engine>(eng: &E) -> Option<v1::Wall> {
    let cfg = eng.cfg();
    let drive = cfg.drive?;
    let (t, plate) = (eng.time_s(), eng.plate());
    Some(v1::Wall {
        time_s: t,
        phase_rad: drive.phase(t),
        plate_z_m: plate.z_m,
        plate_velocity_m_per_s: plate.v_m_per_s,
        bottom_z_m: plate.z_m,
        top_z_m: plate.top_z_m(cfg.box_m[2]),
    })
}

/// The messages at t = 0: /stats, and /particles and /wall when recorded.
fn initial_messages<E: Engine, S: Sink>(eng: &mut E, obs: &mut Observer, rec: &mut Recorder<S>) -> Result<()> {
    rec.stats(&eng.initial_stats(obs))?;
    if rec.wants_particles() {
        rec.particles(0, 0.0, &eng.state().particles)?;
    }
    if let (true, Some(w)) = (rec.wants_wall(), wall_message(eng)) {
        rec.wall(&w)?;
    }
    Ok(())
}

/// Writes what `due` asks for after the step just made.
fn record_due<E: Engine, S: Sink>(eng: &E, rec: &mut Recorder<S>, due: Due, window: Option<&WindowMessages>, tally: &mut Tally) -> Result<()> {
    if let Some(w) = window {
        rec.pressure(&w.pressure)?;
        rec.density(&w.density)?;
        if let Some(i) = &w.interface {
            rec.interface(i)?;
        }
        rec.stats(&w.stats)?;
        tally.deep[0] += w.stats.contact_steps_past_0p1_d;
        tally.deep[1] += w.stats.contact_steps_past_0p2_d;
        tally.max_overlap_d = tally.max_overlap_d.max(w.stats.max_overlap_fraction);
    }
    let (step, t, p) = (eng.state().step, eng.time_s(), &eng.state().particles);
    if due.snapshot {
        rec.particles(step, t, p)?;
    }
    if due.scene {
        rec.scene(t, p)?;
    }
    if due.wall {
        if let Some(w) = wall_message(eng) {
            rec.wall(&w)?;
        }
    }
    Ok(())
}

/// Runs `eng` to the end of its schedule into `rec`: the loop of both
/// engines. An instability ends the loop; it is returned in the tally, the
/// log still to be finished by [`finish_log`].
pub fn drive<E: Engine, S: Sink>(eng: &mut E, rec: &mut Recorder<S>, progress: Progress, hooks: &mut dyn RunHooks<E>) -> Result<Tally> {
    start_log(eng, rec, hooks)?;
    let schedule = eng.schedule(rec);
    let start_step = eng.state().step;
    let mut tally = Tally { start_step, wall: Duration::ZERO, deep: [0; 2], max_overlap_d: 0.0, failure: None };
    // The observations test only what a step can make non-finite from a
    // finite state, so a state handed in must be finite.
    if !eng.state().particles.is_finite() {
        let message = "non-finite positions or velocities at the start".into();
        tally.failure = Some(Error::Unstable { step: start_step, time_s: eng.time_s(), message });
    }
    let mut obs = Observer::for_run(eng.cfg(), start_step);
    let started = Instant::now();
    if start_step == 0 && tally.failure.is_none() {
        initial_messages(eng, &mut obs, rec)?;
    }
    let (mut window_wall, mut window_first_step) = (Instant::now(), start_step);
    while tally.failure.is_none() && eng.state().step < schedule.end_step {
        let from = eng.state().step;
        if let Err(e) = eng.advance(schedule.next_stop(from) - from, &mut obs) {
            tally.failure = Some(e);
            break;
        }
        let (step, t) = (eng.state().step, eng.time_s());
        let due = schedule.due(step);
        let t_obs = Instant::now();
        if due.observe && !eng.observe(&mut obs) {
            tally.failure = Some(Error::Unstable { step, time_s: t, message: "non-finite positions or velocities".into() });
            break;
        }
        let t_rec = Instant::now();
        let window = due.window_end.then(|| {
            let rate = (step - window_first_step) as f64 / window_wall.elapsed().as_secs_f64().max(1e-12);
            (window_wall, window_first_step) = (Instant::now(), step);
            eng.finish_window(&mut obs, rate)
        });
        record_due(eng, rec, due, window.as_ref(), &mut tally)?;
        // At a window's end the observer's accumulators are empty: the
        // hooks may write a checkpoint, after the log holds all before it.
        if due.window_end {
            if hooks.checkpoint_due(eng) {
                rec.flush()?;
            }
            hooks.window_end(eng, rec.state());
        }
        if schedule.flush_due(from, step) {
            rec.poll_flush()?;
        }
        eng.spent(t_rec - t_obs, t_rec.elapsed());
        if schedule.progress_due(from, step) {
            progress(step, schedule.end_step, t);
        }
    }
    tally.wall = started.elapsed();
    Ok(tally)
}

/// Writes the `run_end` record (`end` with the engine's keys; status,
/// steps, time and error are set here), the viewer's last frame and the
/// log's last line, and finishes the log. Returns the sink and the messages
/// the run wrote, or the failure that stopped the run once the log holds
/// everything before it.
pub fn finish_log<E: Engine, S: Sink>(eng: &E, mut rec: Recorder<S>, mut end: RunEnd, failure: Option<Error>) -> Result<(S, u64)> {
    let (t, state) = (eng.time_s(), eng.state());
    end.status = if failure.is_some() { RunStatus::Unstable } else { RunStatus::Complete };
    end.steps = Some(state.step);
    end.sim_time_s = Some(t);
    end.error = failure.as_ref().map(Error::to_string);
    let (level, verb) = if failure.is_some() { (LogLevel::Error, "stopped") } else { (LogLevel::Info, "complete") };
    let text = format!("run {verb} at t = {t:.6} s, {}", eng.reached());
    if failure.is_none() {
        rec.final_viewer_frame(t, eng.plate().z_m, &state.particles)?;
    }
    rec.log(t, level, failure.as_ref().map_or(text.clone(), |e| format!("{text}: {e}")))?;
    let messages = rec.messages_written();
    rec.metadata(RUN_END_METADATA, &end.to_map())?;
    let sink = rec.finish()?;
    match failure {
        Some(e) => Err(e),
        None => Ok((sink, messages)),
    }
}

/// An empty `run_end` for the engine to add its keys to.
pub fn run_end() -> RunEnd {
    RunEnd { status: RunStatus::Complete, steps: None, sim_time_s: None, kernels: None, event: None, error: None, extra: Default::default() }
}
