//! The cell: box, boundaries per axis, and minimum-image distances.

use crate::config::{Boundary, RunConfig};

#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    pub box_m: [f64; 3],
    pub periodic: [bool; 3],
    /// Static soft walls at 0 and L along the axis.
    pub walls: [bool; 3],
    /// Vibrating plates along z.
    pub plates: bool,
    /// Per axis: L on periodic axes, 0 elsewhere (branch-free wrapping).
    wrap_len: [f64; 3],
    /// Per axis: L/2 on periodic axes, infinity elsewhere.
    image_half: [f64; 3],
}

impl Geometry {
    pub fn new(cfg: &RunConfig) -> Self {
        let b = cfg.boundaries;
        Geometry {
            box_m: cfg.box_m,
            periodic: b.map(|x| x == Boundary::Periodic),
            walls: b.map(|x| x == Boundary::Walls),
            plates: b[2] == Boundary::Plates,
            wrap_len: [0, 1, 2].map(|a| if b[a] == Boundary::Periodic { cfg.box_m[a] } else { 0.0 }),
            image_half: [0, 1, 2].map(|a| if b[a] == Boundary::Periodic { 0.5 * cfg.box_m[a] } else { f64::INFINITY }),
        }
    }

    /// A geometry without a config, for unit tests.
    #[cfg(test)]
    pub fn for_test(box_m: [f64; 3], periodic: [bool; 3], walls: [bool; 3], plates: bool) -> Self {
        Geometry {
            box_m,
            periodic,
            walls,
            plates,
            wrap_len: [0, 1, 2].map(|a| if periodic[a] { box_m[a] } else { 0.0 }),
            image_half: [0, 1, 2].map(|a| if periodic[a] { 0.5 * box_m[a] } else { f64::INFINITY }),
        }
    }

    /// Minimum image of a coordinate difference along `axis`. Positions are
    /// kept wrapped in [0, L), so one conditional shift suffices. Written as
    /// selects, without branches, so loops over particles vectorise; on a
    /// non-periodic axis the shift is 0 and never applies.
    #[inline(always)]
    pub fn min_image(&self, axis: usize, d: f64) -> f64 {
        let l = self.wrap_len[axis];
        let h = self.image_half[axis];
        let up = if d < -h { l } else { 0.0 };
        let down = if d > h { l } else { 0.0 };
        d + up - down
    }

    /// The separation r_i − r_j of two particles (minimum image on periodic
    /// axes) and its length, as `(dx² + dy²) + dz²` under the root: the
    /// operations of the contact search, so a pair it found in contact
    /// gets the same distance here, in the force pass and in the observers.
    #[inline(always)]
    pub fn separation(&self, ri: [f64; 3], rj: [f64; 3]) -> ([f64; 3], f64) {
        let dr = [0, 1, 2].map(|a| self.min_image(a, ri[a] - rj[a]));
        let dist = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
        (dr, dist)
    }

    /// (wrap length, image half-length) of an axis for hand-inlined loops:
    /// (L, L/2) on periodic axes, (0, ∞) elsewhere.
    #[inline(always)]
    pub fn axis_image(&self, axis: usize) -> (f64, f64) {
        (self.wrap_len[axis], self.image_half[axis])
    }

    /// Wraps a coordinate into [0, L) on a periodic axis (identity elsewhere).
    #[inline(always)]
    pub fn wrap(&self, axis: usize, x: f64) -> f64 {
        let l = self.wrap_len[axis];
        let up = if x < 0.0 { l } else { 0.0 };
        let down = if x >= l && l > 0.0 { l } else { 0.0 };
        x + up - down
    }
}
