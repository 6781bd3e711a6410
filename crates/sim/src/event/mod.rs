//! The event-driven hard-sphere engine (docs/physics.md §10).
//!
//! Spheres fly on parabolas between instantaneous collisions. Each sphere
//! keeps its state at the time of its own last event ("delayed states") and
//! is free-streamed only when an event touches it; an observation computes
//! everyone's state at its time into `state.particles` without changing
//! the delayed states, so observing never changes the trajectory.
//!
//! An event is processed in order:
//! 1. `pop`      — the earliest valid event from the queue (`queue.rs`;
//!    stale ones, whose particle has had an event since, are skipped);
//! 2. `execute`  — free-stream its particles to its time, apply the
//!    collision law (`physics::hard`), with the TC model's elastic rule;
//! 3. `predict`  — the next events of the particles it changed: pairs in
//!    the 27 cells around each (`cells.rs`), plates, walls, cell exit.

mod cells;
pub mod check;
mod predict;
mod queue;
pub mod run;
pub mod snapshot;

use crate::config::{Boundary, RunConfig};
use crate::error::{Error, Result};
use crate::observe::{Bins, Collisional, share_along_segment};
use crate::physics::hard::{self, Plates};
use crate::physics::PlateState;
use crate::state::SimState;
use crate::step::Geometry;
use cells::Cells;
use glam::DVec3;
use queue::{Event, Kind, Queue};

/// Counts since t = 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counts {
    /// Valid events executed (all kinds).
    pub events: u64,
    pub pair_collisions: u64,
    pub plate_collisions: u64,
    pub wall_collisions: u64,
    pub cell_crossings: u64,
    /// Collisions (pair, plate or wall) made elastic by the TC model.
    pub tc_elastic: u64,
    /// Stale events popped and skipped.
    pub stale: u64,
}

pub struct EventSim {
    pub cfg: RunConfig,
    /// `particles` holds the states at the last observation (`sync`);
    /// `step` counts observations.
    pub state: SimState,
    pub geom: Geometry,
    pub plate: PlateState,
    pub counts: Counts,
    /// Delayed states, one cache line per sphere (what a pair prediction
    /// reads of its partner).
    s: Vec<Delayed>,
    /// Time of each sphere's previous collision (TC model).
    last_collision: Vec<f64>,
    /// Time of each sphere's pending plate, wall or recheck event (∞ if
    /// none): any pair event after it will be stale, so is not pushed.
    next_boundary: Vec<f64>,
    /// Each sphere's deferred plate search (`predict::predict_boundaries`).
    plans: Vec<Plan>,
    cell: Vec<[usize; 3]>,
    cells: Cells,
    queue: Queue,
    plates: Option<Plates>,
    now: f64,
    /// The window's collisional sums, for /pressure.
    window: Collisional,
    bins: Bins,
    scratch: Vec<usize>,
}

impl EventSim {
    /// The seeded initial state of `cfg`, every event predicted.
    pub fn new(cfg: RunConfig) -> Result<Self> {
        let state = SimState::initial(&cfg)?;
        Self::from_state(cfg, state)
    }

