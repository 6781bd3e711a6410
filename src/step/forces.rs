//! The force pass: pair contacts from the neighbour list, gravity, plates and
//! end walls, for one chunk of particles. Also accumulates the power injected
//! by the plates and dissipated in contacts, for the energy budget.

use super::geometry::Geometry;
use super::neighbours::ChunkRows;
use crate::physics::contact::{ContactCoeffs, dissipated_power, normal_force_stepped};
use crate::physics::PlateState;
use std::ops::Range;

/// Everything a force pass reads.
pub struct ForceInputs<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub vz: &'a [f64],
    pub geom: &'a Geometry,
    pub pair: ContactCoeffs,
    pub wall: ContactCoeffs,
    pub plate: PlateState,
    pub diameter_m: f64,
    pub weight_n: f64,
    pub dt_s: f64,
}

/// Per-chunk sums of one force pass, reduced in chunk order.
#[derive(Debug, Clone, Copy, Default)]
pub struct ForceTotals {
    /// Power put in by the plates, W.
    pub injected_w: f64,
    /// Power dissipated in pair and wall contacts, W.
    pub dissipated_w: f64,
    /// Normal force on the low-x and high-x end walls, N.
    pub end_wall_low_n: f64,
    pub end_wall_high_n: f64,
    /// Largest overlap of any contact, m.
    pub max_overlap_m: f64,
    /// Directed pair contacts (each pair counted from both sides).
    pub pair_contacts_directed: u64,
}

impl ForceTotals {
    pub fn add(&mut self, o: &ForceTotals) {
        self.injected_w += o.injected_w;
        self.dissipated_w += o.dissipated_w;
        self.end_wall_low_n += o.end_wall_low_n;
        self.end_wall_high_n += o.end_wall_high_n;
        self.max_overlap_m = self.max_overlap_m.max(o.max_overlap_m);
        self.pair_contacts_directed += o.pair_contacts_directed;
    }
}

/// Wall contact at overlap `xi` closing at rate `xi_dot`: returns the force
/// magnitude and adds its dissipation and overlap to `t`.
#[inline(always)]
fn wall_contact(xi: f64, xi_dot: f64, dt: f64, c: &ContactCoeffs, t: &mut ForceTotals) -> f64 {
    let f = normal_force_stepped(xi, xi_dot, dt, c);
    t.dissipated_w += dissipated_power(xi, xi_dot, f, c);
    t.max_overlap_m = t.max_overlap_m.max(xi);
    f
}

/// Static walls at 0 and L along one axis: returns the force along the axis
/// and adds end-wall forces (x only) to the totals.
#[inline(always)]
fn static_walls(pos: f64, vel: f64, len: f64, r: f64, dt: f64, c: &ContactCoeffs, end_walls: bool, t: &mut ForceTotals) -> f64 {
    let mut push = 0.0;
    let lo = r - pos;
    if lo > 0.0 {
        let f = wall_contact(lo, -vel, dt, c, t);
        push += f;
        if end_walls {
            t.end_wall_low_n += f;
        }
    }
    let hi = r - (len - pos);
    if hi > 0.0 {
        let f = wall_contact(hi, vel, dt, c, t);
        push -= f;
        if end_walls {
            t.end_wall_high_n += f;
        }
    }
    push
}

/// Computes the total force on each particle of `range` into `fx, fy, fz`
/// (local to the range).
pub fn force_chunk(
    inp: &ForceInputs,
    rows: &ChunkRows,
    range: Range<usize>,
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
) -> ForceTotals {
    let g = inp.geom;
    let d = inp.diameter_m;
    let r = 0.5 * d;
    let d2 = d * d;
    let dt = inp.dt_s;
    let mut t = ForceTotals::default();
    let (x, y, z, vx, vy, vz) = (inp.x, inp.y, inp.z, inp.vx, inp.vy, inp.vz);
    let n_all = x.len();
    assert!(y.len() == n_all && z.len() == n_all && vx.len() == n_all && vy.len() == n_all && vz.len() == n_all);
    let n = range.len();
    let (fx, fy, fz) = (&mut fx[..n], &mut fy[..n], &mut fz[..n]);
    let offsets = &rows.offsets[..n + 1];
    let idx = &rows.idx[..];
    let (lx, hx) = g.axis_image(0);
    let (ly, hy) = g.axis_image(1);
    let (lz, hz) = g.axis_image(2);
    let image = |dd: f64, l: f64, h: f64| dd + if dd < -h { l } else { 0.0 } - if dd > h { l } else { 0.0 };
    for k in 0..n {
        let i = range.start + k;
        let (xi, yi, zi) = (x[i], y[i], z[i]);
        let (vxi, vyi, vzi) = (vx[i], vy[i], vz[i]);
        let (mut ax, mut ay, mut az) = (0.0, 0.0, -inp.weight_n);
        for &j in &idx[offsets[k] as usize..offsets[k + 1] as usize] {
            let j = j as usize;
            debug_assert!(j < n_all);
            // SAFETY: neighbour lists only hold indices < n_all (built from
            // these arrays), and all six arrays have n_all elements.
            let (xj, yj, zj) = unsafe { (*x.get_unchecked(j), *y.get_unchecked(j), *z.get_unchecked(j)) };
            let dx = image(xi - xj, lx, hx);
            let dy = image(yi - yj, ly, hy);
            let dz = image(zi - zj, lz, hz);
            let r2 = dx * dx + dy * dy + dz * dz;
            if r2 < d2 {
                let (vxj, vyj, vzj) = unsafe { (*vx.get_unchecked(j), *vy.get_unchecked(j), *vz.get_unchecked(j)) };
                let dist = r2.sqrt();
                let inv = 1.0 / dist;
                let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv);
                let xi_ov = d - dist;
                // Overlap grows while the spheres approach: ξ̇ = −(v_i − v_j)·n.
                let xi_dot = -((vxi - vxj) * nx + (vyi - vyj) * ny + (vzi - vzj) * nz);
                let f = normal_force_stepped(xi_ov, xi_dot, dt, &inp.pair);
                ax += f * nx;
                ay += f * ny;
                az += f * nz;
                // Each pair is visited from both sides: count half here.
                t.dissipated_w += 0.5 * dissipated_power(xi_ov, xi_dot, f, &inp.pair);
                t.max_overlap_m = t.max_overlap_m.max(xi_ov);
                t.pair_contacts_directed += 1;
            }
        }
        if g.plates {
            let bottom = inp.plate.z_m;
            let top = bottom + g.box_m[2];
            let vp = inp.plate.v_m_per_s;
            let ov = r - (zi - bottom);
            if ov > 0.0 {
                let f = wall_contact(ov, vp - vzi, dt, &inp.wall, &mut t);
                az += f;
                t.injected_w += f * vp;
            }
            let ov = r - (top - zi);
            if ov > 0.0 {
                let f = wall_contact(ov, vzi - vp, dt, &inp.wall, &mut t);
                az -= f;
                t.injected_w -= f * vp;
            }
        }
        if g.walls[0] {
            ax += static_walls(xi, vxi, g.box_m[0], r, dt, &inp.wall, true, &mut t);
        }
        if g.walls[1] {
            ay += static_walls(yi, vyi, g.box_m[1], r, dt, &inp.wall, false, &mut t);
        }
        if g.walls[2] {
            az += static_walls(zi, vzi, g.box_m[2], r, dt, &inp.wall, false, &mut t);
        }
        fx[k] = ax;
        fy[k] = ay;
        fz[k] = az;
    }
    t
}
