//! The interface of one window: from its /interface message, or fitted
//! here on the /density fine profile.

use crate::math::fit::{fit_tanh, interface_guess};
use crate::schema::v1;

/// Where the interface is in one profile, when there is a single one.
#[derive(Debug, Clone, Copy)]
pub(super) struct Iface {
    pub(super) x0: f64,
    pub(super) w: f64,
    pub(super) low: bool,
    pub(super) fit: Option<(f64, f64)>,
}

pub(super) fn iface_from_message(i: &v1::Interface) -> Option<Iface> {
    if i.fit_converged && i.center_m.is_finite() && i.width_m > 0.0 {
        Some(Iface { x0: i.center_m, w: i.width_m, low: i.liquid_at_low_x, fit: Some((i.phi_liquid, i.phi_gas)) })
    } else if i.position_m.len() == 1 {
        Some(Iface { x0: i.position_m[0], w: f64::NAN, low: i.liquid_at_low_x, fit: None })
    } else {
        None
    }
}

pub(super) fn iface_from_profile(c: &[f64], phi: &[f64], d: f64, half: usize) -> Option<Iface> {
    let (mut smooth, mut cross) = (Vec::new(), Vec::new());
    let (_, guess) = interface_guess(c, phi, half, 5.0 * d, 0.0, &mut smooth, &mut cross);
    if cross.len() != 1 || !(guess.phi_liquid > guess.phi_gas) {
        return None;
    }
    let low = guess.liquid_at_low_x;
    match fit_tanh(c, phi, guess) {
        Some(f) => Some(Iface { x0: f.center, w: f.width, low, fit: Some((f.phi_liquid, f.phi_gas)) }),
        None => Some(Iface { x0: cross[0], w: f64::NAN, low, fit: None }),
    }
}
