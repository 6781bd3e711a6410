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
//! is timed so BENCHMARKS.md can say where the time goes.

pub mod bins;
pub mod forces;
pub mod geometry;
pub mod integrate;
pub mod kernels;
pub mod neighbours;
pub mod parallel;
pub mod search;

use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::physics::PlateState;
use crate::state::SimState;
use forces::{ChunkOut, ContactScratch, ForceInputs, ParticleScratch, find_contacts, force_chunk, gather_sides};
use neighbours::ChunkRows;
use kernels::{KernelRequest, Kernels};
use search::{ContactSearch, Packed, SearchView};
pub use forces::ForceTotals;
pub use geometry::Geometry;
use integrate::{KickDrift, kick_drift_chunk};
use neighbours::NeighbourList;
use parallel::{SharedMut, for_chunks, for_chunks_two_stage};
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// Wall-clock time spent in each phase since the start of the run.
/// Serialised as seconds, one `<phase>_s` key per phase.
#[derive(Debug, Clone, Copy, Default)]
pub struct PhaseTimings {
    pub kick_drift: Duration,
    pub drive_walls: Duration,
    pub neighbours: Duration,
    /// The force pass, with the second half kick fused into it.
    pub forces_and_kick: Duration,
    pub observe: Duration,
    pub record: Duration,
}

impl PhaseTimings {
    pub fn total(&self) -> Duration {
        self.kick_drift + self.drive_walls + self.neighbours + self.forces_and_kick + self.observe + self.record
    }
    pub fn as_rows(&self) -> [(&'static str, Duration); 6] {
        [
            ("kick_drift", self.kick_drift),
            ("drive_walls", self.drive_walls),
            ("neighbours", self.neighbours),
            ("forces_and_kick", self.forces_and_kick),
            ("observe", self.observe),
            ("record", self.record),
        ]
    }
}

impl serde::Serialize for PhaseTimings {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let rows = self.as_rows();
        let mut map = serializer.serialize_map(Some(rows.len()))?;
        for (name, d) in rows {
            map.serialize_entry(&format!("{name}_s"), &d.as_secs_f64())?;
        }
        map.end()
    }
}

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
    /// The positions packed as (x, y, z, 0), for the packed contact
    /// search (empty for the others). Every drift packs its chunk, and
    /// every neighbour rebuild (which may reorder the slots) all of them.
    packed: Vec<Packed>,
}


/// The particle arrays as the chunk kernels of a parallel phase share them:
/// each call takes the ranges of its own chunk (or the view it may read),
/// under the rule its call site states.
struct SharedParticles {
    pos: [SharedMut; 3],
    vel: [SharedMut; 3],
    force: [SharedMut; 3],
}

impl SharedParticles {
    fn new(p: &mut crate::state::Particles) -> Self {
        SharedParticles {
            pos: [SharedMut::new(&mut p.x), SharedMut::new(&mut p.y), SharedMut::new(&mut p.z)],
            vel: [SharedMut::new(&mut p.vx), SharedMut::new(&mut p.vy), SharedMut::new(&mut p.vz)],
            force: [SharedMut::new(&mut p.fx), SharedMut::new(&mut p.fy), SharedMut::new(&mut p.fz)],
        }
    }

    /// Positions, velocities and forces of `r`, to read.
    ///
    /// # Safety
    /// Nothing may write `r` while the slices are in use.
    unsafe fn view(&self, r: std::ops::Range<usize>) -> [[&[f64]; 3]; 3] {
        // SAFETY: the caller's contract.
        [&self.pos, &self.vel, &self.force].map(|a| a.each_ref().map(|s| unsafe { s.range_ref(r.clone()) }))
    }

