//! Prediction: the next events of one sphere, pushed onto the queue
//! stamped with the event counters of the spheres involved.

use super::queue::{Event, Kind};
use super::{Delayed, EventSim, Predict};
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
        let g = self.cfg.gravity_m_per_s2;
        let d = self.cfg.diameter_m;
        let Delayed { r: ri, v: vi, .. } = self.s[i];
        debug_assert_eq!(self.s[i].t, self.now);
        for &c in cells {
            for k in 0..self.cells.members[c].len() {
                let j = self.cells.members[c][k] as usize;
                if j == i {
                    continue;
                }
                let sj = &self.s[j];
                let (rj, vj) = hard::fly(sj.r, sj.v, self.now - sj.t, g);
                let dr = super::min_image(&self.geom, ri - rj);
                let Some(tau) = hard::pair_contact_time(dr, vi - vj, d) else { continue };
                if self.now + tau <= self.next_boundary[i].min(self.next_boundary[j]) {
                    let (a, b) = if i < j { (i, j) } else { (j, i) };
                    self.queue.push(Event {
                        time_s: self.now + tau,
                        kind: Kind::Pair,
                        side: 0,
                        i: a as u32,
                        j: b as u32,
                        count_i: self.s[a].count,
                        count_j: self.s[b].count,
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
    fn predict_boundaries(&mut self, i: usize) {
        let (r, v, now) = (self.s[i].r, self.s[i].v, self.now);
        let g = self.cfg.gravity_m_per_s2;
        let radius = 0.5 * self.cfg.diameter_m;
        let mut best: Option<(f64, Kind, u8)> = None;
        let mut consider = |t: f64, kind: Kind, side: u8| {
            if t.is_finite() && best.is_none_or(|b| t < b.0) {
                best = Some((t, kind, side));
            }
        };
        for a in 0..3 {
            if self.geom.walls[a] {
                let (lo, hi) = (radius, self.geom.box_m[a] - radius);
                let tau = if a == 2 { hard::falling_exit_time(r.z, v.z, g, lo, hi) } else { hard::linear_exit_time(r[a], v[a], lo, hi) };
                let rz = hard::fly(r, v, tau, g).0;
                let high = (rz[a] - lo).abs() > (rz[a] - hi).abs();
                consider(now + tau, Kind::Wall, 2 * a as u8 + u8::from(high));
            }
        }
        if let Some(p) = self.plates {
            let horizon = now + PLATE_HORIZON_S;
            // Neither plate can be touched before the sphere reaches the
            // band its plate sweeps: start each search there (a parabola,
            // exactly), which spares most iterations of the bracketing.
            let (reach_bottom, reach_top) = (p.amplitude_m + radius, p.gap_m - p.amplitude_m - radius);
            let to_bottom = if r.z <= reach_bottom { now } else { now + hard::falling_exit_time(r.z, v.z, g, reach_bottom, f64::INFINITY) };
            let to_top = if r.z >= reach_top { now } else { now + hard::falling_exit_time(r.z, v.z, g, f64::NEG_INFINITY, reach_top) };
            let bottom = hard::plate_contact_time(&p, Plate::Bottom, r.z, v.z, now, g, radius, to_bottom.min(horizon), horizon);
            let until = bottom.unwrap_or(horizon);
            let top = if to_top <= until { hard::plate_contact_time(&p, Plate::Top, r.z, v.z, now, g, radius, to_top, until) } else { None };
            match (bottom, top) {
                (_, Some(t)) => consider(t, Kind::Plate, 1),
                (Some(t), None) => consider(t, Kind::Plate, 0),
                (None, None) => consider(horizon, Kind::Recheck, 0),
            }
        }
        self.next_boundary[i] = f64::INFINITY;
        if let Some((t, kind, side)) = best {
            self.next_boundary[i] = t;
            self.push_single(i, t, kind, side);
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
