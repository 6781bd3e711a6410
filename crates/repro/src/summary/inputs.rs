//! What the summary reads of each analyzer's JSON in DIR/collect, as typed
//! structs: the fields it uses, by the analyzers' key names (docs/glossary.md),
//! with the keys an older granlog wrote as aliases so that a sweep directory
//! collected by it is still read. A number the analyzer wrote as null (not
//! finite) or left out reads as None.

use granlog_analysis::analysis::work::BlockSlope;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// DIR/collect/NAME as `T`, or None when absent or not of that shape.
pub(crate) fn read<T: DeserializeOwned>(dir: &Path, name: &str) -> Option<T> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("collect").join(name)).ok()?).ok()
}

/// `analyze maxwell --json`.
#[derive(Debug, Clone, Default, Deserialize)]
pub(crate) struct Maxwell {
    pub p_ea_pa: Option<f64>,
    pub p_ea_err_pa: Option<f64>,
    pub phi_gas: Option<f64>,
    pub phi_gas_err: Option<f64>,
    pub phi_liquid: Option<f64>,
    pub phi_liquid_err: Option<f64>,
    pub v_spinodal_gas: Option<f64>,
    pub v_spinodal_gas_err: Option<f64>,
    pub v_spinodal_liquid: Option<f64>,
    pub v_spinodal_liquid_err: Option<f64>,
    #[serde(alias = "linear_p_coex_err")]
    pub linear_p_ea_err_pa: Option<f64>,
    pub suggest: Option<Vec<Suggestion>>,
}

/// One density `analyze maxwell --suggest` names.
#[derive(Debug, Clone, Default, Deserialize)]
pub(crate) struct Suggestion {
    pub phi: Option<f64>,
    #[serde(alias = "expected_p_coex_err")]
    pub expected_p_ea_err_pa: Option<f64>,
}

impl Maxwell {
    /// The binodal `phi_gas`/`phi_liquid` (by name) with its error.
    pub fn binodal(&self, phase: &str) -> Option<(f64, f64)> {
        match phase {
            "phi_gas" => Some((self.phi_gas?, self.phi_gas_err?)),
            "phi_liquid" => Some((self.phi_liquid?, self.phi_liquid_err?)),
            _ => None,
        }
    }
}

/// `analyze lever --json`.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct Lever {
    pub slope: Option<f64>,
    pub n_runs: Option<u64>,
    pub phi_gas: Option<f64>,
    pub phi_gas_err: Option<f64>,
    pub phi_liquid: Option<f64>,
    pub phi_liquid_err: Option<f64>,
    pub chi2_per_dof: Option<f64>,
    pub r_squared: Option<f64>,
}

/// `analyze coexistence --json`: the runs (the pooled values are not read).
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct Coexistence {
    #[serde(default)]
    pub runs: Vec<CoexistenceRun>,
}

/// One long-cell run of `analyze coexistence --json`.
#[derive(Debug, Clone, Default, Deserialize)]
pub(crate) struct CoexistenceRun {
    #[serde(default)]
    pub path: String,
    #[serde(default)]
    pub separated: bool,
    pub classification_reason: Option<String>,
    pub phi_mean: Option<f64>,
    #[serde(alias = "p_star")]
    pub p_star_pa: Option<f64>,
    #[serde(alias = "p_star_err")]
    pub p_star_err_pa: Option<f64>,
    pub phi_gas_plateau: Option<f64>,
    pub phi_gas_plateau_err: Option<f64>,
    pub phi_gas_plateau_sys: Option<f64>,
    pub phi_liquid_plateau: Option<f64>,
    pub phi_liquid_plateau_err: Option<f64>,
    pub phi_liquid_plateau_sys: Option<f64>,
    pub gas_thermal_plateau: Option<bool>,
    pub liquid_thermal_plateau: Option<bool>,
    pub f_liquid: Option<f64>,
    pub f_liquid_err: Option<f64>,
    /// P_xx, the mechanically conserved component, beside ½(P_xx + P_yy).
    pub p_xx_pa: Option<f64>,
    pub p_xx_err_pa: Option<f64>,
}

/// `analyze phases --json` of one long run (Fig. 4 and the breathing mode).
#[derive(Debug, Clone, Default, Deserialize)]
pub(crate) struct Phases {
    pub breathing_period_s: Option<f64>,
    pub breathing_period_predicted_s: Option<f64>,
    pub p_liquid_minus_gas_pa: Option<f64>,
    pub p_liquid_minus_gas_err_pa: Option<f64>,
    /// P*'s error from blocks longer than the breathing period.
    pub p_star_err_breathing_pa: Option<f64>,
}

/// One entry of `analyze sizes --json`.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct SizesEntry {
    pub l_d: Option<f64>,
    pub point: SizesPoint,
    pub rel_to_largest: Option<f64>,
    pub rel_to_largest_err: Option<f64>,
}

/// The pooled point of a size entry (`p`, `p_err` before docs/glossary.md).
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct SizesPoint {
    pub phi: Option<f64>,
    #[serde(alias = "p")]
    pub p_pa: Option<f64>,
    #[serde(alias = "p_err")]
    pub p_err_pa: Option<f64>,
}

/// `analyze correlate --json`.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct Correlation {
    pub p_value: Option<f64>,
    /// One-sided zero-lag test of the predicted (negative) sign on block means.
    pub correlation_zero_lag_p_value: Option<f64>,
}

/// `analyze work --json`.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct Work {
    pub work_slope_predicted: Option<f64>,
    pub work_slope_measured: Option<f64>,
    pub work_slope_err: Option<f64>,
    pub work_slope_blocks: Option<Vec<BlockSlope>>,
    /// The errors-in-variables slope over the predicted one.
    pub work_ratio: Option<f64>,
    pub work_ratio_err: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn older_keys_and_nulls_read_as_the_glossarys() {
        let r: CoexistenceRun = serde_json::from_str(r#"{"path": "a.mcap", "separated": true, "p_star": 17.2, "p_star_err": 0.1, "phi_mean": null}"#).unwrap();
        assert_eq!((r.p_star_pa, r.p_star_err_pa, r.phi_mean), (Some(17.2), Some(0.1), None));
        let s: SizesPoint = serde_json::from_str(r#"{"phi": 0.1, "p": 12.0, "p_err": 0.2}"#).unwrap();
        assert_eq!((s.p_pa, s.p_err_pa), (Some(12.0), Some(0.2)));
        let m: Maxwell = serde_json::from_str(r#"{"p_ea_pa": 17.0, "p_ea_err_pa": 0.03, "linear_p_coex_err": 0.02, "suggest": [{"phi": 0.02, "expected_p_coex_err": 0.01}]}"#).unwrap();
        assert_eq!(m.linear_p_ea_err_pa, Some(0.02));
        assert_eq!(m.suggest.unwrap()[0].expected_p_ea_err_pa, Some(0.01));
    }
}
