//! Invariant check of the event engine, for tests and debugging: at an
//! observation no two spheres overlap and none is past a plate or a wall.
//! A missed collision (two spheres passing through each other) conserves
//! energy and momentum, so no energy balance can see it; this can.

use super::EventSim;
use glam::DVec3;

/// Relative overlap tolerated (rounding of the contact time and of the
/// free flight): |r_ij| ≥ d (1 − `OVERLAP_TOLERANCE`).
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

/// What `EventSim::violations` found at the last observation.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Violations {
    /// Pairs closer than d (1 − 1e-9).
    pub overlaps: u64,
    /// Largest overlap found, as a fraction of d (0 if none).
    pub worst_overlap_d: f64,
    /// Spheres whose surface is past a plate or a static wall by more than
    /// 1e-9 d.
    pub outside: u64,
    /// Largest such penetration, as a fraction of d.
    pub worst_outside_d: f64,
}

impl Violations {
    pub fn is_clean(&self) -> bool {
        self.overlaps == 0 && self.outside == 0
    }
}

impl EventSim {
    /// Overlaps and boundary violations in `state.particles` (everyone at
    /// the last observation, `time_s()`). All pairs are checked (O(N²)):
    /// a check must not share the cell list it is meant to check.
    pub fn violations(&self) -> Violations {
        let p = &self.state.particles;
        let n = p.len();
        let d = self.cfg.diameter_m;
        let r: Vec<DVec3> = (0..n).map(|i| DVec3::new(p.x[i], p.y[i], p.z[i])).collect();
        let mut out = Violations::default();
        let min2 = (d * (1.0 - OVERLAP_TOLERANCE)).powi(2);
        for i in 0..n {
            for j in i + 1..n {
                let dr = super::min_image(&self.geom, r[i] - r[j]);
                let s2 = dr.length_squared();
                if s2 < min2 {
                    out.overlaps += 1;
                    out.worst_overlap_d = out.worst_overlap_d.max(1.0 - s2.sqrt() / d);
                }
            }
        }
        let mut outside = |depth_m: f64| {
            if depth_m > OVERLAP_TOLERANCE * d {
                out.outside += 1;
                out.worst_outside_d = out.worst_outside_d.max(depth_m / d);
            }
        };
        let radius = 0.5 * d;
        let t = self.time_s();
        for x in &r {
            for a in 0..3 {
                if self.geom.walls[a] {
                    outside(radius - x[a]);
                    outside(x[a] + radius - self.geom.box_m[a]);
                }
            }
            if let Some(pl) = self.plates {
                let bottom = pl.plate_z(t);
                outside(bottom - (x.z - radius));
                outside(x.z + radius - (bottom + pl.gap_m));
            }
        }
        out
    }
}
