//! Phase 3, `neighbours`: when the Verlet lists are rebuilt, and the
//! rebuild. A list stays valid until some particle has moved more than half
//! the skin since it was built; a bound on that distance, widened by
//! dt |v|max at every drift, spares the exact comparison of positions on
//! most steps.

use super::geometry::Geometry;
use super::{Simulation, integrate, parallel, search};
use crate::error::{Error, Result};
use parallel::for_chunks;

/// `bound_m` widened by a drift of dt with speeds up to √v2_max, with
/// margins for rounding in the position update and in the exact test.
fn widened_bound(bound_m: f64, v2_max: f64, dt: f64, geom: &Geometry) -> f64 {
    let slack = 8.0 * f64::EPSILON * geom.box_m.iter().fold(0.0f64, |m, &l| m.max(l));
    bound_m + dt * v2_max.sqrt() * (1.0 + 1e-9) + slack
}

/// The neighbour test a chunk makes right after drifting, while its
/// positions are in cache: when its own bound (the bound so far widened by
/// its own fastest particle) passes half the skin, it compares its
/// positions with the reference ones, the exact test the next step's
/// neighbour phase would make.
pub(super) struct RebuildCheck<'a> {
    pub(super) bound_before_m: f64,
    pub(super) half_skin_m: f64,
    pub(super) dt: f64,
    pub(super) geom: &'a Geometry,
    /// Positions at the last build.
    pub(super) reference: [&'a [f64]; 3],
}

impl RebuildCheck<'_> {
    /// For chunk `r`, just drifted to `pos` with speeds up to √v2_max: its
    /// exact displacement where measured, its widened bound elsewhere, and
    /// whether a particle moved past half the skin.
    pub(super) fn after_drift(&self, r: std::ops::Range<usize>, pos: [&[f64]; 3], v2_max: f64) -> (f64, bool) {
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

impl Simulation {
    /// No particle moved further than dt |v|max in the drift just done. The
    /// margins cover rounding in the position update and in the exact test.
    pub(super) fn widen_displacement_bound(&mut self, v2_max: f64) {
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
    pub(super) fn restore_neighbour_list(&mut self, [rx, ry, rz]: [&[f64]; 3]) -> Result<()> {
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

    pub(super) fn rebuild_neighbours_if_needed(&mut self) {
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
}
