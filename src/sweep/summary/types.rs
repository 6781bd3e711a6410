//! The typed `Summary` that summary.json serialises. Fields in the order the
//! physics reads (small cells, t_c → 0, phase diagram, long cells, sizes, ε,
//! fluctuations, bookkeeping); the file's keys are sorted by the serialiser
//! ([`granlog_analysis::analysis::json::to_string_pretty_sorted`]).
//! Pressures in Pa, densities as volume fractions, `_err` one standard
//! error; a value the runs cannot give yet is null (None), with the reason
//! in `missing`. Non-finite numbers are written as null.

use crate::sweep::refine::Params;
use granlog_analysis::analysis::json::finite_opt;
use granlog_analysis::analysis::work::BlockSlope;
use serde::{Deserialize, Serialize};

/// The protocol's headline numbers (summary.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub protocol: Option<String>,
    pub tasks: usize,
    pub tasks_complete: usize,
    /// Particle-steps of the complete runs.
    pub particle_steps: f64,
    /// The protocol's reference contact time.
    #[serde(serialize_with = "finite_opt")]
    pub contact_time_s: Option<f64>,
    /// Equal areas on the reference drive's small-cell curve.
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa: Option<f64>,
    /// P_EA at every contact time of the reference drive (A 2.1 d, ε 0.8).
    pub contact_times: Vec<ContactTime>,
    #[serde(flatten)]
    pub tc0: TcLimit,
    pub phase_diagram: Vec<PhasePoint>,
    /// Inverse-variance mean of the separated reference long cells' P*.
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    pub p_star_runs: usize,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_length_d: Option<f64>,
    pub long_runs: Vec<LongRun>,
    pub lever: Option<LeverSummary>,
    pub sizes: Vec<SizeRow>,
    pub restitution: Vec<RestitutionRow>,
    /// Fisher's combination of `correlation_p_values`.
    #[serde(serialize_with = "finite_opt")]
    pub correlation_p_value: Option<f64>,
    pub correlation_p_values: Vec<TaskPValue>,
    /// The work slope of the run with the smallest relative error.
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_predicted: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_measured: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_err: Option<f64>,
    pub work_slopes: Vec<WorkSlope>,
    pub refinement: Vec<RefinementRow>,
    pub incomplete_curves: Vec<PartialCurve>,
    pub unstable_runs: Vec<UnstableCurve>,
    pub missing: Vec<String>,
}

/// P_EA at one contact time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactTime {
    pub contact_time_s: f64,
    pub p_ea_pa: f64,
    pub p_ea_err_pa: f64,
}

/// The t_c → 0 limits: weighted straight lines in t_c through the
/// reference drive's equal-areas results (≥ 3 contact times).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TcLimit {
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc0_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc0_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc_slope_pa_per_s: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc_slope_err_pa_per_s: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc_fit_chi2_per_dof: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_tc0: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_tc0_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_tc0: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_tc0_err: Option<f64>,
}

/// Binodals, spinodals and P_EA of one amplitude (ε 0.8, the protocol's t_c).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhasePoint {
    pub amplitude_d: f64,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_spinodal_gas: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_spinodal_gas_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_spinodal_liquid: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_spinodal_liquid_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa: Option<f64>,
}

/// One long-cell run with its classification and plateaus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LongRun {
    pub task: usize,
    pub length_d: f64,
    pub width_d: f64,
    pub restitution: f64,
    pub amplitude_d: f64,
    #[serde(serialize_with = "finite_opt")]
    pub phi_mean: Option<f64>,
    pub separated: bool,
    pub classification_reason: Option<String>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_err: Option<f64>,
    /// The plateaus' region-choice systematics.
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_sys: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_sys: Option<f64>,
    /// Whether each phase reached a flat kinetic temperature (its bulk).
    pub gas_thermal_plateau: Option<bool>,
    pub liquid_thermal_plateau: Option<bool>,
    #[serde(serialize_with = "finite_opt")]
    pub liquid_fraction: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub liquid_fraction_err: Option<f64>,
}

/// The lever rule over the reference drive's longest cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeverSummary {
    pub curve: String,
    pub length_d: f64,
    pub n_runs: Option<u64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub chi2_per_dof: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub r_squared: Option<f64>,
}

/// One point of a size series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizeRow {
    #[serde(serialize_with = "finite_opt")]
    pub length_d: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_mean: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub rel_to_largest: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub rel_to_largest_err: Option<f64>,
}

/// One (ε, t_c) at A 2.1 d, beside ε 0.8 at the same t_c.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestitutionRow {
    pub restitution: f64,
    pub contact_time_s: f64,
    /// Whether the small-cell P(v) has a loop (null: the curve is not whole).
    #[serde(rename = "loop")]
    pub has_loop: Option<bool>,
    pub eos_curve: Option<String>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_eps_0p8_same_tc_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_eps_0p8_same_tc_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_over_eps_0p8: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_over_eps_0p8_err: Option<f64>,
}

/// A run's correlation p-value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskPValue {
    pub task: usize,
    pub p_value: f64,
}

/// A run's work slope, predicted and measured, and over every block length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkSlope {
    pub task: usize,
    pub predicted: f64,
    pub measured: f64,
    pub err: f64,
    pub blocks: Option<Vec<BlockSlope>>,
}

/// σ(P_EA) of one refined curve before, as predicted, and as found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinementRow {
    pub curve: String,
    pub parameters: Params,
    pub phi_added: Vec<f64>,
    pub seeds: Vec<u64>,
    pub p_ea_pa_before: f64,
    pub p_ea_err_pa_before: f64,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa_expected: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa_after: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa_after: Option<f64>,
    pub runs_complete: Option<usize>,
    pub runs: Option<usize>,
    pub finished: bool,
}

/// A small-cell curve whose runs have not all finished.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartialCurve {
    pub curve: String,
    pub parameters: Params,
    pub runs_complete: usize,
    pub runs: usize,
}

/// A small-cell curve with runs stopped as numerically unstable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnstableCurve {
    pub curve: String,
    pub parameters: Params,
    pub unstable: usize,
    pub runs: usize,
}
