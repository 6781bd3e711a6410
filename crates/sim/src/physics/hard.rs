//! Hard-sphere laws of the event engine (docs/physics.md §10): free flight
//! under gravity, pair contact prediction and the collision impulse with an
//! exact restitution, and the prediction of a collision with a plate moving
//! as A sin(ω t), by a bracketing that cannot step over an earlier root.
//! Pure functions of the particles' states, used by `event/` and its tests.

use glam::DVec3;

/// Position and velocity after a free flight of `dt` under gravity `g` (−z).
#[inline]
pub fn fly(r: DVec3, v: DVec3, dt: f64, g: f64) -> (DVec3, DVec3) {
    let a = DVec3::new(0.0, 0.0, -g);
    (r + v * dt + 0.5 * a * (dt * dt), v + a * dt)
}

/// Time from now until two spheres at separation `dr` (i − j, minimum
/// image) with relative velocity `dv` first touch at distance `d`, if they
/// approach and will meet. Gravity cancels: both fall alike, so this is the
/// quadratic |dr + dv τ| = d. Overlapping pairs that still approach (which
/// rounding can leave) collide at once.
#[inline]
pub fn pair_contact_time(dr: DVec3, dv: DVec3, d: f64) -> Option<f64> {
    let b = dr.dot(dv);
    if b >= 0.0 {
        return None;
    }
    let c = dr.length_squared() - d * d;
    if c <= 0.0 {
        return Some(0.0);
    }
    let a = dv.length_squared();
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    // The smaller root in the form without cancellation (b < 0).
    Some(c / (-b + disc.sqrt()))
}

/// Velocity changes of two equal spheres colliding with restitution `eps`
/// along `dr` (i − j at contact) at relative velocity `dv`: Δv_i = −Δv_j =
/// −(1 + ε)/2 (dv·n) n (reduced mass m/2). None if they do not approach.
#[inline]
pub fn pair_velocity_change(dr: DVec3, dv: DVec3, eps: f64) -> Option<DVec3> {
    let n = dr.normalize();
    let vn = dv.dot(n);
    (vn < 0.0).then(|| -0.5 * (1.0 + eps) * vn * n)
}

/// Normal velocity of a sphere after hitting an infinitely heavy wall
/// moving at `wall_v` along the normal, with restitution `eps`: in the
/// wall's frame the approach speed is reversed and scaled by ε.
#[inline]
pub fn wall_bounce(v: f64, wall_v: f64, eps: f64) -> f64 {
    wall_v - eps * (v - wall_v)
}

/// The two plates: bottom at A sin(ω t), top `gap` above it.
#[derive(Debug, Clone, Copy)]
pub struct Plates {
    pub amplitude_m: f64,
    pub omega: f64,
    pub gap_m: f64,
}

impl Plates {
    /// Height of the bottom plate at `t`, m.
    #[inline]
    pub fn plate_z(&self, t: f64) -> f64 {
        self.amplitude_m * (self.omega * t).sin()
    }
    /// Velocity of both plates at `t`, m/s.
    #[inline]
    pub fn plate_v(&self, t: f64) -> f64 {
        self.amplitude_m * self.omega * (self.omega * t).cos()
    }
}

/// Which plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plate {
    Bottom,
    Top,
}

/// Gap between sphere surface and plate, and its rate, at time `t` for a
/// sphere of radius `radius` at (z, vz) at time `t0`.
fn plate_gap(p: &Plates, which: Plate, z: f64, vz: f64, t0: f64, g: f64, radius: f64, t: f64) -> (f64, f64) {
    let tau = t - t0;
    let (zs, vs) = (z + vz * tau - 0.5 * g * tau * tau, vz - g * tau);
    let (s, c) = (p.omega * t).sin_cos();
    let (zp, vp) = (p.amplitude_m * s, p.amplitude_m * p.omega * c);
    match which {
        Plate::Bottom => (zs - radius - zp, vs - vp),
        Plate::Top => (zp + p.gap_m - radius - zs, vp - vs),
    }
}

/// A gap this small (m) counts as touching.
pub const PLATE_TOUCH_M: f64 = 1e-13;

