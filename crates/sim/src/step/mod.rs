//! One time step as a fixed sequence of named phases:
//!
//! 1. `kick_drift`  — first half of velocity Verlet (v += F dt/2m, x += v dt)
//! 2. `drive_walls` — plates to their position and velocity at t + dt
//! 3. `neighbours`  — rebuild the Verlet lists if anything moved > skin/2
//!    (the exact test runs only when a bound from max |v| says it may)
//! 4. `forces`      — contacts (seeing the predicted velocity v + F dt/2m),
//!    gravity, plates, end walls; per chunk, a contact search over its list
//!    entries, then the per-particle force stage, which on a thread team
//!    waits only for the searches of the chunks whose rows reach it (one
//!    parallel phase per step, no barrier between the two)
//! 5. `kick`        — second half kick (v += F dt/2m), fused into the force
//!    pass (timed together as `forces_and_kick`); on steps after which
//!    nothing reads the state (all but the last of an `advance_with` batch)
//!    the force pass also runs the next step's kick and drift, chunk by
//!    chunk, while the chunk is in cache
//!
//! Observation happens after the step, in `run`, and only reads. Each phase
//! is timed (`timings.rs`) so BENCHMARKS.md can say where the time goes.
//!
//! `Simulation::finish_step` below runs phases 2 to 5 in order. The chunked
//! passes (phase 1, and phases 4 and 5 as one) are in `pass.rs`, the
//! neighbour phase's test and rebuild in `rebuild.rs`; the kernels they run
//! per chunk in `integrate.rs`, `simd/` (the hand-written vector kernels and
//! their scalar twins) and `forces/`.

pub mod bins;
pub mod forces;
pub mod geometry;
pub mod integrate;
pub mod kernels;
pub mod neighbours;
pub mod parallel;
mod pass;
mod rebuild;
pub mod simd;
mod timings;

use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::physics::PlateState;
use crate::state::SimState;
use forces::{ContactScratch, ParticleScratch};
pub use forces::ForceTotals;
pub use geometry::Geometry;
use kernels::{KernelRequest, Kernels};
use neighbours::NeighbourList;
use pass::ChunkForces;
pub use simd::search;
use search::{ContactSearch, Packed};
use std::ops::ControlFlow;
use std::time::Instant;
pub use timings::PhaseTimings;

/// Scratch reused by every step: never reallocated inside the loop.
pub struct Workspace {
    pub neighbours: NeighbourList,
    /// The threads of the parallel phases (None: one thread).
    team: Option<parallel::Team>,
    /// Per chunk: what its force stage hands back.
    force_partials: Vec<ChunkForces>,
    /// Per chunk: the contact search's scratch and the pairs it found.
    contact_search: Vec<ContactScratch>,
    /// Per chunk: scratch of the per-particle force stage.
    particle_scratch: Vec<ParticleScratch>,
    /// Per chunk: the team phase in which its contact search last finished.
    stage_done: Vec<std::sync::atomic::AtomicU64>,
    unit_partials: Vec<()>,
    speed_partials: Vec<f64>,
    /// Upper bound on how far any particle has moved since the last build, m
    /// (infinite when unknown). Only when it passes half the skin are
    /// positions compared with the reference ones, so most steps skip that
    /// pass; the rebuild itself is decided by the exact comparison.
    displacement_bound_m: f64,
    /// The force pass that drifted the particles into this step found one
    /// further than half the skin from its reference position.
    rebuild_due: bool,
    scratch_f64: crate::state::Column,
    scratch_u32: Vec<u32>,
    /// The contact search in use and how it was chosen.
    search_kernel: ContactSearch,
    kernels: Kernels,
    /// The whole-step trial of the contact searches, while it runs.
    step_trial: Option<kernels::StepTrial>,
    /// The positions packed as (x, y, z, 0), for the packed contact
    /// search (empty for the others). Every drift packs its chunk, and
    /// every neighbour rebuild (which may reorder the slots) all of them.
    packed: Vec<Packed>,
}

pub struct Simulation {
    pub cfg: RunConfig,
    pub state: SimState,
    pub geom: Geometry,
    pub plate: PlateState,
    pub ws: Workspace,
    /// Sums of the most recent force pass.
    pub totals: ForceTotals,
    pub timings: PhaseTimings,
}

