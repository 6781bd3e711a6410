//! Plates and static walls as contacts (docs/physics.md §2, §7): a sphere's
//! overlap with a flat wall, the rate at which it closes, the force and
//! dissipation of the contact (the clipped spring-dashpot of [`contact`]
//! with the wall's coefficients), and the power a moving plate puts in.
//!
//! The force pass and the observers call these, so both see the same
//! overlap for the same position, bit for bit.
//!
//! [`contact`]: super::contact

use super::contact::{ContactCoeffs, dissipated_power, normal_force_stepped};

/// Overlaps (m, > 0 in contact) of a sphere of radius `r` at coordinate `p`
/// with the static walls at 0 and `len` of one axis: [low, high].
#[inline(always)]
pub fn static_wall_overlaps(p: f64, len: f64, r: f64) -> [f64; 2] {
    [r - p, r - (len - p)]
}

/// Rates (m/s, > 0 closing) at which a sphere moving at `v` along the axis
/// closes on the static walls: [low, high].
#[inline(always)]
pub fn static_wall_closing(v: f64) -> [f64; 2] {
    [-v, v]
}

/// Overlaps (m, > 0 in contact) of a sphere of radius `r` at height `z`
/// with the bottom plate at `bottom` and the top plate at `top`:
/// [bottom, top].
#[inline(always)]
pub fn plate_overlaps(z: f64, bottom: f64, top: f64, r: f64) -> [f64; 2] {
    [r - (z - bottom), r - (top - z)]
}

/// Rates (m/s, > 0 closing) at which a sphere moving at `vz` and the plates
/// moving at `vp` close: [bottom, top].
#[inline(always)]
pub fn plate_closing(vz: f64, vp: f64) -> [f64; 2] {
    [vp - vz, vz - vp]
}

/// One plate or wall contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallContact {
    /// Force on the sphere along the wall's inward normal, N (≥ 0).
    pub force_n: f64,
    /// Power dissipated in the contact, W.
    pub dissipated_w: f64,
}

/// The contact at overlap `xi` (> 0) closing at rate `xi_dot`, with the
/// dashpot onset resolved within the step `dt` as for pairs.
#[inline(always)]
pub fn wall_contact(xi: f64, xi_dot: f64, dt: f64, c: &ContactCoeffs) -> WallContact {
    let force_n = normal_force_stepped(xi, xi_dot, dt, c);
    WallContact { force_n, dissipated_w: dissipated_power(xi, xi_dot, force_n, c) }
}

/// Power a plate moving at `vp` puts into a sphere on which it exerts
/// `force_z` along z (positive up: the bottom plate pushes up, the top one
/// down), W.
#[inline(always)]
pub fn plate_power(force_z: f64, vp: f64) -> f64 {
    force_z * vp
}

/// Elastic energy of a plate or wall overlap `xi` (J), 0 out of contact.
#[inline(always)]
pub fn wall_elastic_energy(xi: f64, c: &ContactCoeffs) -> f64 {
    if xi > 0.0 { super::contact::elastic_energy(xi, c) } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlaps_are_positive_in_contact_only() {
        let r = 0.5;
        assert_eq!(static_wall_overlaps(0.25, 10.0, r), [0.25, -9.25]);
        assert_eq!(static_wall_overlaps(9.75, 10.0, r), [-9.25, 0.25]);
        let [b, t] = plate_overlaps(1.0, 0.25, 9.25, r);
        assert!(b < 0.0 && t < 0.0);
        assert_eq!(plate_overlaps(0.5, 0.25, 9.25, r)[0], 0.25);
    }

    #[test]
    fn a_rising_plate_pushing_up_puts_energy_in() {
        let c = ContactCoeffs { stiffness_n_per_m: 100.0, damping_kg_per_s: 0.1 };
        let [closing, _] = plate_closing(0.0, 0.2);
        let w = wall_contact(1e-3, closing, 1e-5, &c);
        assert!(w.force_n > 0.0 && w.dissipated_w > 0.0);
        assert!(plate_power(w.force_n, 0.2) > 0.0);
        assert!(plate_power(-w.force_n, 0.2) < 0.0, "the top plate pushes down");
        assert_eq!(wall_elastic_energy(-1e-3, &c), 0.0);
    }
}