/// Earliest time in [`from`, `until`] at which the sphere (at z, vz at
/// `t0`) reaches plate `which` while closing on it, or None.
///
/// The gap f(t) has f'' ≥ −k, with k = g + Aω² for the bottom plate and
/// Aω² − g for the top one (the sphere falls at g, the plate accelerates
/// by at most Aω²). So f(t + s) ≥ f + f' s − k s²/2: the step s to the
/// first zero of that bound can never pass a root (conservative
/// advancement, the idea behind Bannerman et al., Comp. Part. Mech. 1, 191
/// (2014)). Near a root the bound is tight and the steps converge
/// quadratically; at a grazing minimum they shrink only to about
/// √(2 f_min / k), so a sphere that passes the plate's turning point a hair
/// above it is stepped past, one that touches while closing is caught.
/// A touch while opening (just after a bounce, or a graze at zero closing
/// speed) is stepped over by the bound's positive root.
#[allow(clippy::too_many_arguments)]
pub fn plate_contact_time(p: &Plates, which: Plate, z: f64, vz: f64, t0: f64, g: f64, radius: f64, from: f64, until: f64) -> Option<f64> {
    let a_w2 = p.amplitude_m * p.omega * p.omega;
    let k = match which {
        Plate::Bottom => g + a_w2,
        Plate::Top => (a_w2 - g).max(0.0),
    };
    let mut t = from;
    // Each pass either returns or moves t on by at least `min_step`; the
    // cap only guards against a non-finite state.
    let min_step = 1e-12 / p.omega.max(1.0);
    for _ in 0..100_000 {
        let (f, fp) = plate_gap(p, which, z, vz, t0, g, radius, t);
        if !(f.is_finite() && fp.is_finite()) {
            return None;
        }
        if f <= PLATE_TOUCH_M && fp < 0.0 {
            return Some(t);
        }
        let f = f.max(0.0);
        let s = if k > 0.0 {
            (fp + (fp * fp + 2.0 * k * f).sqrt()) / k
        } else if fp < 0.0 {
            f / -fp
        } else {
            f64::INFINITY
        };
        t += s.max(min_step);
        if t > until {
            return None;
        }
    }
    None
}

/// Time from `t0` until a coordinate `x` moving at `v` (no acceleration)
/// reaches `lo` moving down or `hi` moving up, whichever comes first.
#[inline]
pub fn linear_exit_time(x: f64, v: f64, lo: f64, hi: f64) -> f64 {
    if v > 0.0 {
        ((hi - x) / v).max(0.0)
    } else if v < 0.0 {
        ((lo - x) / v).max(0.0)
    } else {
        f64::INFINITY
    }
}

/// Time until a coordinate `z` with velocity `vz` under gravity `g` (−z)
/// leaves [lo, hi]: through `hi` on its way up, or through `lo` on its way
/// down. Each boundary takes only the root with the matching direction,
/// so a sphere that has just crossed one (and sits on it to rounding) is
/// not sent back through it.
#[inline]
pub fn falling_exit_time(z: f64, vz: f64, g: f64, lo: f64, hi: f64) -> f64 {
    if g == 0.0 {
        return linear_exit_time(z, vz, lo, hi);
    }
    let up = if vz > 0.0 {
        let h = (hi - z).max(0.0);
        let disc = vz * vz - 2.0 * g * h;
        // z + vz τ − g τ²/2 = hi on the way up: the smaller root, written
        // without cancellation.
        if disc >= 0.0 { 2.0 * h / (vz + disc.sqrt()) } else { f64::INFINITY }
    } else {
        f64::INFINITY
    };
    // z + vz τ − g τ²/2 = lo on the way down: the larger root.
    let h = (z - lo).max(0.0);
    let root = (vz * vz + 2.0 * g * h).sqrt();
    let down = if lo == f64::NEG_INFINITY {
        f64::INFINITY
    } else if vz > 0.0 {
        (vz + root) / g
    } else if root - vz > 0.0 {
        2.0 * h / (root - vz)
    } else {
        0.0
    };
    up.min(down)
}

#[cfg(test)]
mod tests;