    /// Positions of `r`, and its forces and velocities, to write.
    ///
    /// # Safety
    /// No other slice of `r` may be in use meanwhile.
    // `&self` hands out `&mut`: the chunks of a phase are disjoint, which is
    // the contract above, not something the borrow checker can see.
    #[allow(clippy::mut_from_ref)]
    unsafe fn chunk(&self, r: std::ops::Range<usize>) -> ([&mut [f64]; 3], ChunkOut<'_>) {
        // SAFETY: the caller's contract.
        let [[x, y, z], [vx, vy, vz], [fx, fy, fz]] = [&self.pos, &self.vel, &self.force].map(|a| a.each_ref().map(|s| unsafe { s.range(r.clone()) }));
        ([x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz })
    }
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

/// `bound_m` widened by a drift of dt with speeds up to √v2_max, with
/// margins for rounding in the position update and in the exact test.
fn widened_bound(bound_m: f64, v2_max: f64, dt: f64, geom: &Geometry) -> f64 {
    let slack = 8.0 * f64::EPSILON * geom.box_m.iter().fold(0.0f64, |m, &l| m.max(l));
    bound_m + dt * v2_max.sqrt() * (1.0 + 1e-9) + slack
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
            Some(parallel::Team::new(cfg.threads).map_err(|e| Error::config("run.threads", e.to_string()))?)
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
                    return s + 1;
                }
                self.finish_step(ThenChunk::Kick);
                return s + 2;
            }
        }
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

    /// The first half of a step on its own (the first step of a batch).
    fn kick_drift(&mut self) {
        let p = &mut self.state.particles;
        let n = p.len();
        let h = 0.5 * self.cfg.dt_s / self.cfg.mass_kg;
        let dt = self.cfg.dt_s;
        let geom = &self.geom;
        let shared = SharedParticles::new(p);
        let packed = SharedMut::new(&mut self.ws.packed[..]);
        let pack = self.ws.search_kernel.needs_packed();
        for_chunks(self.ws.team.as_ref(), n, &mut self.ws.speed_partials, |r| {
            // SAFETY: for_chunks hands each call a disjoint range.
            let ([x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz }) = unsafe { shared.chunk(r.clone()) };
            // SAFETY: as above.
            let packed = pack.then(|| unsafe { packed.range(r) });
            kick_drift_and_pack([x, y, z], [vx, vy, vz], [fx, fy, fz], h, dt, geom, false, packed)
        });
        let v2_max = self.ws.speed_partials.iter().fold(0.0f64, |m, &v| if v > m { v } else { m });
        self.widen_displacement_bound(v2_max);
    }

    /// No particle moved further than dt |v|max in the drift just done. The
    /// margins cover rounding in the position update and in the exact test.
    fn widen_displacement_bound(&mut self, v2_max: f64) {
        self.ws.displacement_bound_m = widened_bound(self.ws.displacement_bound_m, v2_max, self.cfg.dt_s, &self.geom);
    }

    /// Whether some particle has moved more than half the skin since the last
    /// build: exact, but the position pass runs only when the bound says it
    /// might have.
    fn moved_past_half_skin(&mut self) -> bool {
        if std::mem::take(&mut self.ws.rebuild_due) {
            return true;
        }
        let half_skin = 0.5 * self.cfg.skin_m;
        if self.ws.displacement_bound_m <= half_skin {
            return false;
        }
        let p = &self.state.particles;
        let nl = &self.ws.neighbours;
        let (pos, reference) = ([&p.x[..], &p.y[..], &p.z[..]], [&nl.ref_x[..], &nl.ref_y[..], &nl.ref_z[..]]);
        let geom = &self.geom;
        for_chunks(self.ws.team.as_ref(), p.len(), &mut self.ws.speed_partials, |r| integrate::max_displacement2(pos, reference, r, geom));
        let d2_max = self.ws.speed_partials.iter().fold(0.0f64, |m, &v| if v > m { v } else { m });
        self.ws.displacement_bound_m = d2_max.sqrt() * (1.0 + 1e-9);
        d2_max > half_skin * half_skin
    }

    /// Rebuilds the neighbour list from the positions at the last build of
    /// an earlier run (see `resume`).
    fn restore_neighbour_list(&mut self, [rx, ry, rz]: [&[f64]; 3]) -> Result<()> {
        let n = self.state.particles.len();
        if [rx, ry, rz].iter().any(|a| a.len() != n) {
            return Err(Error::config("checkpoint", format!("the neighbour reference positions are not for {n} particles")));
        }
        let nl = &mut self.ws.neighbours;
        nl.bin(self.ws.team.as_ref(), &mut self.ws.unit_partials, rx, ry, rz);
        if !nl.in_cell_order() {
            return Err(Error::config("checkpoint", "the particles are not stored in the cell order of the last neighbour build"));
        }
        nl.build(None, &self.geom, rx, ry, rz);
        self.ws.displacement_bound_m = f64::INFINITY;
        Ok(())
    }

    fn drive_walls(&mut self) {
        if let Some(drive) = self.cfg.drive {
            self.plate = drive.at(self.time_s());
        }
    }

    fn rebuild_neighbours_if_needed(&mut self) {
        if self.ws.neighbours.built && !self.moved_past_half_skin() {
            return;
        }
        let ws = &mut self.ws;
        let p = &mut self.state.particles;
        // Store the particles in cell order at every build: a cell is then a
        // range of slots, and neighbours sit close in memory. Trajectories do
        // not depend on the order (contacts are summed in id order).
        ws.neighbours.bin(ws.team.as_ref(), &mut ws.unit_partials, &p.x, &p.y, &p.z);
        if !ws.neighbours.in_cell_order() {
            let team = ws.team.as_ref();
            let order = ws.neighbours.cell_order();
            for a in p.f64_arrays_mut() {
                parallel::permute(team, a, order, &mut ws.scratch_f64, &mut ws.unit_partials);
            }
            parallel::permute(team, &mut p.id, order, &mut ws.scratch_u32, &mut ws.unit_partials);
            ws.neighbours.mark_sorted(team, &mut ws.unit_partials);
            // The packed copy follows the new order; without a reordering the
            // drift's copy is still current.
            if ws.search_kernel.needs_packed() {
                search::pack([&p.x, &p.y, &p.z], &mut ws.packed);
            }
        }
        ws.neighbours.build(ws.team.as_ref(), &self.geom, &p.x, &p.y, &p.z);
        self.ws.displacement_bound_m = 0.0;
        self.state.neighbour_rebuilds += 1;
    }

    /// The force pass (phases 4 and 5), and after it in each chunk what
    /// `then` says. `predict` is false only for the very first pass, which
    /// sees the initial velocities as they are.
    fn force_pass(&mut self, predict: bool, then: ThenChunk) {
        let Workspace { neighbours, team, contact_search, particle_scratch, stage_done, force_partials, displacement_bound_m, packed, search_kernel, .. } = &mut self.ws;
        let inp = ForceInputs::new(&self.cfg, &self.geom, self.plate, *search_kernel, predict);
        let p = &mut self.state.particles;
        let n = p.len();
        let rebuild = RebuildCheck {
            bound_before_m: *displacement_bound_m,
            half_skin_m: 0.5 * self.cfg.skin_m,
            dt: self.cfg.dt_s,
            geom: &self.geom,
            reference: [&neighbours.ref_x[..], &neighbours.ref_y[..], &neighbours.ref_z[..]],
        };
        let pass = ForcePass {
            then,
            n,
            particles: SharedParticles::new(p),
            pack: inp.contact_search.needs_packed(),
            packed: SharedMut::new(&mut packed[..]),
            chunks: &neighbours.chunks,
            first_source: &neighbours.first_source,
            id: &p.id[..],
            rebuild,
            inp,
        };
        // Two stages per chunk in one parallel phase: the contact search
        // reads the positions, velocities and last forces of the chunk and
        // of later ones up to its reach; the force stage overwrites the
        // chunk's own. So a chunk's force stage waits for the searches of the
        // chunks whose rows reach it (`first_source`..=c), the same ones whose
        // pairs it collects.
        let needs = &neighbours.first_source[..];
        for_chunks_two_stage(
            team.as_ref(),
            n,
            needs,
            stage_done,
            contact_search,
            particle_scratch,
            force_partials,
            |r, scratch| pass.search(r, scratch),
            |r, scratch, searched| pass.forces(r, scratch, searched),
        );
        self.sum_force_totals();
        if then == ThenChunk::KickAndDriftNext {
            self.take_drift_bounds();
        }
    }

    /// The pass's totals, summed in chunk order.
    fn sum_force_totals(&mut self) {
        let mut t = ForceTotals::default();
        for c in &self.ws.force_partials {
            t.add(&c.totals);
        }
        self.totals = t;
    }

    /// After a pass that drifted into the next step: the bound on how far
    /// any particle has moved since the last build, and whether one is known
    /// to have moved past half the skin, for the next neighbour phase.
    fn take_drift_bounds(&mut self) {
        let (mut bound, mut due) = (0.0f64, false);
        for c in &self.ws.force_partials {
            due |= c.past_half_skin;
            let b = c.displacement_bound_m;
            bound = if b > bound || b.is_nan() { b } else { bound };
        }
        self.ws.displacement_bound_m = bound;
        self.ws.rebuild_due = due;
    }
}

