//! The small conversions of the viewer messages: timestamps, poses,
//! colours, and the fixed16 grid of /points.

use crate::config::RunConfig;
use crate::schema::foxglove as fg;
/// Header timestamp of a simulated time, counted from `origin_ns` (the
/// run's `--start-time`, 0 without one).
pub fn timestamp(time_s: f64, origin_ns: u64) -> prost_types::Timestamp {
    let ns = crate::record::log_time_ns(time_s).saturating_add(origin_ns);
    prost_types::Timestamp { seconds: (ns / 1_000_000_000) as i64, nanos: (ns % 1_000_000_000) as i32 }
}

pub(super) fn identity() -> fg::Quaternion {
    fg::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
}

pub(super) fn pose(x: f64, y: f64, z: f64) -> fg::Pose {
    fg::Pose { position: Some(fg::Vector3 { x, y, z }), orientation: Some(identity()) }
}

pub(super) fn rgba(r: f64, g: f64, b: f64, a: f64) -> fg::Color {
    fg::Color { r, g, b, a }
}

/// Turbo, as Lichtblick's and Foxglove's 3D panel compute it for a point
/// cloud's colour map (the polynomial fit of Mikhailov's map, input mapped
/// to [0.01, 1]): the /scene spheres then match /points coloured by the
/// same field on the same range. Dark blue at 0, through green, to dark red at 1.
pub fn turbo(u: f64) -> fg::Color {
    const R: [f64; 6] = [0.13572138, 4.6153926, -42.66032258, 132.13108234, -152.94239396, 59.28637943];
    const G: [f64; 6] = [0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604];
    const B: [f64; 6] = [0.1066733, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973];
    let u = if u.is_finite() { u.clamp(0.0, 1.0) } else { 0.0 };
    let t = u * 0.99 + 0.01;
    let pw = [1.0, t, t * t, t * t * t, t * t * t * t, t * t * t * t * t];
    let dot = |k: &[f64; 6]| k.iter().zip(&pw).map(|(a, b)| a * b).sum::<f64>().clamp(0.0, 1.0);
    rgba(dot(&R), dot(&G), dot(&B), 1.0)
}

/// `x` on the grid of step `step` (exact for a power-of-two step).
pub fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

/// The power-of-two step that puts at most 65535 steps across `range`: a
/// 16-bit fixed point, at most 2x finer than needed, whose values (integer
/// multiples of the step, below 2^17 of them) float32 stores exactly.
pub fn fixed16_step(range: f64) -> f64 {
    2f64.powi((range.max(f64::MIN_POSITIVE) / 65535.0).log2().ceil() as i32)
}

/// fixed16 steps per axis: the cell plus a diameter on each side (soft walls
/// let centres out by an overlap), plus the drive amplitude along z.
pub fn fixed16_steps(cfg: &RunConfig) -> [f64; 3] {
    let d = cfg.diameter_m;
    let a = cfg.drive.map_or(0.0, |dr| dr.amplitude_m);
    let [lx, ly, lz] = cfg.box_m;
    [fixed16_step(lx + 2.0 * d), fixed16_step(ly + 2.0 * d), fixed16_step(lz + 2.0 * a + 2.0 * d)]
}

/// A colour on 8 bits per channel, which is all a screen shows; the
/// repeated values let zstd pack /scene far better.
pub(super) fn color8(c: fg::Color) -> fg::Color {
    let q = |v: f64| (v * 255.0).round() / 255.0;
    rgba(q(c.r), q(c.g), q(c.b), q(c.a))
}
