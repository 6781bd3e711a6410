//! The paper's headline comparison: the equal-areas prediction from the
//! small-cell EOS against the long-cell measurement.

use super::coexistence::{Coexistence, Estimate, LEVER_MIN_RUNS, excluded_json, lever, pooled};
use super::maxwell::{MaxwellResult, num};

/// (measured − predicted)/predicted with first-order error.
pub fn rel_dev(measured: Estimate, predicted: f64, predicted_err: f64) -> Estimate {
    let r = measured.value / predicted;
    let err = (measured.err / predicted).hypot(measured.value * predicted_err / (predicted * predicted));
    Estimate { value: r - 1.0, err }
}

/// Only separated runs are pooled (`long_runs` counts them); the others are
/// listed in `excluded_runs` with their reasons.
pub fn compare(mx: &MaxwellResult, all: &[Coexistence]) -> serde_json::Value {
    let cs: Vec<Coexistence> = all.iter().filter(|c| c.separated).cloned().collect();
    let (v, e) = (mx.value.quantities(), mx.errors);
    let (p_ea, p_ea_err) = (v.p_coex, e.p_coex);
    let (phl, phl_err, phg, phg_err) = (v.phi_liquid, e.phi_liquid, v.phi_gas, e.phi_gas);
    let p_star = pooled(&cs.iter().map(|c| c.p_star).collect::<Vec<_>>());
    let l_pl = pooled(&cs.iter().map(|c| c.phi_liquid_plateau).collect::<Vec<_>>());
    let g_pl = pooled(&cs.iter().map(|c| c.phi_gas_plateau).collect::<Vec<_>>());
    let l_th = pooled(&cs.iter().map(|c| c.phi_liquid_tanh).collect::<Vec<_>>());
    let g_th = pooled(&cs.iter().map(|c| c.phi_gas_tanh).collect::<Vec<_>>());
    let est = |e: Estimate| serde_json::json!({"value": num(e.value), "err": num(e.err)});
    let mut out = serde_json::json!({
        "p_ea": num(p_ea), "p_ea_err": num(p_ea_err),
        "p_star": num(p_star.value), "p_star_err": num(p_star.err),
        "p_rel_dev": num(rel_dev(p_star, p_ea, p_ea_err).value),
        "p_rel_dev_err": num(rel_dev(p_star, p_ea, p_ea_err).err),
        "phi_liquid_ea": num(phl), "phi_liquid_ea_err": num(phl_err),
        "phi_gas_ea": num(phg), "phi_gas_ea_err": num(phg_err),
        "phi_liquid_plateau": est(l_pl), "phi_gas_plateau": est(g_pl),
        "phi_liquid_tanh": est(l_th), "phi_gas_tanh": est(g_th),
        "phi_liquid_plateau_rel_dev": est(rel_dev(l_pl, phl, phl_err)),
        "phi_gas_plateau_rel_dev": est(rel_dev(g_pl, phg, phg_err)),
        "phi_liquid_tanh_rel_dev": est(rel_dev(l_th, phl, phl_err)),
        "phi_gas_tanh_rel_dev": est(rel_dev(g_th, phg, phg_err)),
        "long_runs": cs.len(),
        "starts": cs.iter().map(|c| c.placement.clone()).collect::<Vec<_>>(),
        "excluded_runs": excluded_json(all),
    });
    let pts: Vec<(f64, Estimate)> = cs.iter().map(|c| (c.phi_mean, c.f_liquid)).collect();
    if let Ok(l) = lever(&pts) {
        if pts.len() >= LEVER_MIN_RUNS {
            let lg = Estimate { value: l.phi_gas, err: l.phi_gas_err };
            let ll = Estimate { value: l.phi_liquid, err: l.phi_liquid_err };
            out["phi_liquid_lever"] = est(ll);
            out["phi_gas_lever"] = est(lg);
            out["phi_liquid_lever_rel_dev"] = est(rel_dev(ll, phl, phl_err));
            out["phi_gas_lever_rel_dev"] = est(rel_dev(lg, phg, phg_err));
        }
    }
    out
}
