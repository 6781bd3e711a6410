//! Prediction: the next events of one sphere, pushed onto the queue
//! stamped with the event counters of the spheres involved.

use super::queue::{Event, Kind};
use super::{Delayed, EventSim, Plan, Predict};
use crate::physics::hard::{self, Plate};
use glam::DVec3;

/// How far ahead a plate search looks before scheduling a recheck, s.
const PLATE_HORIZON_S: f64 = 1.0;

impl EventSim {
    /// Pushes the next events of sphere `i`, whose delayed state is at now.
    pub(super) fn predict(&mut self, i: usize, what: Predict) {
        if what == Predict::Everything {
            // Boundaries first: their time bounds the pair events worth pushing.
            self.predict_boundaries(i);
            let mut block = std::mem::take(&mut self.scratch);
            self.cells.block(self.cell[i], &mut block);
            self.predict_pairs(i, &block);
            self.scratch = block;
        }
        self.predict_cell_exit(i);
    }

    /// Pair events of `i` with every sphere in `cells`.
    pub(super) fn predict_pairs(&mut self, i: usize, cells: &[usize]) {
        // Fields borrowed apart, so that the loop keeps them in registers
        // while it pushes.
        let EventSim { s, cells: grid, queue, geom, next_boundary, cfg, now, .. } = self;
        let (g, d, now) = (cfg.gravity_m_per_s2, cfg.diameter_m, *now);
        let Delayed { r: ri, v: vi, .. } = s[i];
        debug_assert_eq!(s[i].t, now);
        let bound_i = next_boundary[i];
        for &c in cells {
            for &j in grid.members(c) {
                let j = j as usize;
                if j == i {
                    continue;
                }
                let sj = &s[j];
                let (rj, vj) = hard::fly(sj.r, sj.v, now - sj.t, g);
                let dr = super::min_image(geom, ri - rj);
                let Some(tau) = hard::pair_contact_time(dr, vi - vj, d) else { continue };
                if now + tau <= bound_i.min(next_boundary[j]) {
                    let (a, b) = if i < j { (i, j) } else { (j, i) };
                    queue.push(Event {
                        time_s: now + tau,
                        kind: Kind::Pair,
                        side: 0,
                        i: a as u32,
                        j: b as u32,
                        count_i: s[a].count,
                        count_j: s[b].count,
                    });
                }
            }
        }
    }

    fn push_single(&mut self, i: usize, time_s: f64, kind: Kind, side: u8) {
        self.queue.push(Event { time_s, kind, side, i: i as u32, j: u32::MAX, count_i: self.s[i].count, count_j: 0 });
    }

    /// The earliest plate or wall hit of `i` (only the earliest: any later
    /// one would be stale by then).
    ///
    /// A plate search (bracketing, a sin and cos per step) is needed only
    /// once the sphere can reach a plate's band. Until then it is deferred:
    /// a [`Kind::PlateSearch`] event at the band's entry runs it from the
    /// state kept here (`plans`), so it finds bit for bit the hit an
    /// immediate search would have, and most spheres collide with another
    /// before they get there. The pending boundary time is then bounded
    /// only by the walls, which lets through pair events the hit would
    /// have made stale: harmless, as the hit still makes them stale.
    fn predict_boundaries(&mut self, i: usize) {
        let (r, v, now) = (self.s[i].r, self.s[i].v, self.now);
        let wall = self.earliest_wall(r, v, now);
        let mut best = wall;
        if self.plates.is_some() {
            let plan = Plan { z: r.z, vz: v.z, t0: now, wall };
            let start = self.search_start(&plan);
            if wall.is_none_or(|w| start <= w.0) {
                if start > now {
                    self.plans[i] = plan;
                    self.next_boundary[i] = wall.map_or(f64::INFINITY, |w| w.0);
                    self.push_single(i, start, Kind::PlateSearch, 0);
                    return;
                }
                best = Some(self.plate_event(&plan));
            }
            // Else the wall comes before the plate band, so before any hit.
        }
        self.next_boundary[i] = f64::INFINITY;
        if let Some((t, kind, side)) = best {
            self.next_boundary[i] = t;
            self.push_single(i, t, kind, side);
        }
    }

    /// A deferred plate search is due: push the boundary event it finds.
    pub(super) fn plate_search(&mut self, i: usize) {
        let (t, kind, side) = self.plate_event(&self.plans[i]);
        self.next_boundary[i] = t;
        self.push_single(i, t, kind, side);
    }

