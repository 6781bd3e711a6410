//! The paper's headline comparison: the equal-areas prediction from the
//! small-cell EOS against the long-cell measurement.

use super::coexistence::{Coexistence, Estimate, LEVER_MIN_RUNS, excluded_runs, lever, pooled};
pub use super::coexistence::ExcludedRun;
use super::json::finite_or_null;
use super::maxwell::MaxwellResult;
use serde::Serializer;
use serde::ser::SerializeStruct;

/// (measured − predicted)/predicted with first-order error.
pub fn rel_dev(measured: Estimate, predicted: f64, predicted_err: f64) -> Estimate {
    let r = measured.value / predicted;
    let err = (measured.err / predicted).hypot(measured.value * predicted_err / (predicted * predicted));
    Estimate { value: r - 1.0, err }
}

/// P_EA against P*, and the binodals predicted (`_ea`) against those
/// measured by each method (`_plateau`, `_tanh`, `_lever`), with their
/// relative deviations (`_rel_dev`, {value, err}).
///
/// The fields are declared in the sorted order of their JSON keys, the order
/// every analyzer's JSON has, so serialising this struct directly and by the
/// sorting serialiser (`json::to_string_pretty_sorted`) give the same bytes.
/// Non-finite numbers are written as null.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Comparison {
    /// The long-cell runs not pooled, with the reason each was not separated.
    pub excluded_runs: Vec<ExcludedRun>,
    /// Separated long-cell runs pooled.
    pub long_runs: usize,
    #[serde(rename = "p_ea_err_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_ea_err: f64,
    #[serde(rename = "p_ea_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_ea: f64,
    /// (P* − P_EA)/P_EA.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_rel_dev: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_rel_dev_err: f64,
    #[serde(rename = "p_star_err_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star_err: f64,
    #[serde(rename = "p_star_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_ea: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_ea_err: f64,
    /// The lever rule's binodals exist only with at least [`LEVER_MIN_RUNS`] runs.
    #[serde(serialize_with = "optional_estimate", skip_serializing_if = "Option::is_none")]
    pub phi_gas_lever: Option<Estimate>,
    #[serde(serialize_with = "optional_estimate", skip_serializing_if = "Option::is_none")]
    pub phi_gas_lever_rel_dev: Option<Estimate>,
    #[serde(serialize_with = "estimate")]
    pub phi_gas_plateau: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_gas_plateau_rel_dev: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_gas_tanh: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_gas_tanh_rel_dev: Estimate,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_ea: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_ea_err: f64,
    #[serde(serialize_with = "optional_estimate", skip_serializing_if = "Option::is_none")]
    pub phi_liquid_lever: Option<Estimate>,
    #[serde(serialize_with = "optional_estimate", skip_serializing_if = "Option::is_none")]
    pub phi_liquid_lever_rel_dev: Option<Estimate>,
    #[serde(serialize_with = "estimate")]
    pub phi_liquid_plateau: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_liquid_plateau_rel_dev: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_liquid_tanh: Estimate,
    #[serde(serialize_with = "estimate")]
    pub phi_liquid_tanh_rel_dev: Estimate,
    /// Each pooled run's initial placement.
    pub starts: Vec<String>,
}

/// An estimate as {"err", "value"} (sorted keys), each null when not finite.
fn estimate<S: Serializer>(e: &Estimate, s: S) -> Result<S::Ok, S::Error> {
    struct Finite(f64);
    impl serde::Serialize for Finite {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            finite_or_null(&self.0, s)
        }
    }
    let mut st = s.serialize_struct("Estimate", 2)?;
    st.serialize_field("err", &Finite(e.err))?;
    st.serialize_field("value", &Finite(e.value))?;
    st.end()
}

fn optional_estimate<S: Serializer>(e: &Option<Estimate>, s: S) -> Result<S::Ok, S::Error> {
    match e {
        Some(e) => estimate(e, s),
        None => s.serialize_unit(),
    }
}

