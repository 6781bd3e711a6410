//! The event engine's whole state, for checkpoints: the delayed states,
//! counters, cell lists and pending events, so that an engine restored
//! from a snapshot pops exactly the events the original would have, and a
//! resumed run is bit-identical to an uninterrupted one. Re-predicting
//! from a synchronised state instead would round differently.
//!
//! A snapshot is taken at an observation that ends a window (the window's
//! collisional sums are then empty, as the soft engine's checkpoints ask).

use super::queue::{Event, Kind};
use super::{Counts, Delayed, EventSim};
use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::state::SimState;
use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineState {
    /// Everyone at the observation (also what the observers saw).
    pub state: SimState,
    pub counts: Counts,
    pub now: f64,
    r: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    t: Vec<f64>,
    count: Vec<u32>,
    last_collision: Vec<f64>,
    next_boundary: Vec<f64>,
    cell: Vec<[usize; 3]>,
    members: Vec<Vec<u32>>,
    events: Vec<Event>,
    /// Unused (the queue needs no compaction); kept so that snapshots
    /// keep their layout.
    compact_at: usize,
}

impl EventSim {
    /// The state that determines the engine's future. Call at a window's
    /// end (after `take_window`); the window's sums are not kept.
    pub fn snapshot(&self) -> EngineState {
        EngineState {
            state: self.state.clone(),
            counts: self.counts,
            now: self.now,
            r: self.s.iter().map(|x| x.r.to_array()).collect(),
            v: self.s.iter().map(|x| x.v.to_array()).collect(),
            t: self.s.iter().map(|x| x.t).collect(),
            count: self.s.iter().map(|x| x.count).collect(),
            last_collision: self.last_collision.clone(),
            next_boundary: self.resolved_boundaries(),
            cell: self.cell.clone(),
            members: self.cells.lists(),
            events: self.pending_events(),
            compact_at: 0,
        }
    }

    /// The pending events, deferred plate searches run: a snapshot then
    /// needs no search plans, and the restored engine pops the same valid
    /// events (only its count of stale ones can differ, as it knows those
    /// spheres' boundary times sooner and so pushes fewer doomed pairs).
    fn pending_events(&self) -> Vec<Event> {
        let mut events = self.queue.events();
        for e in &mut events {
            if e.kind == Kind::PlateSearch {
                let (time_s, kind, side) = self.plate_event(&self.plans[e.i as usize]);
                *e = Event { time_s, kind, side, ..*e };
            }
        }
        events
    }

    /// `next_boundary` with the deferred searches' results.
    fn resolved_boundaries(&self) -> Vec<f64> {
        let mut nb = self.next_boundary.clone();
        for e in self.queue.events().iter().filter(|e| e.kind == Kind::PlateSearch) {
            nb[e.i as usize] = self.plate_event(&self.plans[e.i as usize]).0;
        }
        nb
    }

    /// The engine of `cfg` continued from snapshot `s`.
    pub fn from_snapshot(cfg: RunConfig, s: EngineState) -> Result<Self> {
        let n = cfg.n_particles;
        let bad = |what: &str| Error::config("checkpoint", format!("event engine state: {what}"));
        let lens = [s.r.len(), s.v.len(), s.t.len(), s.count.len(), s.last_collision.len(), s.next_boundary.len(), s.cell.len()];
        if lens.iter().any(|&l| l != n) || s.state.particles.len() != n {
            return Err(bad(&format!("arrays do not all have the config's {n} particles")));
        }
        // A fresh engine supplies everything derived from the config
        // (geometry, plates, bins, the cell grid's shape).
        let mut sim = Self::from_state(cfg, s.state.clone())?;
        if sim.cells.count() != s.members.len() || s.cell.iter().any(|c| (0..3).any(|a| c[a] >= sim.cells.n[a])) {
            return Err(bad("cell grid differs from the config's"));
        }
        if s.events.iter().any(|e| e.i as usize >= n || (e.j != u32::MAX && e.j as usize >= n)) {
            return Err(bad("an event names a particle past N"));
        }
        sim.state = s.state;
        sim.counts = s.counts;
        sim.now = s.now;
        sim.s = (0..n).map(|i| Delayed { r: DVec3::from_array(s.r[i]), v: DVec3::from_array(s.v[i]), t: s.t[i], count: s.count[i] }).collect();
        sim.last_collision = s.last_collision;
        sim.next_boundary = s.next_boundary;
        sim.cell = s.cell;
        sim.cells.set_lists(&s.members);
        sim.queue.replace(s.events);
        Ok(sim)
    }
}

impl EngineState {
    /// Compact binary form (postcard), as checkpoints store it.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        postcard::to_stdvec(self).map_err(|source| Error::Encode { what: "event engine state", source })
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        postcard::from_bytes(bytes).map_err(|e| Error::config("checkpoint", format!("malformed event engine state: {e}")))
    }
}