    /// The earliest static-wall hit of a sphere at (r, v) at `now`.
    fn earliest_wall(&self, r: DVec3, v: DVec3, now: f64) -> Option<(f64, Kind, u8)> {
        let g = self.cfg.gravity_m_per_s2;
        let radius = 0.5 * self.cfg.diameter_m;
        let mut best: Option<(f64, Kind, u8)> = None;
        for a in 0..3 {
            if self.geom.walls[a] {
                let (lo, hi) = (radius, self.geom.box_m[a] - radius);
                let tau = if a == 2 { hard::falling_exit_time(r.z, v.z, g, lo, hi) } else { hard::linear_exit_time(r[a], v[a], lo, hi) };
                let rz = hard::fly(r, v, tau, g).0;
                let high = (rz[a] - lo).abs() > (rz[a] - hi).abs();
                let t = now + tau;
                if t.is_finite() && best.is_none_or(|b| t < b.0) {
                    best = Some((t, Kind::Wall, 2 * a as u8 + u8::from(high)));
                }
            }
        }
        best
    }

    /// When the sphere of `plan` enters the band the bottom plate sweeps
    /// and when the lid's (at `t0` if inside), computed exactly from the
    /// parabola: neither plate can be touched before.
    fn band_entries(&self, plan: &Plan) -> (f64, f64) {
        let p = self.plates.expect("plates");
        let (g, radius) = (self.cfg.gravity_m_per_s2, 0.5 * self.cfg.diameter_m);
        let (z, vz, now) = (plan.z, plan.vz, plan.t0);
        let (reach_bottom, reach_top) = (p.amplitude_m + radius, p.gap_m - p.amplitude_m - radius);
        let to_bottom = if z <= reach_bottom { now } else { now + hard::falling_exit_time(z, vz, g, reach_bottom, f64::INFINITY) };
        let to_top = if z >= reach_top { now } else { now + hard::falling_exit_time(z, vz, g, f64::NEG_INFINITY, reach_top) };
        (to_bottom, to_top)
    }

    /// No boundary event of `plan` can come before this.
    fn search_start(&self, plan: &Plan) -> f64 {
        let (to_bottom, to_top) = self.band_entries(plan);
        to_bottom.min(to_top).min(plan.t0 + PLATE_HORIZON_S)
    }

    /// The earliest boundary event of `plan`: its wall hit, a plate hit
    /// found by the bracketing, or a recheck at the horizon.
    pub(super) fn plate_event(&self, plan: &Plan) -> (f64, Kind, u8) {
        let p = self.plates.expect("plates");
        let (g, radius) = (self.cfg.gravity_m_per_s2, 0.5 * self.cfg.diameter_m);
        let (z, vz, now) = (plan.z, plan.vz, plan.t0);
        let horizon = now + PLATE_HORIZON_S;
        let (to_bottom, to_top) = self.band_entries(plan);
        let bottom = hard::plate_contact_time(&p, Plate::Bottom, z, vz, now, g, radius, to_bottom.min(horizon), horizon);
        let until = bottom.unwrap_or(horizon);
        let top = if to_top <= until { hard::plate_contact_time(&p, Plate::Top, z, vz, now, g, radius, to_top, until) } else { None };
        let plate = match (bottom, top) {
            (_, Some(t)) => (t, Kind::Plate, 1),
            (Some(t), None) => (t, Kind::Plate, 0),
            (None, None) => (horizon, Kind::Recheck, 0),
        };
        // The wall wins ties, as it is considered first.
        match plan.wall {
            Some(w) if !(plate.0 < w.0) => w,
            _ => plate,
        }
    }

    /// When `i` leaves its cell, and through which face.
    fn predict_cell_exit(&mut self, i: usize) {
        let (r, v, c) = (self.s[i].r, self.s[i].v, self.cell[i]);
        let g = self.cfg.gravity_m_per_s2;
        let mut best = (f64::INFINITY, 0u8);
        for a in 0..3 {
            let (lo, hi) = self.cells.bounds(c, a);
            let tau = if a == 2 { hard::falling_exit_time(r.z, v.z, g, lo, hi) } else { hard::linear_exit_time(r[a], v[a], lo, hi) };
            if tau < best.0 {
                let end: DVec3 = hard::fly(r, v, tau, g).1;
                best = (tau, 2 * a as u8 + u8::from(end[a] > 0.0));
            }
        }
        if best.0.is_finite() {
            self.push_single(i, self.now + best.0, Kind::Cell, best.1);
        }
    }
}
