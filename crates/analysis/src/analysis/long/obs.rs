//! One window's observables from its domains and the bulk regions: the
//! plateaus, pressures, liquid fraction (at the tanh midpoints and at the
//! equimolar surfaces) and liquid particle number.

use super::domains::{Layout, Phase};
use super::thermal::ThermalSide;
use super::{Geometry, RawWindow, WindowObs};

/// Half-width of the stretch about an interface whose particle excess
/// places the equimolar surface, d (at most half of each adjacent domain).
const EQUIMOLAR_HALF_D: f64 = 30.0;

/// Bulk intervals of each domain of a window, and whether the domain is used for its phase.
pub(super) struct Regions {
    pub(super) intervals: Vec<Vec<(f64, f64)>>,
    pub(super) used: Vec<bool>,
    pub(super) rules: Vec<BulkRule>,
}

pub(super) fn mean_over(c: &[f64], vals: &[f64], iv: &[(f64, f64)]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, v) in c.iter().zip(vals) {
        if iv.iter().any(|(a, b)| x >= a && x <= b) {
            s += v;
            n += 1;
        }
    }
    if n >= 1 { s / n as f64 } else { f64::NAN }
}

/// Where a domain's bulk was read (`domains[].bulk` in the JSON).
/// Deserialize too, so that result structs holding it can be read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BulkRule {
    /// Its thermal plateau.
    Plateau,
    /// The middle of a gas between two interfaces without a plateau ([`MIDDLE_CUT`]).
    Middle,
    /// The fixed margin from its interfaces.
    Margin,
}

/// Share of a plateau-less gas domain between two interfaces left out at
/// each end, so that its bulk is the central half. Both liquids cool the
/// gas over a length set by its own heat balance (some 30–40 d at the
/// paper's parameters), not by the interface's tanh width, and where the
/// two cold layers meet there is no flat stretch: T_x peaks, and φ is
/// least, at the middle. The gas's density follows its temperature there
/// (Z ≈ 1: at the same pressure a relative change of T_x is nearly the same
/// relative change of φ), so bins within 2w of an interface read the cold
/// layer; the liquid's does not (its φ hardly moves with T), and a liquid
/// keeps the margin.
pub const MIDDLE_CUT: f64 = 0.25;
/// The same for the region-choice systematic: the central quarter.
pub const MIDDLE_CUT_STRICT: f64 = 0.375;

/// The bulk of each domain: its thermal plateau where reached (the far end
/// at a wall fixed by the mean interface, as the cold wall layer is fixed in
/// the cell); else, for a gas between two interfaces and `middle` = Some(q),
/// the window's domain less q of its length at each end (at least the
/// margin); else the fixed margin from its interfaces; always clear of the
/// end walls. A phase uses its reached domains, or all of them when none is.
pub(super) fn regions(l: &Layout, mean_edges: &[f64], sides: &[Option<ThermalSide>], geo: &Geometry, middle: Option<f64>) -> Regions {
    let e = l.edges(geo.length);
    let nd = e.len() - 1;
    // The fixed margin from each interface by its own width.
    let m: Vec<f64> = l.ifaces.iter().map(|f| geo.margin(f.w)).collect();
    let (lo_wall, hi_wall) = (geo.wall, geo.length - geo.wall);
    let clip = |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> { v.into_iter().map(|(a, b)| (a.max(lo_wall), b.min(hi_wall))).filter(|(a, b)| b > a).collect() };
    let reached: Vec<bool> = (0..nd).map(|k| sides.get(k).copied().flatten().is_some_and(|s| s.reached)).collect();
    let intervals = (0..nd)
        .map(|k| {
            let (a, b) = (e[k], e[k + 1]);
            let Some(s) = sides.get(k).copied().flatten().filter(|s| s.reached) else {
                let cut = match middle {
                    Some(q) if is_middle_gas(l, k) => q * (b - a),
                    _ => 0.0,
                };
                let lo = if k == 0 { a } else { a + m[k - 1].max(cut) };
                let hi = if k == nd - 1 { b } else { b - m[k].max(cut) };
                return clip(vec![(lo, hi)]);
            };
            let (s0, s1) = (s.from_interface_m, s.far_s_m);
            clip(if k == 0 {
                vec![(mean_edges[1] - s1, b - s0)]
            } else if k == nd - 1 {
                vec![(a + s0, mean_edges[nd - 1] + s1)]
            } else if a + s1 >= b - s1 {
                vec![(a + s0, b - s0)]
            } else {
                vec![(a + s0, a + s1), (b - s1, b - s0)]
            })
        })
        .collect();
    let any = |p: Phase| (0..nd).any(|k| l.phase(k) == p && reached[k]);
    let (any_l, any_g) = (any(Phase::Liquid), any(Phase::Gas));
    let used = (0..nd).map(|k| reached[k] || !if l.phase(k) == Phase::Liquid { any_l } else { any_g }).collect();
    let rules = (0..nd)
        .map(|k| match (reached[k], middle.is_some() && is_middle_gas(l, k)) {
            (true, _) => BulkRule::Plateau,
            (false, true) => BulkRule::Middle,
            (false, false) => BulkRule::Margin,
        })
        .collect();
    Regions { intervals, used, rules }
}