/// What a force pass does once a chunk's forces are known.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ThenChunk {
    /// Nothing (the very first pass: the velocities are the initial ones).
    Nothing,
    /// The second half kick: the step is complete.
    Kick,
    /// The second half kick and the next step's kick and drift: the next
    /// step is begun.
    KickAndDriftNext,
}

/// What `Simulation::advance_with` reports after each step.
#[derive(Debug, Clone, Copy)]
pub struct StepReport<'a> {
    pub step: u64,
    pub time_s: f64,
    /// Sums of the step's force pass.
    pub totals: &'a ForceTotals,
}

impl Simulation {
    /// A simulation from the seeded initial state of `cfg`.
    pub fn new(cfg: RunConfig) -> Result<Self> {
        let state = SimState::initial(&cfg)?;
        Self::from_state(cfg, state)
    }

    /// A simulation continuing from `state` (initial or from a checkpoint).
    pub fn from_state(cfg: RunConfig, state: SimState) -> Result<Self> {
        Self::build(cfg, state, None)
    }

    /// A simulation continuing a checkpointed run: `reference` holds the
    /// positions at the original run's last neighbour-list build, from which
    /// the same list is rebuilt, so that later rebuilds fall on the same
    /// steps. The storage must be in their cell order, as it was then.
    pub fn resume(cfg: RunConfig, state: SimState, reference: [&[f64]; 3]) -> Result<Self> {
        Self::build(cfg, state, Some(reference))
    }

    fn build(cfg: RunConfig, state: SimState, reference: Option<[&[f64]; 3]>) -> Result<Self> {
        // An event-engine config's dt_s is its observation interval: never
        // a soft time step (`event::EventSim` runs it).
        if cfg.engine == crate::config::EngineKind::Event {
            return Err(Error::config(
                "engine.kind",
                "an \"event\" config runs on the event engine (`event::EventSim`), not on the soft engine's `Simulation`",
            ));
        }
        if state.particles.len() != cfg.n_particles {
            return Err(Error::config(
                "particles",
                format!("state has {} particles, config {}", state.particles.len(), cfg.n_particles),
            ));
        }
        let mut state = state;
        if state.particles.id.is_empty() {
            state.particles.id = (0..cfg.n_particles as u32).collect();
        }
        let geom = Geometry::new(&cfg);
        let team = if cfg.threads > 1 {
            Some(parallel::Team::new(cfg.threads).map_err(|e| Error::config_source("run.threads", e))?)
        } else {
            None
        };
        let amplitude = cfg.drive.map_or(0.0, |d| d.amplitude_m);
        let neighbours = NeighbourList::new(&geom, cfg.n_particles, cfg.diameter_m, cfg.skin_m, amplitude);
        let ws = Workspace {
            neighbours,
            team,
            force_partials: Vec::new(),
            contact_search: Vec::new(),
            particle_scratch: Vec::new(),
            stage_done: Vec::new(),
            unit_partials: Vec::new(),
            speed_partials: Vec::new(),
            displacement_bound_m: f64::INFINITY,
            rebuild_due: false,
            scratch_f64: crate::state::Column::zeros(cfg.n_particles, crate::state::Column::SCRATCH_SLOT),
            scratch_u32: vec![0; cfg.n_particles],
            search_kernel: ContactSearch::Scalar,
            kernels: Kernels::new(ContactSearch::Scalar, "requested"),
            step_trial: None,
            packed: Vec::new(),
        };
        let mut sim = Simulation {
            cfg,
            state,
            geom,
            plate: PlateState::default(),
            ws,
            totals: ForceTotals::default(),
            timings: PhaseTimings::default(),
        };
        sim.drive_walls();
        match reference {
            None => sim.rebuild_neighbours_if_needed(),
            Some(reference) => sim.restore_neighbour_list(reference)?,
        }
        sim.set_kernels(KernelRequest::Auto);
        // A continued state already holds the forces of its last step (computed
        // with the predicted velocities); recomputing them would break
        // bit-identical continuation.
        if sim.state.step == 0 {
            sim.force_pass(false, ThenChunk::Nothing);
        }
        Ok(sim)
    }