/// Only separated runs are pooled (`long_runs` counts them); the others are
/// listed in `excluded_runs` with their reasons.
pub fn compare(mx: &MaxwellResult, all: &[Coexistence]) -> Comparison {
    let cs: Vec<Coexistence> = all.iter().filter(|c| c.separated).cloned().collect();
    let (v, e) = (mx.value.quantities(), mx.errors);
    let (p_ea, p_ea_err) = (v.p_coex, e.p_coex);
    let (phl, phl_err, phg, phg_err) = (v.phi_liquid, e.phi_liquid, v.phi_gas, e.phi_gas);
    let p_star = pooled(&cs.iter().map(|c| c.p_star).collect::<Vec<_>>());
    let l_pl = pooled(&cs.iter().map(|c| c.phi_liquid_plateau).collect::<Vec<_>>());
    let g_pl = pooled(&cs.iter().map(|c| c.phi_gas_plateau).collect::<Vec<_>>());
    let l_th = pooled(&cs.iter().map(|c| c.phi_liquid_tanh).collect::<Vec<_>>());
    let g_th = pooled(&cs.iter().map(|c| c.phi_gas_tanh).collect::<Vec<_>>());
    let pts: Vec<(f64, Estimate)> = cs.iter().map(|c| (c.phi_mean, c.f_liquid)).collect();
    let lev = lever(&pts).ok().filter(|_| pts.len() >= LEVER_MIN_RUNS);
    let ll = lev.as_ref().map(|l| Estimate { value: l.phi_liquid, err: l.phi_liquid_err });
    let lg = lev.as_ref().map(|l| Estimate { value: l.phi_gas, err: l.phi_gas_err });
    let p_rel = rel_dev(p_star, p_ea, p_ea_err);
    Comparison {
        excluded_runs: excluded_runs(all),
        long_runs: cs.len(),
        p_ea,
        p_ea_err,
        p_rel_dev: p_rel.value,
        p_rel_dev_err: p_rel.err,
        p_star: p_star.value,
        p_star_err: p_star.err,
        phi_gas_ea: phg,
        phi_gas_ea_err: phg_err,
        phi_gas_lever: lg,
        phi_gas_lever_rel_dev: lg.map(|lg| rel_dev(lg, phg, phg_err)),
        phi_gas_plateau: g_pl,
        phi_gas_plateau_rel_dev: rel_dev(g_pl, phg, phg_err),
        phi_gas_tanh: g_th,
        phi_gas_tanh_rel_dev: rel_dev(g_th, phg, phg_err),
        phi_liquid_ea: phl,
        phi_liquid_ea_err: phl_err,
        phi_liquid_lever: ll,
        phi_liquid_lever_rel_dev: ll.map(|ll| rel_dev(ll, phl, phl_err)),
        phi_liquid_plateau: l_pl,
        phi_liquid_plateau_rel_dev: rel_dev(l_pl, phl, phl_err),
        phi_liquid_tanh: l_th,
        phi_liquid_tanh_rel_dev: rel_dev(l_th, phl, phl_err),
        starts: cs.iter().map(|c| c.placement.clone()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serialises_in_sorted_key_order_with_non_finite_as_null_and_reads_back() {
        let e = |value, err| Estimate { value, err };
        let c = Comparison {
            excluded_runs: vec![ExcludedRun { path: "a.mcap".into(), phi_mean: f64::NAN, reason: "homogeneous".into() }],
            long_runs: 1,
            p_ea: 1.5,
            p_ea_err: f64::NAN,
            p_rel_dev: -0.0,
            p_rel_dev_err: f64::INFINITY,
            p_star: 2.0,
            p_star_err: 0.1,
            phi_gas_ea: 0.05,
            phi_gas_ea_err: 0.001,
            phi_gas_lever: None,
            phi_gas_lever_rel_dev: None,
            phi_gas_plateau: e(0.06, f64::NAN),
            phi_gas_plateau_rel_dev: e(0.2, 0.01),
            phi_gas_tanh: e(0.04, 0.002),
            phi_gas_tanh_rel_dev: e(-0.2, 0.03),
            phi_liquid_ea: 0.2,
            phi_liquid_ea_err: 0.002,
            phi_liquid_lever: Some(e(0.21, 0.01)),
            phi_liquid_lever_rel_dev: Some(e(f64::NAN, 0.05)),
            phi_liquid_plateau: e(0.19, 0.003),
            phi_liquid_plateau_rel_dev: e(-0.05, 0.01),
            phi_liquid_tanh: e(0.18, 0.004),
            phi_liquid_tanh_rel_dev: e(-0.1, 0.02),
            starts: vec!["slab".into()],
        };
        let direct = serde_json::to_string_pretty(&c).unwrap();
        assert_eq!(direct, crate::analysis::json::to_string_pretty_sorted(&c).unwrap());
        for null in ["\"p_ea_err_pa\": null", "\"p_rel_dev_err\": null", "\"phi_mean\": null"] {
            assert!(direct.contains(null), "{null}");
        }
        assert!(!direct.contains("phi_gas_lever\""));
        assert!(direct.contains("\"p_rel_dev\": -0.0,"));
        // Read back: null as NaN, an absent optional estimate as None.
        let back: Comparison = serde_json::from_str(&direct).unwrap();
        assert!(back.p_ea_err.is_nan() && back.p_rel_dev_err.is_nan() && back.excluded_runs[0].phi_mean.is_nan());
        assert!(back.phi_gas_plateau.err.is_nan() && back.phi_liquid_lever_rel_dev.is_some_and(|e| e.value.is_nan()));
        assert!(back.phi_gas_lever.is_none());
        assert_eq!((back.p_ea, back.p_star, back.phi_liquid_lever.map(|e| e.value)), (1.5, 2.0, Some(0.21)));
        assert_eq!(serde_json::to_string_pretty(&back).unwrap(), direct);
    }
}