/// Domain `k` of `l` is a gas bounded by an interface on each side.
fn is_middle_gas(l: &Layout, k: usize) -> bool {
    k > 0 && k < l.ifaces.len() && l.phase(k) == Phase::Gas
}

/// Particles (as φ · length) of a fine profile between x = a and b, partial bins by their fraction.
fn integral(fe: &[f64], phi: &[f64], a: f64, b: f64) -> f64 {
    phi.iter().enumerate().map(|(k, p)| p * (fe[k + 1].min(b) - fe[k].max(a)).max(0.0)).sum()
}

/// The equimolar surface of each interface: where a step between the two
/// adjacent domains' plateaus holds as many particles as the profile does
/// within [`EQUIMOLAR_HALF_D`] of the interface.
fn equimolar(l: &Layout, e: &[f64], plateaus: &[f64], fe: &[f64], phi: &[f64], d: f64) -> Vec<f64> {
    (0..l.ifaces.len())
        .map(|i| {
            let x = e[i + 1];
            let (a, b) = (x - (EQUIMOLAR_HALF_D * d).min(0.5 * (x - e[i])), x + (EQUIMOLAR_HALF_D * d).min(0.5 * (e[i + 2] - x)));
            let (pl, pr) = (plateaus[i], plateaus[i + 1]);
            let xe = (integral(fe, phi, a, b) - pr * b + pl * a) / (pl - pr);
            if xe.is_finite() { xe.clamp(a, b) } else { x }
        })
        .collect()
}

