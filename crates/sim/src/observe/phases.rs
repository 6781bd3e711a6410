//! Bulk means of each phase on both sides of the interface: the per-phase
//! pressure P_l, P_g and volume fraction that the paper's Fig. 4 follows in
//! time. Filled into /interface from the same window's 5 d profiles.

use crate::schema::v1;

/// Distance kept from the end walls, in particle diameters: the wall's
/// layering and its own virial make the first 5 d bin unrepresentative.
pub const WALL_MARGIN_D: f64 = 5.0;
/// Smallest half-width of the band around the interface, in diameters.
pub const MIN_INTERFACE_MARGIN_D: f64 = 5.0;

/// Sets the bulk fields of `iface` from the coarse bins `edges` (n + 1
/// values, m) with their horizontal pressure `p_bin_pa` and volume fraction
/// `phi` (n values each). The liquid is on the side `liquid_at_low_x` says.
pub fn fill_bulk_means(iface: &mut v1::Interface, edges: &[f64], p_bin_pa: &[f64], phi: &[f64], diameter_m: f64) {
    let margin = (2.0 * iface.width_m).max(MIN_INTERFACE_MARGIN_D * diameter_m);
    iface.bulk_margin_m = margin;
    let nan = f64::NAN;
    (iface.pressure_liquid_pa, iface.pressure_gas_pa, iface.bulk_phi_liquid, iface.bulk_phi_gas) = (nan, nan, nan, nan);
    let n = p_bin_pa.len().min(phi.len()).min(edges.len().saturating_sub(1));
    if iface.position_m.is_empty() || n == 0 || !iface.center_m.is_finite() {
        return;
    }
    let (lo_end, hi_end) = (edges[0] + WALL_MARGIN_D * diameter_m, edges[n] - WALL_MARGIN_D * diameter_m);
    let x0 = iface.center_m;
    let mut low = [0.0; 3]; // sum p, sum phi, count
    let mut high = [0.0; 3];
    for k in 0..n {
        let (a, b) = (edges[k], edges[k + 1]);
        if a < lo_end - 1e-12 * diameter_m || b > hi_end + 1e-12 * diameter_m {
            continue;
        }
        let side = if b <= x0 - margin {
            &mut low
        } else if a >= x0 + margin {
            &mut high
        } else {
            continue;
        };
        side[0] += p_bin_pa[k];
        side[1] += phi[k];
        side[2] += 1.0;
    }
    let mean = |s: [f64; 3]| if s[2] > 0.0 { (s[0] / s[2], s[1] / s[2]) } else { (nan, nan) };
    let (liquid, gas) = if iface.liquid_at_low_x { (low, high) } else { (high, low) };
    (iface.pressure_liquid_pa, iface.bulk_phi_liquid) = mean(liquid);
    (iface.pressure_gas_pa, iface.bulk_phi_gas) = mean(gas);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 100 bins of width 1 on [0, 100] with d = 0.2 (walls margin 1, interface
    /// margin >= 1): pressure 3 + x/100 on the left, 7 on the right.
    fn profile() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let edges: Vec<f64> = (0..=100).map(|k| k as f64).collect();
        let p = (0..100).map(|k| if k < 40 { 3.0 + (k as f64 + 0.5) / 100.0 } else { 7.0 }).collect();
        let phi = (0..100).map(|k| if k < 40 { 0.2 } else { 0.02 }).collect();
        (edges, p, phi)
    }

    fn iface(center: f64, width: f64, liquid_low: bool) -> v1::Interface {
        v1::Interface { position_m: vec![center], center_m: center, width_m: width, liquid_at_low_x: liquid_low, ..Default::default() }
    }

    #[test]
    fn means_over_bulk_bins_only() {
        let (e, p, phi) = profile();
        let mut i = iface(40.0, 3.0, true);
        fill_bulk_means(&mut i, &e, &p, &phi, 0.2);
        assert_eq!(i.bulk_margin_m, 6.0);
        // Liquid bins: [1, 34) (wall margin 1, interface margin 6): k = 1..=33,
        // mean of 3 + (k + 0.5)/100 = 3 + 17.5/100.
        assert!((i.pressure_liquid_pa - 3.175).abs() < 1e-12, "{}", i.pressure_liquid_pa);
        assert!((i.pressure_gas_pa - 7.0).abs() < 1e-12);
        assert!((i.bulk_phi_liquid - 0.2).abs() < 1e-12 && (i.bulk_phi_gas - 0.02).abs() < 1e-12);
    }

    #[test]
    fn liquid_side_follows_the_flag_and_margin_has_a_floor() {
        let (e, p, phi) = profile();
        let mut i = iface(40.0, 0.1, false);
        fill_bulk_means(&mut i, &e, &p, &phi, 0.2);
        assert_eq!(i.bulk_margin_m, 1.0, "5 d floor");
        assert!((i.pressure_liquid_pa - 7.0).abs() < 1e-12, "liquid at high x");
        // Gas (low x) bins k = 1..=38: mean (k + 0.5) = 20.
        assert!((i.pressure_gas_pa - 3.2).abs() < 1e-12, "{}", i.pressure_gas_pa);
    }

    #[test]
    fn nan_without_interface_or_bulk() {
        let (e, p, phi) = profile();
        let mut i = iface(40.0, 3.0, true);
        i.position_m.clear();
        fill_bulk_means(&mut i, &e, &p, &phi, 0.2);
        assert!(i.pressure_liquid_pa.is_nan() && i.pressure_gas_pa.is_nan() && i.bulk_phi_gas.is_nan());
        // Interface so close to the wall that no liquid bin is left.
        let mut i = iface(4.0, 3.0, true);
        fill_bulk_means(&mut i, &e, &p, &phi, 0.2);
        assert!(i.pressure_liquid_pa.is_nan() && i.pressure_gas_pa.is_finite());
    }
}