    pub fn time_s(&self) -> f64 {
        self.state.step as f64 * self.cfg.dt_s
    }

    /// Advances the state by one time step.
    pub fn step(&mut self) {
        self.advance(1);
    }

    /// Advances `steps` steps.
    pub fn advance(&mut self, steps: u64) {
        self.advance_with(steps, |_| ControlFlow::Continue(()));
    }

    /// Advances up to `steps` steps, calling `after_each` with the totals
    /// of every one, and returns the number of steps taken.
    ///
    /// Every force pass but the last also begins the next step: each chunk
    /// gets its second half kick, the next first half kick and the drift
    /// while it is in cache (v + h F + h F, two additions in this order, as
    /// in separate passes, so the same bits). That is why the callback sees
    /// a report and not the particles: between the steps of a batch they
    /// are half a step ahead. When `after_each` returns `Break` after a step
    /// whose force pass had begun the next one, that step is completed too,
    /// so the state is always a whole step when this returns.
    pub fn advance_with<F>(&mut self, steps: u64, mut after_each: F) -> u64
    where
        F: FnMut(&StepReport) -> ControlFlow<()>,
    {
        if steps == 0 {
            return 0;
        }
        let t0 = Instant::now();
        self.kick_drift();
        self.timings.kick_drift += t0.elapsed();
        for s in 0..steps {
            let last = s + 1 == steps;
            self.finish_step(if last { ThenChunk::Kick } else { ThenChunk::KickAndDriftNext });
            let report = StepReport { step: self.state.step, time_s: self.time_s(), totals: &self.totals };
            if after_each(&report).is_break() {
                if last {
                    self.timings.team = self.ws.team.as_ref().map(parallel::Team::stats);
                    return s + 1;
                }
                self.finish_step(ThenChunk::Kick);
                self.timings.team = self.ws.team.as_ref().map(parallel::Team::stats);
                return s + 2;
            }
        }
        // Once a batch (an observation interval): it locks the governor.
        self.timings.team = self.ws.team.as_ref().map(parallel::Team::stats);
        steps
    }

    /// The pairs (slots i < j) the last force pass found in contact, in a
    /// fixed order; valid until the next step.
    pub fn contact_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.ws.contact_search.iter().flat_map(|c| c.pairs.iter().map(|p| (p.i as usize, p.j as usize)))
    }

    /// Slots, in order, including every particle the last force pass found
    /// touching a plate or wall (all particles of the blocks of 8 where one
    /// does); valid until the next step.
    pub fn touching_particles(&self) -> impl Iterator<Item = usize> + '_ {
        let n = self.state.particles.len();
        self.ws.particle_scratch.iter().enumerate().flat_map(move |(c, s)| {
            s.touching.iter().enumerate().filter(|&(_, &t)| t != 0).flat_map(move |(b, _)| {
                let first = c * parallel::CHUNK + 8 * b;
                first..(first + 8).min(n)
            })
        })
    }

    /// The rest of a step whose first half kick and drift are done: phases
    /// 2 to 5 of the module's list, in order, each timed.
    fn finish_step(&mut self, then: ThenChunk) {
        let t1 = Instant::now();
        self.state.step += 1;
        self.drive_walls();
        let t2 = Instant::now();
        self.rebuild_neighbours_if_needed();
        let t3 = Instant::now();
        self.force_pass(true, then);
        let t4 = Instant::now();
        self.step_trial_tick(t4 - t2);
        self.add_step_energies();
        let tm = &mut self.timings;
        tm.drive_walls += t2 - t1;
        tm.neighbours += t3 - t2;
        tm.forces_and_kick += t4 - t3;
    }

    /// The energy the plates put in and the contacts dissipated over the
    /// step, at the powers of its force pass.
    fn add_step_energies(&mut self) {
        let dt = self.cfg.dt_s;
        self.state.injected_j += self.totals.injected_w * dt;
        self.state.dissipated_j += self.totals.dissipated_w * dt;
    }

    /// Phase 2: the plates where the drive has them at this step's time.
    fn drive_walls(&mut self) {
        if let Some(drive) = self.cfg.drive {
            self.plate = drive.at(self.time_s());
        }
    }
}
