//! The run loop: step, observe on schedule, emit window means and snapshots,
//! stop cleanly on instability. The recorder is behind a `Sink`, so tests can
//! run this into memory.

use crate::config::{self, Boundary, RunConfig};
use crate::error::{Error, Result};
use crate::observe::Observer;
use crate::record::viewer::LogLevel;
use crate::record::{Channels, Recorder, RecorderState, Sink};
use crate::schema::{CONFIG_ATTACHMENT, RUN_METADATA, v1};
use crate::step::{PhaseTimings, Simulation};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// Progress callback: (steps done, steps total, simulated time s).
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64, f64);

#[derive(Debug, Clone, serde::Serialize)]
pub struct RunSummary {
    pub n_particles: usize,
    pub steps: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub particle_steps_per_s: f64,
    pub neighbour_rebuilds: u64,
    pub messages: u64,
    /// Contact-steps with an overlap past 0.1 d and past 0.2 d over the run
    /// (each contact counted once per step it spends that deep).
    pub contact_steps_past_0p1_d: u64,
    pub contact_steps_past_0p2_d: u64,
    /// Largest overlap of the run, in d.
    pub max_overlap_d: f64,
    pub timings: PhaseTimings,
    /// The kernels the run used, and how they were chosen.
    pub kernels: crate::step::kernels::Kernels,
}

/// How much a run records (`granlog run --record`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordLevel {
    /// Every channel (snapshots, wall, profiles, interface, stats).
    Default,
    /// /stats only, observed 8 times per window instead of every
    /// `observe_every_steps`: for long production runs where only the
    /// energy budget and temperatures are wanted.
    Minimal,
}

impl RecordLevel {
    pub const NAMES: [&'static str; 2] = ["default", "minimal"];

    pub fn name(self) -> &'static str {
        match self {
            RecordLevel::Default => "default",
            RecordLevel::Minimal => "minimal",
        }
    }
}

impl std::str::FromStr for RecordLevel {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "default" => Ok(RecordLevel::Default),
            "minimal" => Ok(RecordLevel::Minimal),
            _ => Err(format!("'{s}' is not default or minimal")),
        }
    }
}

pub fn channels_for(cfg: &RunConfig, level: RecordLevel) -> Channels {
    match level {
        RecordLevel::Default => default_channels(cfg),
        RecordLevel::Minimal => Channels { particles: false, wall: false, profiles: false, interface: false, viewer: false },
    }
}

pub fn default_channels(cfg: &RunConfig) -> Channels {
    Channels {
        particles: cfg.snapshot_every_steps > 0,
        wall: cfg.wall_every_steps > 0,
        profiles: true,
        interface: cfg.boundaries[0] == Boundary::Walls,
        viewer: true,
    }
}

fn wall_message(sim: &Simulation) -> Option<v1::Wall> {
    let drive = sim.cfg.drive?;
    let t = sim.time_s();
    Some(v1::Wall {
        time_s: t,
        phase_rad: drive.phase(t),
        plate_z_m: sim.plate.z_m,
        plate_velocity_m_per_s: sim.plate.v_m_per_s,
        bottom_z_m: sim.plate.z_m,
        top_z_m: sim.plate.top_z_m(sim.cfg.box_m[2]),
    })
}

/// Optional extensions of the run loop (checkpoints, resumed runs).
pub trait RunHooks {
    /// Adds keys to the `run` metadata record.
    fn run_metadata(&mut self, _meta: &mut BTreeMap<String, String>) {}
    /// Recorder state to restore before the first step (a resumed run).
    fn recorder_state(&mut self) -> Option<RecorderState> {
        None
    }
    /// Whether `window_end` at this step will write a checkpoint: the run
    /// then closes the log's open chunk first, so that a checkpoint never
    /// names a log whose durable part ends before it.
    fn checkpoint_due(&self, _sim: &Simulation) -> bool {
        false
    }
    /// Called at each window end, after every message of that step is
    /// recorded, when the observer's accumulators are empty.
    fn window_end(&mut self, _sim: &Simulation, _rec: RecorderState) {}
}

/// No extensions.
pub struct NoHooks;
impl RunHooks for NoHooks {}

/// Runs `sim` to the end of its configured duration, recording into `rec`.
/// On instability the log is finished up to that point and the error returned
/// after `finish`.
pub fn run<S: Sink>(sim: Simulation, rec: Recorder<S>, progress: Progress) -> Result<(RunSummary, S)> {
    run_with(sim, rec, progress, &mut NoHooks)
}

