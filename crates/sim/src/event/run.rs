//! The event engine's run loop: events up to each observation time, then
//! the soft engine's observer and recorder on the synchronised state, so
//! both engines write the same topics with the same meaning.
//!
//! The clock is the observation grid (`config::resolve`'s `event_times`):
//! "step" k is the observation at k × dt_s, and every cadence (windows,
//! snapshots, /wall, /scene) is a whole number of observations.

use super::EventSim;
use crate::checkpoint::Hooks;
use crate::config::{self, RunConfig};
use crate::error::{Error, Result};
use crate::observe::Observer;
use crate::record::viewer::LogLevel;
use crate::record::{Recorder, Sink};
use crate::run::{Progress, RunHooks};
use crate::schema::{CONFIG_ATTACHMENT, RUN_METADATA, v1};
use crate::step::ForceTotals;
use std::collections::BTreeMap;
use std::time::Instant;

/// What `granlog run --json` prints for an event-engine run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EventRunSummary {
    pub engine: &'static str,
    pub n_particles: usize,
    /// Observations made (the event engine's steps).
    pub steps: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// Valid events executed in this run (collisions, plate and wall hits,
    /// cell crossings).
    pub events: u64,
    pub events_per_s: f64,
    pub pair_collisions: u64,
    pub plate_collisions: u64,
    pub wall_collisions: u64,
    /// Sphere-sphere collisions per sphere per simulated second (each
    /// collision counts for both spheres).
    pub collisions_per_particle_per_s: f64,
    /// Collisions the TC model made elastic (`engine.tc_time_s`).
    pub tc_elastic_collisions: u64,
    pub simulated_s_per_wall_s: f64,
    pub bytes_per_particle: f64,
    pub messages: u64,
}

