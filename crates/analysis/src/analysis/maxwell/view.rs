//! The `analyze maxwell --json` object: [`MaxwellResult`] by named fields.

use super::MaxwellResult;
use super::Residual;
use super::Suggestion;
use crate::analysis::json::{Finite, finite_opt, finite_seq};

/// Each of the nine quantities is KEY (the value), KEY_err (total),
/// KEY_model_err and KEY_stat_err; `suggest`, `suggest_phi` and
/// `linear_p_ea_err_pa` are present only when densities were suggested.
/// Fields in the sorted order of their keys ([`crate::analysis::json`]).
/// A key an older granlog did not write reads as its default (numbers as NaN).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MaxwellJson {
    pub bootstrap_failures: usize,
    pub bootstrap_samples: usize,
    pub error_source: String,
    pub fit_chi2_per_dof: Finite,
    /// The Chebyshev degree (null for a GP).
    pub fit_degree: Option<usize>,
    pub fit_effective_parameters: Finite,
    /// The GP's covariance family (null for Chebyshev).
    pub fit_kernel: Option<String>,
    #[serde(serialize_with = "finite_opt")]
    pub fit_length_scale_ln_v: Option<f64>,
    pub fit_method: String,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "present_finite_opt", deserialize_with = "present", alias = "linear_p_coex_err")]
    pub linear_p_ea_err_pa: Option<Option<f64>>,
    pub model_alternatives: Vec<Alternative>,
    /// The model error of P_EA (`p_ea_model_err_pa`).
    pub model_err: Finite,
    pub n_points: usize,
    pub p_ea_err_pa: Finite,
    pub p_ea_model_err_pa: Finite,
    pub p_ea_pa: Finite,
    pub p_ea_stat_err_pa: Finite,
    pub p_spinodal_gas_err_pa: Finite,
    pub p_spinodal_gas_model_err_pa: Finite,
    pub p_spinodal_gas_pa: Finite,
    pub p_spinodal_gas_stat_err_pa: Finite,
    pub p_spinodal_liquid_err_pa: Finite,
    pub p_spinodal_liquid_model_err_pa: Finite,
    pub p_spinodal_liquid_pa: Finite,
    pub p_spinodal_liquid_stat_err_pa: Finite,
    pub phi_gas: Finite,
    pub phi_gas_err: Finite,
    pub phi_gas_model_err: Finite,
    pub phi_gas_stat_err: Finite,
    pub phi_liquid: Finite,
    pub phi_liquid_err: Finite,
    pub phi_liquid_model_err: Finite,
    pub phi_liquid_stat_err: Finite,
    pub residuals: Vec<Residual>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub suggest: Option<Vec<Suggestion>>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "present_finite_seq", deserialize_with = "present_seq")]
    pub suggest_phi: Option<Vec<f64>>,
    pub v_gas: Finite,
    pub v_gas_err: Finite,
    pub v_gas_model_err: Finite,
    pub v_gas_stat_err: Finite,
    pub v_liquid: Finite,
    pub v_liquid_err: Finite,
    pub v_liquid_model_err: Finite,
    pub v_liquid_stat_err: Finite,
    pub v_spinodal_gas: Finite,
    pub v_spinodal_gas_err: Finite,
    pub v_spinodal_gas_model_err: Finite,
    pub v_spinodal_gas_stat_err: Finite,
    pub v_spinodal_liquid: Finite,
    pub v_spinodal_liquid_err: Finite,
    pub v_spinodal_liquid_model_err: Finite,
    pub v_spinodal_liquid_stat_err: Finite,
}

/// P_EA under another covariance family (null: no loop).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Alternative {
    pub kernel: String,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
}

/// A field present (skipped when None by `skip_serializing_if`) whose value may be null.
fn present_finite_opt<S: serde::Serializer>(x: &Option<Option<f64>>, s: S) -> Result<S::Ok, S::Error> {
    finite_opt(&x.flatten(), s)
}

/// Reads a field [`present_finite_opt`] wrote: present, its value maybe null.
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Option<f64>>, D::Error> {
    Ok(Some(serde::Deserialize::deserialize(d)?))
}

fn present_seq<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    crate::analysis::json::nan_if_null_seq(d).map(Some)
}