    /// Continues from `state` (all spheres at time `state.step` × dt).
    pub fn from_state(cfg: RunConfig, state: SimState) -> Result<Self> {
        let n = cfg.n_particles;
        if state.particles.len() != n {
            return Err(Error::config("particles", format!("state has {} particles, config {n}", state.particles.len())));
        }
        let p = state.particles.in_id_order();
        let now = state.step as f64 * cfg.dt_s;
        let s: Vec<Delayed> =
            (0..n).map(|i| Delayed { r: DVec3::new(p.x[i], p.y[i], p.z[i]), v: DVec3::new(p.vx[i], p.vy[i], p.vz[i]), t: now, count: 0 }).collect();
        let cells = Cells::new(&cfg);
        let plates = cfg.drive.filter(|_| cfg.boundaries[2] == Boundary::Plates).map(|d| Plates {
            amplitude_m: d.amplitude_m,
            omega: d.omega(),
            gap_m: cfg.box_m[2],
        });
        let bins = Bins::new(cfg.box_m[0], 5.0 * cfg.diameter_m);
        let mut sim = EventSim {
            geom: Geometry::new(&cfg),
            plate: cfg.drive.map_or(PlateState::default(), |d| d.at(now)),
            counts: Counts::default(),
            cell: s.iter().map(|x| cells.cell_of(x.r.to_array())).collect(),
            s,
            last_collision: vec![f64::NEG_INFINITY; n],
            next_boundary: vec![f64::INFINITY; n],
            plans: vec![Plan::default(); n],
            cells,
            queue: Queue::new(n),
            plates,
            now,
            window: Collisional { bins: vec![[0.0; 3]; bins.n], ..Default::default() },
            bins,
            scratch: Vec::with_capacity(27),
            state: SimState { particles: p, ..state },
            cfg,
        };
        for i in 0..n {
            let c = sim.cells.linear(sim.cell[i]);
            sim.cells.insert(c, i as u32);
        }
        for i in 0..n {
            sim.predict(i, Predict::Everything);
        }
        Ok(sim)
    }

    pub fn time_s(&self) -> f64 {
        self.state.step as f64 * self.cfg.dt_s
    }

    /// Processes every event up to observation `step`, then writes every
    /// sphere's state at its time into `state.particles` (`sync`).
    pub fn advance_to_step(&mut self, step: u64) {
        let t_end = step as f64 * self.cfg.dt_s;
        while let Some(e) = self.queue.pop_until(t_end) {
            if !self.valid(&e) {
                self.counts.stale += 1;
                continue;
            }
            if e.kind == Kind::PlateSearch {
                // Bookkeeping, not an event of the dynamics.
                self.plate_search(e.i as usize);
                continue;
            }
            self.now = e.time_s;
            self.counts.events += 1;
            self.execute(e);
        }
        self.now = t_end;
        self.state.step = step;
        self.sync(t_end);
    }

    /// Everyone's state at `t` into `state.particles` (ids in order), the
    /// plates' too. The delayed states stay as they are.
    fn sync(&mut self, t: f64) {
        let g = self.cfg.gravity_m_per_s2;
        let p = &mut self.state.particles;
        for (i, s) in self.s.iter().enumerate() {
            let (r, v) = hard::fly(s.r, s.v, t - s.t, g);
            let r = wrap(&self.geom, r);
            (p.x[i], p.y[i], p.z[i]) = (r.x, r.y, r.z);
            (p.vx[i], p.vy[i], p.vz[i]) = (v.x, v.y, v.z);
        }
        if let Some(d) = self.cfg.drive {
            self.plate = d.at(t);
        }
    }

    /// The collisional sums since the last call (a window's), for /pressure.
    pub fn take_window(&mut self) -> Collisional {
        let fresh = Collisional { bins: vec![[0.0; 3]; self.bins.n], ..Default::default() };
        std::mem::replace(&mut self.window, fresh)
    }