fn wall_message(sim: &EventSim) -> Option<v1::Wall> {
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

/// Runs an event-engine simulation to the end of its duration into `rec`.
pub fn run<S: Sink>(sim: EventSim, rec: Recorder<S>, progress: Progress) -> Result<(EventRunSummary, S)> {
    run_with(sim, rec, progress, None)
}

/// [`run`] with checkpoints (written at window ends when due) and, for a
/// resumed run, the `resumed_from_*` metadata and the recorder's state.
pub fn run_with<S: Sink>(mut sim: EventSim, mut rec: Recorder<S>, progress: Progress, mut hooks: Option<&mut Hooks>) -> Result<(EventRunSummary, S)> {
    let cfg = sim.cfg.clone();
    start_log(&sim, &mut rec, hooks.as_deref_mut())?;
    let mut obs = Observer::for_run(&cfg, sim.state.step);
    let mut messages = 0u64;
    if sim.state.step == 0 {
        messages += initial_messages(&mut sim, &mut obs, &mut rec)?;
    }
    let started = Instant::now();
    let (start_step, start_counts) = (sim.state.step, sim.counts);
    let progress_every = (cfg.steps_total / 1000).max(1);
    let mut failure = None;
    let mut window_wall = Instant::now();
    while sim.state.step < cfg.steps_total {
        let step = sim.state.step + 1;
        sim.advance_to_step(step);
        obs.after_step(&ForceTotals::default());
        if !obs.observe_hard(&cfg, &sim.state.particles) {
            failure = Some(Error::Unstable { step, time_s: sim.time_s(), message: "non-finite positions or velocities".into() });
            break;
        }
        if step.is_multiple_of(cfg.steps_per_window) {
            let rate = cfg.steps_per_window as f64 / window_wall.elapsed().as_secs_f64().max(1e-12);
            messages += window_messages(&mut sim, &mut obs, &mut rec, rate)?;
            window_wall = Instant::now();
        }
        messages += snapshots(&sim, &mut rec, step)?;
        if let Some(h) = hooks.as_deref_mut().filter(|_| step.is_multiple_of(cfg.steps_per_window)) {
            if h.event_checkpoint_due(&sim) {
                // The log holds everything up to the checkpoint before it exists.
                rec.flush()?;
            }
            h.event_window_end(&sim, rec.state());
        }
        rec.poll_flush()?;
        if step.is_multiple_of(progress_every) {
            progress(step, cfg.steps_total, sim.time_s());
        }
    }
    let wall_s = started.elapsed().as_secs_f64();
    let c = sim.counts;
    let (events, pairs) = (c.events - start_counts.events, c.pair_collisions - start_counts.pair_collisions);
    let simulated = (sim.state.step - start_step) as f64 * cfg.dt_s;
    let summary = EventRunSummary {
        engine: "event",
        n_particles: cfg.n_particles,
        steps: sim.state.step - start_step,
        sim_time_s: sim.time_s(),
        wall_time_s: wall_s,
        events,
        events_per_s: events as f64 / wall_s.max(1e-12),
        pair_collisions: pairs,
        plate_collisions: c.plate_collisions - start_counts.plate_collisions,
        wall_collisions: c.wall_collisions - start_counts.wall_collisions,
        collisions_per_particle_per_s: 2.0 * pairs as f64 / (cfg.n_particles as f64 * simulated.max(1e-300)),
        tc_elastic_collisions: c.tc_elastic,
        simulated_s_per_wall_s: simulated / wall_s.max(1e-12),
        bytes_per_particle: sim.bytes_per_particle(),
        messages,
    };
    finish_log(sim, rec, summary, failure)
}

/// The `run` metadata and the config attachment, durable before any event.
fn start_log<S: Sink>(sim: &EventSim, rec: &mut Recorder<S>, mut hooks: Option<&mut Hooks>) -> Result<()> {
    let cfg = &sim.cfg;
    let mut meta: BTreeMap<String, String> = cfg.metadata();
    meta.insert("kernels".into(), "event engine (no contact search)".into());
    let origin = rec.time_origin_ns();
    if origin > 0 {
        let start = std::time::UNIX_EPOCH + std::time::Duration::from_nanos(origin);
        meta.insert(crate::schema::reader::START_TIME_NS.into(), origin.to_string());
        meta.insert("start_time".into(), humantime::format_rfc3339_nanos(start).to_string());
    }
    if let Some(h) = hooks.as_deref_mut() {
        h.run_metadata(&mut meta);
    }
    rec.metadata(RUN_METADATA, &meta)?;
    let toml = config::to_toml(cfg)?;
    rec.attachment(CONFIG_ATTACHMENT, "application/toml", toml.as_bytes())?;
    rec.start_viewer(cfg, sim.state.step, sim.time_s(), sim.plate.z_m, &sim.state.particles)?;
    if let Some(s) = hooks.and_then(|h| h.recorder_state()) {
        rec.restore(s);
    }
    rec.flush()
}

fn initial_messages<S: Sink>(sim: &mut EventSim, obs: &mut Observer, rec: &mut Recorder<S>) -> Result<u64> {
    let cfg = sim.cfg.clone();
    obs.observe_hard(&cfg, &sim.state.particles);
    let w = obs.finish_window_at(&cfg, &sim.state, 0.0, 0.0);
    rec.stats(&with_counts(v1::Stats { end_wall_low_pa: 0.0, end_wall_high_pa: 0.0, ..w.stats }, sim))?;
    let mut n = 1;
    if rec.wants_particles() {
        rec.particles(0, 0.0, &sim.state.particles)?;
        n += 1;
    }
    if let (true, Some(w)) = (rec.wants_wall(), wall_message(sim)) {
        rec.wall(&w)?;
        n += 1;
    }
    Ok(n)
}

fn with_counts(mut s: v1::Stats, sim: &EventSim) -> v1::Stats {
    s.events = Some(sim.counts.events);
    s.pair_collisions = Some(sim.counts.pair_collisions);
    s.tc_elastic_collisions = Some(sim.counts.tc_elastic);
    s
}

fn window_messages<S: Sink>(sim: &mut EventSim, obs: &mut Observer, rec: &mut Recorder<S>, rate: f64) -> Result<u64> {
    obs.set_collisional(sim.take_window());
    let w = obs.finish_window_at(&sim.cfg, &sim.state, sim.time_s(), rate);
    rec.pressure(&w.pressure)?;
    rec.density(&w.density)?;
    let mut n = 3;
    if let Some(i) = &w.interface {
        rec.interface(i)?;
        n += 1;
    }
    rec.stats(&with_counts(w.stats, sim))?;
    Ok(n)
}

fn snapshots<S: Sink>(sim: &EventSim, rec: &mut Recorder<S>, step: u64) -> Result<u64> {
    let (cfg, t) = (&sim.cfg, sim.time_s());
    let mut n = 0;
    if cfg.snapshot_every_steps > 0 && step.is_multiple_of(cfg.snapshot_every_steps) && rec.wants_particles() {
        rec.particles(step, t, &sim.state.particles)?;
        n += 1;
    }
    if rec.wants_scene(step) {
        rec.scene(t, &sim.state.particles)?;
    }
    if cfg.wall_every_steps > 0 && step.is_multiple_of(cfg.wall_every_steps) {
        if let Some(w) = wall_message(sim) {
            rec.wall(&w)?;
            n += 1;
        }
    }
    Ok(n)
}

fn finish_log<S: Sink>(sim: EventSim, mut rec: Recorder<S>, mut summary: EventRunSummary, failure: Option<Error>) -> Result<(EventRunSummary, S)> {
    let t = sim.time_s();
    let mut meta = BTreeMap::new();
    meta.insert("status".to_string(), if failure.is_some() { "unstable" } else { "complete" }.to_string());
    meta.insert("steps".into(), sim.state.step.to_string());
    meta.insert("sim_time_s".into(), format!("{t}"));
    meta.insert("engine".into(), "event".into());
    meta.insert("events".into(), sim.counts.events.to_string());
    meta.insert("pair_collisions".into(), sim.counts.pair_collisions.to_string());
    meta.insert("tc_elastic_collisions".into(), sim.counts.tc_elastic.to_string());
    meta.insert("collisions_per_particle_per_s".into(), format!("{}", summary.collisions_per_particle_per_s));
    meta.insert("events_per_s".into(), format!("{}", summary.events_per_s));
    if let Some(e) = &failure {
        meta.insert("error".into(), e.to_string());
    }
    let (level, verb) = if failure.is_some() { (LogLevel::Error, "stopped") } else { (LogLevel::Info, "complete") };
    let text = format!("run {verb} at t = {t:.6} s, {} events", sim.counts.events);
    if failure.is_none() {
        rec.final_viewer_frame(t, sim.plate.z_m, &sim.state.particles)?;
    }
    rec.log(t, level, failure.as_ref().map_or(text.clone(), |e| format!("{text}: {e}")))?;
    summary.messages += rec.viewer_messages();
    rec.metadata("run_end", &meta)?;
    let sink = rec.finish()?;
    match failure {
        Some(e) => Err(e),
        None => Ok((summary, sink)),
    }
}

/// Convenience for tests: run `cfg` with the event engine into `sink`.
pub fn run_config<S: Sink>(cfg: RunConfig, sink: S) -> Result<(EventRunSummary, S)> {
    let flush = std::time::Duration::from_secs_f64(cfg.flush_interval_s);
    let channels = crate::run::default_channels(&cfg);
    let sim = EventSim::new(cfg)?;
    let rec = Recorder::new(sink, channels, flush)?;
    run(sim, rec, &mut |_, _, _| {})
}
