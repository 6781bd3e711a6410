//! The cell: box, boundaries per axis, and minimum-image distances.

use crate::config::{Boundary, RunConfig};

#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    pub box_m: [f64; 3],
    pub half_box_m: [f64; 3],
    pub periodic: [bool; 3],
    /// Static soft walls at 0 and L along the axis.
    pub walls: [bool; 3],
    /// Vibrating plates along z.
    pub plates: bool,
}

impl Geometry {
    pub fn new(cfg: &RunConfig) -> Self {
        let b = cfg.boundaries;
        Geometry {
            box_m: cfg.box_m,
            half_box_m: cfg.box_m.map(|l| 0.5 * l),
            periodic: b.map(|x| x == Boundary::Periodic),
            walls: b.map(|x| x == Boundary::Walls),
            plates: b[2] == Boundary::Plates,
        }
    }

    /// Minimum image of a coordinate difference along `axis`. Positions are
    /// kept wrapped in [0, L), so one conditional shift suffices.
    #[inline(always)]
    pub fn min_image(&self, axis: usize, d: f64) -> f64 {
        if !self.periodic[axis] {
            return d;
        }
        let l = self.box_m[axis];
        let h = self.half_box_m[axis];
        if d > h {
            d - l
        } else if d < -h {
            d + l
        } else {
            d
        }
    }

    /// Wraps a coordinate into [0, L) on a periodic axis.
    #[inline(always)]
    pub fn wrap(&self, axis: usize, x: f64) -> f64 {
        if !self.periodic[axis] {
            return x;
        }
        let l = self.box_m[axis];
        if x >= l {
            x - l
        } else if x < 0.0 {
            x + l
        } else {
            x
        }
    }
}