    /// Bytes held per particle by the engine's arrays, cells and queue.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.s.len().max(1) as f64;
        let per = std::mem::size_of::<Delayed>() + std::mem::size_of::<Plan>() + 8 + 8 + 24 + 9 * 8;
        let cells = self.cells.bytes();
        let queue = self.queue.bytes();
        per as f64 + (cells + queue) as f64 / n
    }

    pub fn queue_len(&self) -> usize {
        self.queue.len()
    }

    /// Whether `e`'s spheres have had no event since it was predicted.
    fn valid(&self, e: &Event) -> bool {
        e.count_i == self.s[e.i as usize].count && (e.kind != Kind::Pair || e.count_j == self.s[e.j as usize].count)
    }

    /// Sphere `i` free-streamed to now, made its delayed state.
    fn bring(&mut self, i: usize) -> (DVec3, DVec3) {
        let s = self.s[i];
        let (r, v) = hard::fly(s.r, s.v, self.now - s.t, self.cfg.gravity_m_per_s2);
        let r = self.near_cell(i, r);
        self.s[i] = Delayed { r, v, t: self.now, count: s.count };
        (r, v)
    }

    /// `r` shifted by whole periods to the image nearest the centre of
    /// sphere `i`'s cell, so that its cell bounds and position agree even
    /// when it sits on a periodic edge.
    fn near_cell(&self, i: usize, mut r: DVec3) -> DVec3 {
        let c = self.cell[i];
        for a in 0..3 {
            if self.geom.periodic[a] {
                let (l, centre) = (self.geom.box_m[a], self.cells.lo[a] + (c[a] as f64 + 0.5) * self.cells.width[a]);
                if r[a] - centre > 0.5 * l {
                    r[a] -= l;
                } else if r[a] - centre < -0.5 * l {
                    r[a] += l;
                }
            }
        }
        r
    }

    /// Restitution of a collision of `i` (and `j`) now, with the TC rule:
    /// elastic within `tc_time_s` of either one's previous collision.
    fn restitution(&mut self, eps: f64, i: usize, j: Option<usize>) -> f64 {
        let tc = self.cfg.tc_time_s;
        let recent = |k: usize| self.now - self.last_collision[k] < tc;
        let elastic = tc > 0.0 && (recent(i) || j.is_some_and(recent));
        self.last_collision[i] = self.now;
        if let Some(j) = j {
            self.last_collision[j] = self.now;
        }
        if elastic && eps < 1.0 {
            self.counts.tc_elastic += 1;
            1.0
        } else {
            eps
        }
    }

    fn execute(&mut self, e: Event) {
        let i = e.i as usize;
        match e.kind {
            Kind::Pair => self.pair(i, e.j as usize),
            Kind::Plate => self.plate_hit(i, e.side),
            Kind::Wall => self.wall_hit(i, e.side),
            Kind::Cell => self.cross(i, e.side),
            Kind::PlateSearch => self.plate_search(i),
            Kind::Recheck => {
                self.bring(i);
                self.bump(i);
                self.predict(i, Predict::Everything);
            }
        }
    }

    fn pair(&mut self, i: usize, j: usize) {
        let (ri, vi) = self.bring(i);
        let (rj, vj) = self.bring(j);
        let dr = min_image(&self.geom, ri - rj);
        let dv = vi - vj;
        let eps = self.cfg.restitution;
        if hard::pair_velocity_change(dr, dv, eps).is_none() {
            // Parting already (to rounding): no collision; both re-predicted.
            self.bump_and_predict(&[i, j]);
            return;
        }
        let eps = self.restitution(eps, i, Some(j));
        let Some(dvi) = hard::pair_velocity_change(dr, dv, eps) else { return };
        self.s[i].v = vi + dvi;
        self.s[j].v = vj - dvi;
        let m = self.cfg.mass_kg;
        let dp = m * dvi;
        // ½ μ (1 − ε²) v_n², μ = m/2, with v_n = −2|Δv_i|/(1 + ε).
        let vn = 2.0 * dvi.length() / (1.0 + eps);
        self.state.dissipated_j += 0.25 * m * (1.0 - eps * eps) * vn * vn;
        let w = [dr.x * dp.x, dr.y * dp.y, dr.z * dp.z, dr.x * dp.y, dr.x * dp.z, dr.y * dp.z];
        for (s, x) in self.window.virial.iter_mut().zip(w) {
            *s += x;
        }
        share_along_segment(&self.bins, self.geom.periodic[0], rj.x, dr.x, [w[0], w[1], w[2]], &mut self.window.bins);
        self.counts.pair_collisions += 1;
        self.bump_and_predict(&[i, j]);
    }

    fn plate_hit(&mut self, i: usize, side: u8) {
        let (_, v) = self.bring(i);
        let Some(p) = self.plates else { return };
        let vp = p.plate_v(self.now);
        let closing = if side == 0 { v.z - vp < 0.0 } else { v.z - vp > 0.0 };
        if closing {
            let eps = self.restitution(self.cfg.wall_restitution, i, None);
            let vz = hard::wall_bounce(v.z, vp, eps);
            let m = self.cfg.mass_kg;
            let lost = 0.5 * m * (1.0 - eps * eps) * (v.z - vp) * (v.z - vp);
            self.state.dissipated_j += lost;
            self.state.injected_j += 0.5 * m * (vz * vz - v.z * v.z) + lost;
            self.s[i].v.z = vz;
            self.counts.plate_collisions += 1;
        }
        self.bump_and_predict(&[i]);
    }

    fn wall_hit(&mut self, i: usize, side: u8) {
        let (_, v) = self.bring(i);
        let (a, high) = ((side / 2) as usize, side % 2 == 1);
        let va = v[a];
        if (high && va > 0.0) || (!high && va < 0.0) {
            let eps = self.restitution(self.cfg.wall_restitution, i, None);
            let m = self.cfg.mass_kg;
            self.s[i].v[a] = -eps * va;
            self.state.dissipated_j += 0.5 * m * (1.0 - eps * eps) * va * va;
            if a == 0 {
                self.window.end_wall_impulse[usize::from(high)] += m * (1.0 + eps) * va.abs();
            }
            self.counts.wall_collisions += 1;
        }
        self.bump_and_predict(&[i]);
    }

    /// A sphere enters the next cell: its state is brought to now (its
    /// trajectory, and so its pending events, unchanged), and it is paired
    /// with the spheres of the cells that became adjacent.
    fn cross(&mut self, i: usize, side: u8) {
        self.bring(i);
        let (a, up) = ((side / 2) as usize, side % 2 == 1);
        let dir = if up { 1 } else { -1 };
        let from = self.cell[i];
        let mut o = [0; 3];
        o[a] = dir;
        let Some(to) = self.cells.offset(from, o) else {
            self.predict(i, Predict::CellOnly);
            return;
        };
        self.cells.remove(self.cells.linear(from), i as u32);
        self.cells.insert(self.cells.linear(to), i as u32);
        self.cell[i] = to;
        self.s[i].r = self.near_cell(i, self.s[i].r);
        self.counts.cell_crossings += 1;
        let mut layer = std::mem::take(&mut self.scratch);
        self.cells.new_layer(to, a, dir, &mut layer);
        self.predict_pairs(i, &layer);
        self.scratch = layer;
        self.predict(i, Predict::CellOnly);
    }

    /// Moves `k`'s event counter on: every event predicted with `k` so far
    /// is stale, and those filed under `k` are dropped at once.
    fn bump(&mut self, k: usize) {
        self.s[k].count = self.s[k].count.wrapping_add(1);
        self.queue.clear(k);
    }

    fn bump_and_predict(&mut self, who: &[usize]) {
        for &k in who {
            self.bump(k);
        }
        for &k in who {
            self.predict(k, Predict::Everything);
        }
    }
}

