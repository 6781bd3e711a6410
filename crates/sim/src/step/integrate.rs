//! Velocity Verlet, split into its two half kicks, with a predicted velocity
//! for the velocity-dependent dashpot (Groot & Warren's modified velocity
//! Verlet with λ = 1): forces at t + dt see v(t) + dt a(t) rather than the
//! half-step velocity. With the half-step velocity (as LAMMPS does) the
//! dashpot lags by dt/2, a first-order error in ε (−8.7e-4 at ε = 0.65,
//! t_c/dt = 50); with the prediction the error is second order (−4.4e-4,
//! and 4× smaller for every halving of dt).

use super::geometry::Geometry;
use multiversion::multiversion;
use std::ops::Range;

/// Arrays the first half (kick + drift) updates, for one chunk.
pub struct KickDrift<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub vz: &'a mut [f64],
}

/// v += F dt / 2m; x += v dt; wrap periodic axes, for one chunk (the
/// slices are the chunk's own). (The dashpots' predicted velocity
/// v + F dt / 2m is formed where a contact needs it, in `forces`.)
/// Returns the largest |v|² of the chunk after the kick, which bounds how
/// far any particle moved in this step (see `Simulation::kick_drift`).
///
/// With `pending`, the last step's second half kick (with the same forces) is
/// applied first: v + h F + h F, as two separate additions.
pub fn kick_drift_chunk(s: KickDrift, f: [&[f64]; 3], half_dt_over_m: f64, dt: f64, geom: &Geometry, pending: bool) -> f64 {
    let KickDrift { x, y, z, vx, vy, vz } = s;
    // One instance per combination, so that non-periodic axes carry no
    // wrapping code at all.
    let run = match (pending, geom.periodic) {
        (false, [false, false, false]) => kick_drift_loop::<false, false, false, false>,
        (false, [false, false, true]) => kick_drift_loop::<false, false, false, true>,
        (false, [false, true, false]) => kick_drift_loop::<false, false, true, false>,
        (false, [false, true, true]) => kick_drift_loop::<false, false, true, true>,
        (false, [true, false, false]) => kick_drift_loop::<false, true, false, false>,
        (false, [true, false, true]) => kick_drift_loop::<false, true, false, true>,
        (false, [true, true, false]) => kick_drift_loop::<false, true, true, false>,
        (false, [true, true, true]) => kick_drift_loop::<false, true, true, true>,
        (true, [false, false, false]) => kick_drift_loop::<true, false, false, false>,
        (true, [false, false, true]) => kick_drift_loop::<true, false, false, true>,
        (true, [false, true, false]) => kick_drift_loop::<true, false, true, false>,
        (true, [false, true, true]) => kick_drift_loop::<true, false, true, true>,
        (true, [true, false, false]) => kick_drift_loop::<true, true, false, false>,
        (true, [true, false, true]) => kick_drift_loop::<true, true, false, true>,
        (true, [true, true, false]) => kick_drift_loop::<true, true, true, false>,
        (true, [true, true, true]) => kick_drift_loop::<true, true, true, true>,
    };
    run([x, y, z], [vx, vy, vz], f, half_dt_over_m, dt, [geom.axis_image(0), geom.axis_image(1), geom.axis_image(2)])
}

/// The loop of `kick_drift_chunk`. Every array is its own argument, so the
/// compiler knows they do not alias, and the loop vectorises; it is also
/// compiled for AVX2 and picked at run time (the same IEEE operations, so
/// the same bits: only the vector width differs, and Rust never contracts
/// to FMA).
#[multiversion(targets("x86_64+avx2"))]
fn kick_drift_loop<const PENDING: bool, const PX: bool, const PY: bool, const PZ: bool>(
    [x, y, z]: [&mut [f64]; 3],
    [vx, vy, vz]: [&mut [f64]; 3],
    [fx, fy, fz]: [&[f64]; 3],
    h: f64,
    dt: f64,
    image: [(f64, f64); 3],
) -> f64 {
    let n = x.len();
    let (y, z, vx, vy, vz) = (&mut y[..n], &mut z[..n], &mut vx[..n], &mut vy[..n], &mut vz[..n]);
    let (fx, fy, fz) = (&fx[..n], &fy[..n], &fz[..n]);
    #[inline(always)]
    fn axis<const PENDING: bool, const PERIODIC: bool>(pos: &mut f64, vel: &mut f64, f: f64, h: f64, dt: f64, l: f64) -> f64 {
        let v = if PENDING { *vel + h * f } else { *vel };
        let v = v + h * f;
        *vel = v;
        let x = *pos + dt * v;
        // Geometry::wrap, with the shift known to be L here.
        *pos = if PERIODIC { x + if x < 0.0 { l } else { 0.0 } - if x >= l { l } else { 0.0 } } else { x };
        v
    }
    // The maximum is taken over the bit patterns: for non-negative doubles
    // they order as the values do, and an integer maximum vectorises where a
    // floating-point one does not. (A NaN, depending on its sign bit, either
    // forces the exact test or is ignored, as the exact test ignores it;
    // non-finite states are caught by the observers.)
    let mut v2_max_bits = 0i64;
    for k in 0..n {
        let ux = axis::<PENDING, PX>(&mut x[k], &mut vx[k], fx[k], h, dt, image[0].0);
        let uy = axis::<PENDING, PY>(&mut y[k], &mut vy[k], fy[k], h, dt, image[1].0);
        let uz = axis::<PENDING, PZ>(&mut z[k], &mut vz[k], fz[k], h, dt, image[2].0);
        let v2 = ux * ux + uy * uy + uz * uz;
        v2_max_bits = v2_max_bits.max(v2.to_bits() as i64);
    }
    f64::from_bits(v2_max_bits as u64)
}

/// The largest squared minimum-image distance of a chunk's particles from
/// their positions at the last neighbour build: the exact rebuild test.
pub fn max_displacement2(pos: [&[f64]; 3], reference: [&[f64]; 3], range: Range<usize>, geom: &Geometry) -> f64 {
    let mut d2_max = 0.0f64;
    for k in range {
        let mut d2 = 0.0;
        for a in 0..3 {
            let d = geom.min_image(a, pos[a][k] - reference[a][k]);
            d2 += d * d;
        }
        d2_max = if d2 > d2_max { d2 } else { d2_max };
    }
    d2_max
}
