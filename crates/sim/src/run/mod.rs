//! The run loop: step, observe on schedule, emit window means and snapshots,
//! stop cleanly on instability. [`Schedule`] states what happens when;
//! [`drive`] is the loop both engines run, the soft one through the
//! [`Engine`] impl here, the event engine through its own in `event::run`.
//! The recorder is behind a `Sink`, so tests can run this into memory.

pub mod drive;
pub mod schedule;
#[cfg(test)]
mod tests;

pub use drive::{Engine, Tally};
pub use schedule::{Due, Schedule};

use crate::config::{Boundary, RunConfig};
use crate::error::{Error, Result};
use crate::observe::{Observer, WindowMessages};
use crate::physics::PlateState;
use crate::record::{Channels, Recorder, RecorderState, Sink};
use crate::schema::meta::RunMetadata;
use crate::schema::v1;
use crate::state::SimState;
use crate::step::{PhaseTimings, Simulation};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Duration;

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

/// Optional extensions of the run loop (checkpoints, resumed runs), for
/// an engine `E`.
pub trait RunHooks<E: ?Sized = Simulation> {
    /// Adds keys to the `run` metadata record.
    fn run_metadata(&mut self, _meta: &mut BTreeMap<String, String>) {}
    /// Recorder state to restore before the first step (a resumed run).
    fn recorder_state(&mut self) -> Option<RecorderState> {
        None
    }
    /// Whether `window_end` at this step will write a checkpoint: the run
    /// then closes the log's open chunk first, so that a checkpoint never
    /// names a log whose durable part ends before it.
    fn checkpoint_due(&self, _sim: &E) -> bool {
        false
    }
    /// Called at each window end, after every message of that step is
    /// recorded, when the observer's accumulators are empty.
    fn window_end(&mut self, _sim: &E, _rec: RecorderState) {}
}

/// No extensions.
pub struct NoHooks;
impl<E: ?Sized> RunHooks<E> for NoHooks {}

impl Engine for Simulation {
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
        Simulation::time_s(self)
    }
    fn describe(&self, meta: &mut RunMetadata) {
        // Which kernels ran: a fact of the host, not of the physics (every
        // kernel gives the same bits).
        meta.kernels = Some(self.kernels().summary());
        // Where the run was made (build commit, host CPU and L2): provenance, not physics.
        meta.provenance = Some(crate::provenance::provenance());
    }
    /// One batch: in it each force pass also begins the next step
    /// (`Simulation::advance_with`).
    fn advance(&mut self, steps: u64, obs: &mut Observer) -> Result<()> {
        let abort_overlap_m = self.cfg.abort_overlap_m;
        let mut overlap: Option<(u64, f64, f64)> = None;
        self.advance_with(steps, |step| {
            obs.after_step(step.totals);
            if step.totals.max_overlap_m > abort_overlap_m {
                overlap = Some((step.step, step.time_s, step.totals.max_overlap_m));
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        match overlap {
            None => Ok(()),
            Some((step, time_s, max_overlap_m)) => Err(Error::Unstable {
                step,
                time_s,
                message: format!(
                    "overlap {:.3e} d exceeds {} d (integration.abort_overlap_d); use a longer contact_time_s or more steps_per_contact",
                    max_overlap_m / self.cfg.diameter_m,
                    self.cfg.abort_overlap_d()
                ),
            }),
        }
    }
    fn observe(&mut self, obs: &mut Observer) -> bool {
        obs.observe(self)
    }
    fn initial_stats(&mut self, obs: &mut Observer) -> v1::Stats {
        obs.initial_stats(self)
    }
    fn finish_window(&mut self, obs: &mut Observer, steps_per_wall_s: f64) -> WindowMessages {
        obs.finish_window(self, steps_per_wall_s)
    }
    fn spent(&mut self, observe: Duration, record: Duration) {
        self.timings.observe += observe;
        self.timings.record += record;
    }
    fn reached(&self) -> String {
        format!("step {}", self.state.step)
    }
}

/// Runs `sim` to the end of its configured duration, recording into `rec`.
/// On instability the log is finished up to that point and the error returned
/// after `finish`.
pub fn run<S: Sink>(sim: Simulation, rec: Recorder<S>, progress: Progress) -> Result<(RunSummary, S)> {
    run_with(sim, rec, progress, &mut NoHooks)
}

/// [`run`] with hooks.
pub fn run_with<S: Sink>(mut sim: Simulation, mut rec: Recorder<S>, progress: Progress, hooks: &mut dyn RunHooks) -> Result<(RunSummary, S)> {
    let tally = drive::drive(&mut sim, &mut rec, progress, hooks)?;
    let (n, wall_s) = (sim.cfg.n_particles, tally.wall.as_secs_f64());
    let steps = sim.state.step - tally.start_step;
    let mut summary = RunSummary {
        n_particles: n,
        steps,
        sim_time_s: sim.time_s(),
        wall_time_s: wall_s,
        particle_steps_per_s: (steps as f64 * n as f64) / wall_s.max(1e-12),
        neighbour_rebuilds: sim.state.neighbour_rebuilds,
        messages: 0,
        contact_steps_past_0p1_d: tally.deep[0],
        contact_steps_past_0p2_d: tally.deep[1],
        max_overlap_d: tally.max_overlap_d,
        timings: sim.timings,
        kernels: sim.kernels().clone(),
    };
    // With the whole-step trial's result, which the `run` record could
    // not hold yet.
    let end = crate::schema::meta::RunEnd { kernels: Some(sim.kernels().summary()), ..drive::run_end() };
    let (sink, messages) = drive::finish_log(&sim, rec, end, tally.failure)?;
    summary.messages = messages;
    Ok((summary, sink))
}

/// Convenience for tests and examples: resolve, run into a sink, no progress.
pub fn run_config<S: Sink>(cfg: RunConfig, sink: S) -> Result<(RunSummary, S)> {
    let flush = Duration::from_secs_f64(cfg.flush_interval_s);
    let channels = default_channels(&cfg);
    let sim = Simulation::new(cfg)?;
    let rec = Recorder::new(sink, channels, flush)?;
    run(sim, rec, &mut |_, _, _| {})
}