/// A sphere's delayed state: position, velocity and time of its last
/// event, and its event counter (stamped on its predicted events). One
/// 64-byte line, so that predicting a pair reads the partner in one miss.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Delayed {
    r: DVec3,
    v: DVec3,
    t: f64,
    count: u32,
}

/// A deferred plate search: the sphere's z and v_z at `t0` (its state
/// when predicted, which a cell crossing may rebase since), and its wall
/// hit, if any.
#[derive(Debug, Clone, Copy, Default)]
struct Plan {
    z: f64,
    vz: f64,
    t0: f64,
    wall: Option<(f64, Kind, u8)>,
}

/// What `predict` predicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Predict {
    Everything,
    CellOnly,
}

fn min_image(g: &Geometry, d: DVec3) -> DVec3 {
    DVec3::new(g.min_image(0, d.x), g.min_image(1, d.y), g.min_image(2, d.z))
}

/// Periodic coordinates back into [0, L).
fn wrap(g: &Geometry, mut r: DVec3) -> DVec3 {
    for a in 0..3 {
        if g.periodic[a] {
            let l = g.box_m[a];
            if r[a] >= l {
                r[a] -= l;
            } else if r[a] < 0.0 {
                r[a] += l;
            }
        }
    }
    r
}

#[cfg(test)]
mod tests;