/// The observables of window `w` (kept, so of the run's layout) and the
/// plateau of each of its domains.
pub(super) fn window_obs(w: &RawWindow, r: &Regions, geo: &Geometry, fc: &[f64], cc: &[f64], fe: &[f64]) -> (WindowObs, Vec<f64>) {
    let l = &w.layout;
    let e = l.edges(geo.length);
    let nd = e.len() - 1;
    let per_domain: Vec<f64> = (0..nd).map(|k| mean_over(fc, &w.phi, &r.intervals[k])).collect();
    let phase_iv = |p: Phase| -> Vec<(f64, f64)> { (0..nd).filter(|&k| l.phase(k) == p && r.used[k]).flat_map(|k| r.intervals[k].clone()).collect() };
    let (liq, gas) = (phase_iv(Phase::Liquid), phase_iv(Phase::Gas));
    let all: Vec<(f64, f64)> = liq.iter().chain(&gas).copied().collect();
    let liquid_len = |edges: &[f64]| (0..nd).filter(|&k| l.phase(k) == Phase::Liquid).map(|k| edges[k + 1] - edges[k]).sum::<f64>();
    let n_liq: f64 = (0..nd).filter(|&k| l.phase(k) == Phase::Liquid).map(|k| integral(fe, &w.phi, e[k], e[k + 1])).sum::<f64>() * geo.cross_section / geo.vp;
    let phi_l = mean_over(fc, &w.phi, &liq);
    let phi_g = mean_over(fc, &w.phi, &gas);
    // A domain without bulk bins of its own takes its phase's plateau.
    let plateaus: Vec<f64> =
        (0..nd).map(|k| if per_domain[k].is_finite() { per_domain[k] } else if l.phase(k) == Phase::Liquid { phi_l } else { phi_g }).collect();
    let mut eq = vec![0.0];
    eq.extend(equimolar(l, &e, &plateaus, fe, &w.phi, geo.d));
    eq.push(geo.length);
    let f = l.ifaces[0];
    let widths: Vec<f64> = l.ifaces.iter().map(|f| f.w).filter(|x| x.is_finite()).collect();
    let obs = WindowObs {
        t_s: w.t_s,
        n_interfaces: l.ifaces.len(),
        x0_m: f.x0.clamp(0.0, geo.length),
        width_m: if widths.is_empty() { f64::NAN } else { widths.iter().sum::<f64>() / widths.len() as f64 },
        liquid_at_low_x: l.first == Phase::Liquid,
        fit_converged: l.ifaces.iter().all(|f| f.fit.is_some()),
        phi_liquid_plateau: phi_l,
        phi_gas_plateau: phi_g,
        phi_liquid_fit: mean_fit(l, |x| x.0),
        phi_gas_fit: mean_fit(l, |x| x.1),
        p_liquid_pa: mean_over(cc, &w.p_bin, &liq),
        p_gas_pa: mean_over(cc, &w.p_bin, &gas),
        p_bulk_pa: mean_over(cc, &w.p_bin, &all),
        p_xx_pa: mean_over(cc, &w.pxx, &all),
        p_cell_pa: w.p_cell,
        f_liquid: liquid_len(&e) / geo.length,
        f_liquid_equimolar: liquid_len(&eq) / geo.length,
        n_liquid: n_liq,
    };
    (obs, per_domain)
}

/// Mean of one fitted plateau over the window's interfaces (NaN unless every fit converged).
fn mean_fit(l: &Layout, pick: fn((f64, f64)) -> f64) -> f64 {
    let v: Vec<f64> = l.ifaces.iter().filter_map(|f| f.fit.map(pick)).collect();
    if v.len() == l.ifaces.len() && !v.is_empty() { v.iter().sum::<f64>() / v.len() as f64 } else { f64::NAN }
}

/// P* and the phase plateaus of the kept windows under other regions (the
/// region-choice systematic), as window means.
pub(super) fn variant_means(ws: &[RawWindow], rs: &[Regions], fc: &[f64], cc: &[f64]) -> (f64, f64, f64) {
    let (mut sl, mut sg, mut sp, mut k) = (0.0, 0.0, 0.0, 0usize);
    for (w, r) in ws.iter().zip(rs) {
        let l = &w.layout;
        let iv = |p: Option<Phase>| -> Vec<(f64, f64)> {
            (0..r.intervals.len()).filter(|&k| r.used[k] && p.is_none_or(|p| l.phase(k) == p)).flat_map(|k| r.intervals[k].clone()).collect()
        };
        let (a, b, c) = (mean_over(fc, &w.phi, &iv(Some(Phase::Liquid))), mean_over(fc, &w.phi, &iv(Some(Phase::Gas))), mean_over(cc, &w.p_bin, &iv(None)));
        if a.is_finite() && b.is_finite() && c.is_finite() {
            sl += a;
            sg += b;
            sp += c;
            k += 1;
        }
    }
    let kf = k as f64;
    (sl / kf, sg / kf, sp / kf)
}
