//! Linear spring-dashpot normal contact, clipped at zero force, with the
//! Schwager–Pöschel relation between (k, γ) and the restitution coefficient.
//!
//! With the force clipped at zero the contact ends when k ξ + γ ξ̇ = 0, before
//! ξ returns to zero, so the textbook β = −ω0 ln ε / √(π² + ln² ε) gives the
//! wrong ε (0.8081 for a target of 0.8). We invert the exact relation instead.

use std::f64::consts::PI;

/// Spring and dashpot constants of one kind of contact (pair, plate, wall).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ContactCoeffs {
    /// Spring constant k, N/m.
    pub stiffness_n_per_m: f64,
    /// Dashpot constant γ, kg/s (force per overlap rate).
    pub damping_kg_per_s: f64,
}

/// Normal force magnitude (repulsive, N) for overlap `xi` (m, > 0 in
/// contact) and overlap rate `xi_dot` (m/s, > 0 while approaching), with
/// the dashpot onset resolved within the time step `dt`. Never attractive.
///
/// The dashpot force jumps from 0 to γ ξ̇ when the surfaces touch, at some
/// instant inside a step. Velocity Verlet applies each step's force over one
/// dt, so the impulse of that jump is off by up to ±γ ξ̇ dt/2, a first-order
/// error in ε whose sign depends on where the touch falls (±5e-3 at ε = 0.65,
/// t_c/dt = 50). At the first step of a contact the time since the touch is
/// s dt with s = ξ/(ξ̇ dt) ∈ (0, 1]; weighting the dashpot by ½ + s gives the
/// exact impulse of the jump, leaving an O(dt²) error. Later steps (s > 1)
/// and separating contacts have weight 1.
#[inline(always)]
pub fn normal_force_stepped(xi: f64, xi_dot: f64, dt: f64, c: &ContactCoeffs) -> f64 {
    let reach = xi_dot * dt;
    let weight = if xi < reach { 0.5 + xi / reach } else { 1.0 };
    (c.stiffness_n_per_m * xi + weight * c.damping_kg_per_s * xi_dot).max(0.0)
}

/// Power dissipated in a contact (W, ≥ 0): the force minus its elastic part
/// times the overlap rate. Covers both the dashpot and the spring energy lost
/// when the clipped force releases the overlap.
#[inline(always)]
pub fn dissipated_power(xi: f64, xi_dot: f64, force: f64, c: &ContactCoeffs) -> f64 {
    (force - c.stiffness_n_per_m * xi) * xi_dot
}

/// Elastic energy stored in an overlap (J).
#[inline(always)]
pub fn elastic_energy(xi: f64, c: &ContactCoeffs) -> f64 {
    0.5 * c.stiffness_n_per_m * xi * xi
}

/// Dimensionless contact duration ω0 t_c for damping ratio b = β/ω0 (0 ≤ b < 1),
/// ending where the clipped force vanishes (Schwager & Pöschel 2007). `atan2`
/// covers both the b < 1/√2 and the b > 1/√2 branches of their formula.
pub fn contact_duration_omega0(b: f64) -> f64 {
    let w = (1.0 - b * b).sqrt();
    (PI - f64::atan2(2.0 * b * w, w * w - b * b)) / w
}

/// Restitution coefficient ε(b) = exp(−b ω0 t_c) of the clipped contact.
pub fn restitution_for_damping_ratio(b: f64) -> f64 {
    (-b * contact_duration_omega0(b)).exp()
}

/// Smallest ε an underdamped clipped contact reaches (b → 1): e^-2.
pub const MIN_RESTITUTION: f64 = 0.135_335_283_236_612_7;

/// Damping ratio b = β/ω0 giving restitution `eps` exactly, by bisection
/// (ε(b) decreases monotonically from 1 at b = 0 to e^-2 at b = 1).
/// Returns None outside (e^-2, 1].
pub fn damping_ratio_for_restitution(eps: f64) -> Option<f64> {
    if !(eps > MIN_RESTITUTION && eps <= 1.0) {
        return None;
    }
    if eps == 1.0 {
        return Some(0.0);
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0 - 1e-15);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if restitution_for_damping_ratio(mid) > eps {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-16 {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Largest overlap, in units of v/ω0, reached by a contact with damping
/// ratio b hit at relative speed v (where ξ̇ first vanishes).
pub fn max_overlap_omega0_per_speed(b: f64) -> f64 {
    let w = (1.0 - b * b).sqrt();
    let t = f64::atan2(w, b) / w;
    (-b * t).exp() * (w * t).sin() / w
}

/// Coefficients for effective mass `m_eff` (kg), damping ratio `b` and
/// natural frequency `omega0` (rad/s).
pub fn coeffs_from(m_eff: f64, b: f64, omega0: f64) -> ContactCoeffs {
    ContactCoeffs {
        stiffness_n_per_m: m_eff * omega0 * omega0,
        damping_kg_per_s: 2.0 * m_eff * b * omega0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_from_physics_md() {
        // docs/physics.md §2: ε = 0.8 → β = 0.074355, t_c ω0 = 3.001053;
        // ε = 0.9 → β = 0.034265, t_c ω0 = 3.074854 (ω0 = 1).
        let b = damping_ratio_for_restitution(0.8).unwrap();
        assert!((b - 0.074355).abs() < 2e-6, "b = {b}");
        assert!((contact_duration_omega0(b) - 3.001053).abs() < 2e-6);
        let b = damping_ratio_for_restitution(0.9).unwrap();
        assert!((b - 0.034265).abs() < 2e-6, "b = {b}");
        assert!((contact_duration_omega0(b) - 3.074854).abs() < 2e-6);
    }

    #[test]
    fn naive_formula_is_the_classic_bug() {
        // The ξ = 0 formula gives ε ≈ 0.8081 when the force is clipped.
        let ln = 0.8_f64.ln();
        let b = -ln / (PI * PI + ln * ln).sqrt();
        assert!((restitution_for_damping_ratio(b) - 0.8081).abs() < 1e-4);
    }

    #[test]
    fn out_of_range_restitution_is_refused() {
        assert!(damping_ratio_for_restitution(0.0).is_none());
        assert!(damping_ratio_for_restitution(1.01).is_none());
        assert!(damping_ratio_for_restitution(0.1).is_none());
        assert_eq!(damping_ratio_for_restitution(1.0), Some(0.0));
    }

    #[test]
    fn force_is_never_attractive() {
        let c = ContactCoeffs { stiffness_n_per_m: 10.0, damping_kg_per_s: 1.0 };
        assert_eq!(normal_force_stepped(0.01, -1.0, 1e-3, &c), 0.0);
        assert!(normal_force_stepped(0.01, 0.0, 1e-3, &c) > 0.0);
    }
}