/// [`run`] with hooks.
pub fn run_with<S: Sink>(
    mut sim: Simulation,
    mut rec: Recorder<S>,
    progress: Progress,
    hooks: &mut dyn RunHooks,
) -> Result<(RunSummary, S)> {
    let cfg = sim.cfg.clone();
    let mut meta: BTreeMap<String, String> = cfg.metadata();
    // Which kernels ran: a fact of the host, not of the physics (every
    // kernel gives the same bits).
    meta.insert("kernels".into(), sim.kernels().summary());
    // Where the run was made (build commit, host CPU and L2): provenance, not physics.
    meta.extend(crate::provenance::keys());
    let origin = rec.time_origin_ns();
    if origin > 0 {
        let start = std::time::UNIX_EPOCH + Duration::from_nanos(origin);
        meta.insert(crate::schema::reader::START_TIME_NS.into(), origin.to_string());
        meta.insert("start_time".into(), humantime::format_rfc3339_nanos(start).to_string());
    }
    hooks.run_metadata(&mut meta);
    rec.metadata(RUN_METADATA, &meta)?;
    let toml = config::to_toml(&cfg)?;
    rec.attachment(CONFIG_ATTACHMENT, "application/toml", toml.as_bytes())?;
    rec.start_viewer(&cfg, sim.state.step, sim.time_s(), sim.plate.z_m, &sim.state.particles)?;
    if let Some(s) = hooks.recorder_state() {
        rec.restore(s);
    }
    // Metadata and config are durable before the first step: a run killed
    // at once still leaves a log that says what it was.
    rec.flush()?;

    // The observations test only what a step can make non-finite from a
    // finite state (`observe`), so a state handed in must be finite.
    let mut failure: Option<Error> = None;
    if !sim.state.particles.is_finite() {
        failure = Some(Error::Unstable { step: sim.state.step, time_s: sim.time_s(), message: "non-finite positions or velocities at the start".into() });
    }
    let mut obs = Observer::new(&sim);
    let mut messages = 0u64;
    let started = Instant::now();
    let start_step = sim.state.step;
    if start_step == 0 && failure.is_none() {
        rec.stats(&obs.initial_stats(&sim))?;
        messages += 1;
        if rec.wants_particles() {
            rec.particles(0, 0.0, &sim.state.particles)?;
            messages += 1;
        }
        if let (true, Some(w)) = (rec.wants_wall(), wall_message(&sim)) {
            rec.wall(&w)?;
            messages += 1;
        }
    }
    let end_step = cfg.steps_total;
    let observe_every = if rec.wants_profiles() {
        cfg.observe_every_steps
    } else {
        (cfg.steps_per_window / 8).max(cfg.observe_every_steps)
    };
    let mut window_wall = Instant::now();
    let mut window_first_step = sim.state.step;
    let abort_overlap_m = cfg.abort_overlap_m;
    let mut deep = [0u64; 2];
    let mut max_overlap_d = 0.0f64;
    let progress_every = (end_step / 1000).max(1);
    // Steps after which something reads the particles or writes a message;
    // the steps between two of them run as one batch, in which each force
    // pass also begins the next step (`Simulation::advance_with`).
    let event_after = |step: u64, rec: &Recorder<S>| {
        step == end_step
            || step.is_multiple_of(observe_every)
            || step.is_multiple_of(cfg.steps_per_window)
            || (cfg.snapshot_every_steps > 0 && step.is_multiple_of(cfg.snapshot_every_steps) && rec.wants_particles())
            || rec.wants_scene(step)
            || (cfg.wall_every_steps > 0 && step.is_multiple_of(cfg.wall_every_steps))
    };
    while failure.is_none() && sim.state.step < end_step {
        let from = sim.state.step;
        let mut batch = 1;
        while !event_after(from + batch, &rec) {
            batch += 1;
        }
        let mut overlap: Option<(u64, f64, f64)> = None;
        let obs_in_batch = &mut obs;
        sim.advance_with(batch, |step| {
            obs_in_batch.after_step(step.totals);
            if step.totals.max_overlap_m > abort_overlap_m {
                overlap = Some((step.step, step.time_s, step.totals.max_overlap_m));
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        let step = sim.state.step;
        let t = sim.time_s();
        if let Some((step, time_s, max_overlap_m)) = overlap {
            failure = Some(Error::Unstable {
                step,
                time_s,
                message: format!(
                    "overlap {:.3e} d exceeds {} d (integration.abort_overlap_d); use a longer contact_time_s or more steps_per_contact",
                    max_overlap_m / cfg.diameter_m,
                    cfg.abort_overlap_d()
                ),
            });
            break;
        }
        let window_end = step.is_multiple_of(cfg.steps_per_window);
        let t_obs = Instant::now();
        if step.is_multiple_of(observe_every) || window_end {
            if !obs.observe(&sim) {
                failure = Some(Error::Unstable { step, time_s: t, message: "non-finite positions or velocities".into() });
                break;
            }
        }
        let t_rec = Instant::now();
        sim.timings.observe += t_rec - t_obs;
        if window_end {
            let wall_s = window_wall.elapsed().as_secs_f64();
            let rate = (step - window_first_step) as f64 / wall_s.max(1e-12);
            let w = obs.finish_window(&sim, rate);
            rec.pressure(&w.pressure)?;
            rec.density(&w.density)?;
            if let Some(i) = &w.interface {
                rec.interface(i)?;
                messages += 1;
            }
            rec.stats(&w.stats)?;
            deep[0] += w.stats.contact_steps_past_0p1_d;
            deep[1] += w.stats.contact_steps_past_0p2_d;
            max_overlap_d = max_overlap_d.max(w.stats.max_overlap_fraction);
            messages += 3;
            window_wall = Instant::now();
            window_first_step = step;
        }
        if cfg.snapshot_every_steps > 0 && step.is_multiple_of(cfg.snapshot_every_steps) && rec.wants_particles() {
            rec.particles(step, t, &sim.state.particles)?;
            messages += 1;
        }
        if rec.wants_scene(step) {
            rec.scene(t, &sim.state.particles)?;
        }
        if cfg.wall_every_steps > 0 && step.is_multiple_of(cfg.wall_every_steps) {
            if let Some(w) = wall_message(&sim) {
                rec.wall(&w)?;
                messages += 1;
            }
        }
        if window_end {
            if hooks.checkpoint_due(&sim) {
                rec.flush()?;
            }
            hooks.window_end(&sim, rec.state());
        }
        // The clock is read every 64 steps: cheap for tiny systems, and a
        // fraction of the flush interval for big ones.
        if step / 64 != from / 64 {
            rec.poll_flush()?;
        }
        sim.timings.record += t_rec.elapsed();
        if step / progress_every != from / progress_every {
            progress(step, end_step, t);
        }
    }
    let wall = started.elapsed();
    let steps = sim.state.step - start_step;
    let mut summary = RunSummary {
        n_particles: cfg.n_particles,
        steps,
        sim_time_s: sim.time_s(),
        wall_time_s: wall.as_secs_f64(),
        particle_steps_per_s: (steps as f64 * cfg.n_particles as f64) / wall.as_secs_f64().max(1e-12),
        neighbour_rebuilds: sim.state.neighbour_rebuilds,
        messages,
        contact_steps_past_0p1_d: deep[0],
        contact_steps_past_0p2_d: deep[1],
        max_overlap_d,
        timings: sim.timings,
        kernels: sim.kernels().clone(),
    };
    meta.clear();
    meta.insert("status".into(), if failure.is_some() { "unstable" } else { "complete" }.into());
    meta.insert("steps".into(), sim.state.step.to_string());
    meta.insert("sim_time_s".into(), format!("{}", sim.time_s()));
    // With the whole-step trial's result, which the `run` record could
    // not hold yet.
    meta.insert("kernels".into(), sim.kernels().summary());
    if let Some(e) = &failure {
        meta.insert("error".into(), e.to_string());
    }
    let (level, verb) = if failure.is_some() { (LogLevel::Error, "stopped") } else { (LogLevel::Info, "complete") };
    let text = format!("run {verb} at t = {:.6} s, step {}", sim.time_s(), sim.state.step);
    if failure.is_none() {
        rec.final_viewer_frame(sim.time_s(), sim.plate.z_m, &sim.state.particles)?;
    }
    rec.log(sim.time_s(), level, failure.as_ref().map_or(text.clone(), |e| format!("{text}: {e}")))?;
    summary.messages += rec.viewer_messages();
    rec.metadata("run_end", &meta)?;
    let sink = rec.finish()?;
    match failure {
        Some(e) => Err(e),
        None => Ok((summary, sink)),
    }
}

/// Convenience for tests and examples: resolve, run into a sink, no progress.
pub fn run_config<S: Sink>(cfg: RunConfig, sink: S) -> Result<(RunSummary, S)> {
    let flush = Duration::from_secs_f64(cfg.flush_interval_s);
    let channels = default_channels(&cfg);
    let sim = Simulation::new(cfg)?;
    let rec = Recorder::new(sink, channels, flush)?;
    run(sim, rec, &mut |_, _, _| {})
}