/// What the force stage of one chunk hands back, reduced in chunk order.
#[derive(Debug, Clone, Copy, Default)]
struct ChunkForces {
    totals: ForceTotals,
    /// When the pass also drifted the chunk into the next step: a bound on
    /// how far its particles have moved since the last build, m (0 otherwise).
    displacement_bound_m: f64,
    /// ... and whether one of them moved past half the skin.
    past_half_skin: bool,
}

impl ChunkForces {
    fn totals(totals: ForceTotals) -> Self {
        ChunkForces { totals, displacement_bound_m: 0.0, past_half_skin: false }
    }
}

/// The first half of a step for one chunk (`pending`: after the last
/// step's second half kick, with the same forces): kick, drift and, for the
/// packed contact search, the packed copy of the new positions. Returns the
/// chunk's largest |v|² after the kick.
fn kick_drift_and_pack(
    [x, y, z]: [&mut [f64]; 3],
    [vx, vy, vz]: [&mut [f64]; 3],
    f: [&[f64]; 3],
    h: f64,
    dt: f64,
    geom: &Geometry,
    pending: bool,
    packed: Option<&mut [Packed]>,
) -> f64 {
    let v2 = kick_drift_chunk(KickDrift { x: &mut *x, y: &mut *y, z: &mut *z, vx, vy, vz }, f, h, dt, geom, pending);
    if let Some(out) = packed {
        search::pack([x, y, z], out);
    }
    v2
}

