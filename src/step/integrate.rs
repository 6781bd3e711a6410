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
/// displacement since the last neighbour build.
#[allow(clippy::too_many_arguments)]
pub fn kick_drift_chunk(
    s: KickDrift,
    f: [&[f64]; 3],
    reference: [&[f64]; 3],
    range: Range<usize>,
    half_dt_over_m: f64,
    dt: f64,
    geom: &Geometry,
) -> f64 {
    let mut max_d2 = 0.0_f64;
    let base = range.start;
    for i in range {
        let k = i - base;
        s.vx[k] += half_dt_over_m * f[0][i];
        s.vy[k] += half_dt_over_m * f[1][i];
        s.vz[k] += half_dt_over_m * f[2][i];
        s.px[k] = s.vx[k] + half_dt_over_m * f[0][i];
        s.py[k] = s.vy[k] + half_dt_over_m * f[1][i];
        s.pz[k] = s.vz[k] + half_dt_over_m * f[2][i];
        s.x[k] = geom.wrap(0, s.x[k] + dt * s.vx[k]);
        s.y[k] = geom.wrap(1, s.y[k] + dt * s.vy[k]);
        s.z[k] = geom.wrap(2, s.z[k] + dt * s.vz[k]);
        let dx = geom.min_image(0, s.x[k] - reference[0][i]);
        let dy = geom.min_image(1, s.y[k] - reference[1][i]);
        let dz = geom.min_image(2, s.z[k] - reference[2][i]);
        let d2 = dx * dx + dy * dy + dz * dz;
        // Written so that a NaN displacement propagates and forces a rebuild.
        max_d2 = if d2 > max_d2 || d2.is_nan() { d2 } else { max_d2 };
    }
    max_d2
}

/// v += F dt / 2m for one chunk.
pub fn kick_chunk(v: [&mut [f64]; 3], f: [&[f64]; 3], half_dt_over_m: f64) {
    let [vx, vy, vz] = v;
    for k in 0..vx.len() {
        vx[k] += half_dt_over_m * f[0][k];
        vy[k] += half_dt_over_m * f[1][k];
        vz[k] += half_dt_over_m * f[2][k];
    }
}