fn present_finite_seq<S: serde::Serializer>(x: &Option<Vec<f64>>, s: S) -> Result<S::Ok, S::Error> {
    finite_seq(x.as_deref().unwrap_or_default(), s)
}

impl From<MaxwellResult> for MaxwellJson {
    fn from(r: MaxwellResult) -> Self {
        let v = r.value.quantities();
        let suggested = !r.suggest.is_empty();
        MaxwellJson {
            bootstrap_failures: r.bootstrap_failures,
            bootstrap_samples: r.bootstrap_samples,
            error_source: r.error_source.into(),
            fit_chi2_per_dof: Finite(r.chi2_per_dof),
            fit_degree: r.eos.degree(),
            fit_effective_parameters: Finite(r.effective_parameters),
            fit_kernel: r.eos.kernel().map(|k| k.name().into()),
            fit_length_scale_ln_v: r.length_scale_ln_v,
            fit_method: r.eos.method().into(),
            linear_p_ea_err_pa: suggested.then_some(r.linear_p_coex_err),
            model_alternatives: r.alternatives.iter().map(|&(k, p)| Alternative { kernel: k.name().into(), p_ea_pa: p }).collect(),
            model_err: Finite(r.model_errors.p_coex),
            n_points: r.n_points,
            p_ea_pa: Finite(v.p_coex),
            p_ea_err_pa: Finite(r.errors.p_coex),
            p_ea_model_err_pa: Finite(r.model_errors.p_coex),
            p_ea_stat_err_pa: Finite(r.stat_errors.p_coex),
            p_spinodal_gas_pa: Finite(v.p_spinodal_gas),
            p_spinodal_gas_err_pa: Finite(r.errors.p_spinodal_gas),
            p_spinodal_gas_model_err_pa: Finite(r.model_errors.p_spinodal_gas),
            p_spinodal_gas_stat_err_pa: Finite(r.stat_errors.p_spinodal_gas),
            p_spinodal_liquid_pa: Finite(v.p_spinodal_liquid),
            p_spinodal_liquid_err_pa: Finite(r.errors.p_spinodal_liquid),
            p_spinodal_liquid_model_err_pa: Finite(r.model_errors.p_spinodal_liquid),
            p_spinodal_liquid_stat_err_pa: Finite(r.stat_errors.p_spinodal_liquid),
            phi_gas: Finite(v.phi_gas),
            phi_gas_err: Finite(r.errors.phi_gas),
            phi_gas_model_err: Finite(r.model_errors.phi_gas),
            phi_gas_stat_err: Finite(r.stat_errors.phi_gas),
            phi_liquid: Finite(v.phi_liquid),
            phi_liquid_err: Finite(r.errors.phi_liquid),
            phi_liquid_model_err: Finite(r.model_errors.phi_liquid),
            phi_liquid_stat_err: Finite(r.stat_errors.phi_liquid),
            suggest_phi: suggested.then(|| r.suggest.iter().map(|s| s.phi).collect()),
            suggest: suggested.then_some(r.suggest),
            residuals: r.residuals,
            v_gas: Finite(v.v_gas),
            v_gas_err: Finite(r.errors.v_gas),
            v_gas_model_err: Finite(r.model_errors.v_gas),
            v_gas_stat_err: Finite(r.stat_errors.v_gas),
            v_liquid: Finite(v.v_liquid),
            v_liquid_err: Finite(r.errors.v_liquid),
            v_liquid_model_err: Finite(r.model_errors.v_liquid),
            v_liquid_stat_err: Finite(r.stat_errors.v_liquid),
            v_spinodal_gas: Finite(v.v_spinodal_gas),
            v_spinodal_gas_err: Finite(r.errors.v_spinodal_gas),
            v_spinodal_gas_model_err: Finite(r.model_errors.v_spinodal_gas),
            v_spinodal_gas_stat_err: Finite(r.stat_errors.v_spinodal_gas),
            v_spinodal_liquid: Finite(v.v_spinodal_liquid),
            v_spinodal_liquid_err: Finite(r.errors.v_spinodal_liquid),
            v_spinodal_liquid_model_err: Finite(r.model_errors.v_spinodal_liquid),
            v_spinodal_liquid_stat_err: Finite(r.stat_errors.v_spinodal_liquid),
        }
    }
}
