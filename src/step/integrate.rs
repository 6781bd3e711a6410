//! Velocity Verlet, split into its two half kicks, with a predicted velocity
//! for the velocity-dependent dashpot (Groot & Warren's modified velocity
//! Verlet with λ = 1): forces at t + dt see v(t) + dt a(t) rather than the
//! half-step velocity. With the half-step velocity (as LAMMPS does) the
//! dashpot lags by dt/2, a first-order error in ε (−8.7e-4 at ε = 0.65,
//! t_c/dt = 50); with the prediction the error is second order (−4.4e-4,
//! and 4× smaller for every halving of dt).

use super::geometry::Geometry;
use std::ops::Range;

/// Arrays the first half (kick + drift) updates, for one chunk.
pub struct KickDrift<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub vz: &'a mut [f64],
    pub px: &'a mut [f64],
    pub py: &'a mut [f64],
    pub pz: &'a mut [f64],
}

/// v += F dt / 2m; x += v dt; wrap periodic axes; predicted velocity
/// v + F dt / 2m for the dashpots. Returns the largest squared
/// displacement since the last neighbour build. `d2` is chunk scratch.
#[allow(clippy::too_many_arguments)]
pub fn kick_drift_chunk(
    s: KickDrift,
    f: [&[f64]; 3],
    reference: [&[f64]; 3],
    range: Range<usize>,
    half_dt_over_m: f64,
    dt: f64,
    geom: &Geometry,
    d2: &mut [f64],
) -> f64 {
    let KickDrift { x, y, z, vx, vy, vz, px, py, pz } = s;
    let axes = [(x, vx, px), (y, vy, py), (z, vz, pz)];
    for (a, (pos, vel, pred)) in axes.into_iter().enumerate() {
        let (l, half) = geom.axis_image(a);
        kick_drift_axis(pos, vel, pred, &f[a][range.clone()], &reference[a][range.clone()], d2, a == 0, half_dt_over_m, dt, l, half);
    }
    // A select, not f64::max, so the loop vectorises; non-finite states are
    // caught by the observers within observe_every_steps.
    d2.iter().fold(0.0_f64, |m, &d| if d > m { d } else { m })
}

/// One axis of `kick_drift_chunk`. Separate slice arguments tell the
/// compiler they do not alias, and the loop vectorises.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn kick_drift_axis(
    pos: &mut [f64],
    vel: &mut [f64],
    pred: &mut [f64],
    f: &[f64],
    reference: &[f64],
    d2: &mut [f64],
    first: bool,
    h: f64,
    dt: f64,
    wrap_len: f64,
    image_half: f64,
) {
    let n = pos.len();
    let (vel, pred, f, reference, d2) = (&mut vel[..n], &mut pred[..n], &f[..n], &reference[..n], &mut d2[..n]);
    for k in 0..n {
        let v = vel[k] + h * f[k];
        vel[k] = v;
        pred[k] = v + h * f[k];
        let x = pos[k] + dt * v;
        let x = x + if x < 0.0 { wrap_len } else { 0.0 } - if x >= wrap_len && wrap_len > 0.0 { wrap_len } else { 0.0 };
        pos[k] = x;
        let d = x - reference[k];
        let d = d + if d < -image_half { wrap_len } else { 0.0 } - if d > image_half { wrap_len } else { 0.0 };
        d2[k] = if first { d * d } else { d2[k] + d * d };
    }
}

/// v += F dt / 2m for one chunk.
pub fn kick_chunk(v: [&mut [f64]; 3], f: [&[f64]; 3], half_dt_over_m: f64) {
    let [vx, vy, vz] = v;
    let n = vx.len();
    let (vy, vz, fx, fy, fz) = (&mut vy[..n], &mut vz[..n], &f[0][..n], &f[1][..n], &f[2][..n]);
    let f = [fx, fy, fz];
    for k in 0..n {
        vx[k] += half_dt_over_m * f[0][k];
        vy[k] += half_dt_over_m * f[1][k];
        vz[k] += half_dt_over_m * f[2][k];
    }
}
