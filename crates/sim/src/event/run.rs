//! The event engine's run loop: events up to each observation time, then
//! the soft engine's observer and recorder on the synchronised state, so
//! both engines write the same topics with the same meaning.
//!
//! The clock is the observation grid (`config::resolve`'s `event_times`):
//! "step" k is the observation at k × dt_s, and every cadence (windows,
//! snapshots, /wall, /scene) is a whole number of observations.

use super::{Counts, EventSim};
use crate::checkpoint::Hooks;
use crate::config::RunConfig;
use crate::error::Result;
use crate::observe::{Observer, WindowMessages};
use crate::physics::PlateState;
use crate::record::{Recorder, Sink};
use crate::run::drive::{self, Engine};
use crate::run::{NoHooks, Progress, RunHooks, Schedule};
use crate::schema::meta::{EventEnd, RunEnd, RunMetadata};
use crate::schema::v1;
use crate::state::SimState;
use crate::step::ForceTotals;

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

/// The event engine's step is an observation: each one is observed, and
/// the recorder's clock read after each (one may cover many events).
impl Engine for EventSim {
    fn cfg(&self) -> &RunConfig {
        &self.cfg
    }
    fn state(&self) -> &SimState {
        &self.state
    }
    fn plate(&self) -> &PlateState {
        &self.plate
    }
    fn time_s(&self) -> f64 {
        EventSim::time_s(self)
    }
    fn describe(&self, meta: &mut RunMetadata) {
        meta.kernels = Some("event engine (no contact search)".into());
    }
    fn schedule<S: Sink>(&self, rec: &Recorder<S>) -> Schedule {
        Schedule { observe_every: 1, flush_every: 1, ..Schedule::for_run(&self.cfg, rec) }
    }
    fn advance(&mut self, steps: u64, obs: &mut Observer) -> Result<()> {
        for _ in 0..steps {
            self.advance_to_step(self.state.step + 1);
            obs.after_step(&ForceTotals::default());
        }
        Ok(())
    }
    fn observe(&mut self, obs: &mut Observer) -> bool {
        obs.observe_hard(&self.cfg, &self.state.particles)
    }
    fn initial_stats(&mut self, obs: &mut Observer) -> v1::Stats {
        obs.observe_hard(&self.cfg, &self.state.particles);
        let w = obs.finish_window_at(&self.cfg, &self.state, 0.0, 0.0);
        with_counts(v1::Stats { end_wall_low_pa: 0.0, end_wall_high_pa: 0.0, ..w.stats }, &self.counts)
    }
    fn finish_window(&mut self, obs: &mut Observer, steps_per_wall_s: f64) -> WindowMessages {
        obs.set_collisional(self.take_window());
        let w = obs.finish_window_at(&self.cfg, &self.state, self.time_s(), steps_per_wall_s);
        WindowMessages { stats: with_counts(w.stats, &self.counts), ..w }
    }
    fn reached(&self) -> String {
        format!("{} events", self.counts.events)
    }
}

/// The event counts since t = 0 in /stats (absent in soft logs).
fn with_counts(mut s: v1::Stats, c: &Counts) -> v1::Stats {
    s.events = Some(c.events);
    s.pair_collisions = Some(c.pair_collisions);
    s.tc_elastic_collisions = Some(c.tc_elastic);
    s
}

/// Runs an event-engine simulation to the end of its duration into `rec`.
pub fn run<S: Sink>(sim: EventSim, rec: Recorder<S>, progress: Progress) -> Result<(EventRunSummary, S)> {
    run_with(sim, rec, progress, None)
}

/// [`run`] with checkpoints (written at window ends when due) and, for a
/// resumed run, the `resumed_from_*` metadata and the recorder's state.
pub fn run_with<S: Sink>(mut sim: EventSim, mut rec: Recorder<S>, progress: Progress, hooks: Option<&mut Hooks>) -> Result<(EventRunSummary, S)> {
    let start_counts = sim.counts;
    let hooks: &mut dyn RunHooks<EventSim> = match hooks {
        Some(h) => h,
        None => &mut NoHooks,
    };
    let tally = drive::drive(&mut sim, &mut rec, progress, hooks)?;
    let mut summary = summary(&sim, &tally, start_counts);
    let c = sim.counts;
    let event = EventEnd {
        events: c.events,
        pair_collisions: c.pair_collisions,
        tc_elastic_collisions: c.tc_elastic,
        collisions_per_particle_per_s: summary.collisions_per_particle_per_s,
        events_per_s: summary.events_per_s,
    };
    let end = RunEnd { event: Some(event), ..drive::run_end() };
    let (sink, messages) = drive::finish_log(&sim, rec, end, tally.failure)?;
    summary.messages = messages;
    Ok((summary, sink))
}

/// This run's figures: counts since `start` (a resumed run's own).
fn summary(sim: &EventSim, tally: &drive::Tally, start: Counts) -> EventRunSummary {
    let (cfg, c, wall_s) = (&sim.cfg, sim.counts, tally.wall.as_secs_f64());
    let (events, pairs) = (c.events - start.events, c.pair_collisions - start.pair_collisions);
    let steps = sim.state.step - tally.start_step;
    let simulated = steps as f64 * cfg.dt_s;
    EventRunSummary {
        engine: "event",
        n_particles: cfg.n_particles,
        steps,
        sim_time_s: sim.time_s(),
        wall_time_s: wall_s,
        events,
        events_per_s: events as f64 / wall_s.max(1e-12),
        pair_collisions: pairs,
        plate_collisions: c.plate_collisions - start.plate_collisions,
        wall_collisions: c.wall_collisions - start.wall_collisions,
        collisions_per_particle_per_s: 2.0 * pairs as f64 / (cfg.n_particles as f64 * simulated.max(1e-300)),
        tc_elastic_collisions: c.tc_elastic,
        simulated_s_per_wall_s: simulated / wall_s.max(1e-12),
        bytes_per_particle: sim.bytes_per_particle(),
        messages: 0,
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