/// The neighbour test a chunk makes right after drifting, while its
/// positions are in cache: when its own bound (the bound so far widened by
/// its own fastest particle) passes half the skin, it compares its
/// positions with the reference ones, the exact test the next step's
/// neighbour phase would make.
struct RebuildCheck<'a> {
    bound_before_m: f64,
    half_skin_m: f64,
    dt: f64,
    geom: &'a Geometry,
    /// Positions at the last build.
    reference: [&'a [f64]; 3],
}

impl RebuildCheck<'_> {
    /// For chunk `r`, just drifted to `pos` with speeds up to √v2_max: its
    /// exact displacement where measured, its widened bound elsewhere, and
    /// whether a particle moved past half the skin.
    fn after_drift(&self, r: std::ops::Range<usize>, pos: [&[f64]; 3], v2_max: f64) -> (f64, bool) {
        let bound = widened_bound(self.bound_before_m, v2_max, self.dt, self.geom);
        if bound <= self.half_skin_m {
            (bound, false)
        } else {
            let local = [&self.reference[0][r.clone()], &self.reference[1][r.clone()], &self.reference[2][r.clone()]];
            let d2 = integrate::max_displacement2(pos, local, 0..r.len(), self.geom);
            (d2.sqrt() * (1.0 + 1e-9), d2 > self.half_skin_m * self.half_skin_m)
        }
    }
}

/// One force pass: what its chunks read, and the two stages each runs.
struct ForcePass<'a> {
    inp: ForceInputs<'a>,
    then: ThenChunk,
    n: usize,
    particles: SharedParticles,
    /// Whether the contact search reads `packed` (and a drift must write it).
    pack: bool,
    packed: SharedMut<Packed>,
    chunks: &'a [ChunkRows],
    first_source: &'a [u32],
    id: &'a [u32],
    rebuild: RebuildCheck<'a>,
}

impl ForcePass<'_> {
    /// Stage 1 of chunk `r`: the contact search of its rows.
    fn search(&self, r: std::ops::Range<usize>, scratch: &mut ContactScratch) {
        let rows = &self.chunks[r.start / parallel::CHUNK];
        let view = r.start..parallel::chunk_range(rows.reach as usize, self.n).end;
        // SAFETY: no force stage writes these chunks until this search is
        // done (each waits for the searches reaching it).
        let [pos, v, f_old] = unsafe { self.particles.view(view.clone()) };
        // SAFETY: as for the positions, which the packed copy mirrors.
        let packed = if self.pack { unsafe { self.packed.range_ref(view) } } else { &[][..] };
        find_contacts(&self.inp, SearchView { pos, packed }, v, f_old, rows, r, scratch)
    }

    /// Stage 2 of chunk `r`: the pair sides of its particles, collected from
    /// the searches that reach it, their total forces, and then what
    /// `self.then` says.
    fn forces<'s>(&self, r: std::ops::Range<usize>, scratch: &mut ParticleScratch, searched: &'s dyn Fn(usize) -> &'s ContactScratch) -> ChunkForces {
        let c = r.start / parallel::CHUNK;
        gather_sides(c, r.clone(), searched, self.chunks, self.first_source[c] as usize, self.id, &mut scratch.sides);
        // SAFETY: each chunk's force stage runs once, after every search
        // that reads the chunk.
        let ([x, y, z], out) = unsafe { self.particles.chunk(r.clone()) };
        let inp = &self.inp;
        match self.then {
            ThenChunk::Nothing => ChunkForces::totals(force_chunk::<false>(inp, [x, y, z], out, scratch)),
            ThenChunk::Kick => ChunkForces::totals(force_chunk::<true>(inp, [x, y, z], out, scratch)),
            ThenChunk::KickAndDriftNext => {
                let ChunkOut { fx, fy, fz, vx, vy, vz } = out;
                let totals = force_chunk::<false>(inp, [x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz }, scratch);
                // SAFETY: as for the positions this drifts.
                let packed = self.pack.then(|| unsafe { self.packed.range(r.clone()) });
                let (h, dt, geom) = (inp.half_dt_over_m, inp.dt_s, inp.geom);
                let v2 = kick_drift_and_pack([&mut *x, &mut *y, &mut *z], [vx, vy, vz], [fx, fy, fz], h, dt, geom, true, packed);
                let (displacement_bound_m, past_half_skin) = self.rebuild.after_drift(r, [x, y, z], v2);
                ChunkForces { totals, displacement_bound_m, past_half_skin }
            }
        }
    }
}
