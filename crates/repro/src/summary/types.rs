//! The typed `Summary` that summary.json serialises. Fields in the order the
//! physics reads (small cells, t_c → 0, phase diagram, long cells, sizes, ε,
//! fluctuations, bookkeeping); the file's keys are sorted by the serialiser
//! ([`granlog_analysis::analysis::json::to_string_pretty_sorted`]).
//! Pressures in Pa, densities as volume fractions, `_err` one standard
//! error; a value the runs cannot give yet is null (None), with the reason
//! in `missing`. Non-finite numbers are written as null.

use crate::refine::Params;
use granlog_analysis::analysis::json::finite_opt;
use granlog_analysis::analysis::breathing::BalanceBlocks;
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
    /// Other forms in t_c through the same soft series, and the event
    /// engine's P_EA (t_c = 0 measured) against each.
    pub tc_forms: Vec<TcForm>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_event_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_event_err_pa: Option<f64>,
    /// The form whose t_c = 0 value the event value selects (docs/claims.md).
    pub tc_form_selected: Option<String>,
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
    /// P* against P_EA at each amplitude (ε 0.8, the longest cells).
    pub amplitudes: Vec<AmplitudeRow>,
    /// `analyze lever` on one collect group (the figure collect/lever-*.png).
    pub lever: Option<LeverSummary>,
    /// The lever rule per amplitude over every separated reference cell
    /// there, all starts pooled: what the lever row judges.
    #[serde(default)]
    pub levers: Vec<LeverAmplitude>,
    pub sizes: Vec<SizeRow>,
    pub restitution: Vec<RestitutionRow>,
    /// Where the small-cell P(v) has a loop, per (ε, A, t_c).
    pub eps_map: Vec<EpsCell>,
    /// Fisher's combination of `correlation_p_values`.
    #[serde(serialize_with = "finite_opt")]
    pub correlation_p_value: Option<f64>,
    pub correlation_p_values: Vec<TaskPValue>,
    /// Fisher's combination of the runs' one-sided zero-lag p-values.
    #[serde(serialize_with = "finite_opt")]
    pub correlation_zero_lag_p_value: Option<f64>,
    /// The work slope of the run with the smallest relative error.
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_predicted: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_measured: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub work_slope_err: Option<f64>,
    pub work_slopes: Vec<WorkSlope>,
    /// Inverse-variance mean over the runs of measured/predicted slope.
    #[serde(serialize_with = "finite_opt")]
    pub work_ratio: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub work_ratio_err: Option<f64>,
    /// The pooled ratio's error from the predictions' EOS errors, taken as
    /// fully correlated between runs (one EOS per amplitude): their mean
    /// with the pooled ratio's weights. Absent where no run has it.
    #[serde(default, serialize_with = "finite_opt", skip_serializing_if = "Option::is_none")]
    pub work_ratio_eos_err: Option<f64>,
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

/// A weighted straight line in x = t_c^exponent through the soft t_c series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TcForm {
    /// "t_c", "t_c^1.5", "t_c^2" or "sqrt(t_c)".
    pub form: String,
    pub exponent: f64,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc0_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_tc0_err_pa: Option<f64>,
    /// χ² of the fit, with (points − 2) degrees of freedom.
    #[serde(serialize_with = "finite_opt")]
    pub chi2: Option<f64>,
    /// (event P_EA − this t_c = 0 value) / their combined error.
    #[serde(serialize_with = "finite_opt")]
    pub event_z: Option<f64>,
}

/// P* and P_EA at one amplitude (ε 0.8, the longest cells, one engine).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmplitudeRow {
    pub amplitude_d: f64,
    /// The long and small cells' contact time (0: the event engine).
    pub contact_time_s: f64,
    /// Mean P* of the separated runs; error the standard error over them
    /// (≥ 3), else the largest per-run error.
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa: Option<f64>,
    pub n_runs: usize,
    pub n_separated: usize,
    /// Distinct seeds among the runs.
    pub n_seeds: usize,
    /// The separated runs split by their bed, as a description beside the
    /// row (docs/claims.md: the rule keeps every separated run and does not
    /// read this).
    #[serde(default)]
    pub by_bed: BedSplit,
}

/// Separated runs of one amplitude by the whole-cell pressure's
/// autocorrelation: `bouncing` where lag 2 is above lag 1 (the bed bounces
/// at half the drive frequency), `steady` where it is not, and the runs
/// without the two keys (analysed before them, logs gone) by task.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BedSplit {
    pub steady: BedGroup,
    pub bouncing: BedGroup,
    pub unknown_tasks: Vec<usize>,
}

/// P* over one group of runs, by the row's estimator.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BedGroup {
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    pub tasks: Vec<usize>,
}

/// One cell of the ε map: whether the small-cell P(v) has a loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpsCell {
    pub restitution: f64,
    pub amplitude_d: f64,
    pub contact_time_s: f64,
    /// null: the curve is not whole yet.
    #[serde(rename = "loop")]
    pub has_loop: Option<bool>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_ea_err_pa: Option<f64>,
    /// Where P(v) has a loop but equal areas has no construction inside the
    /// sampled densities: why (`maxwell`'s reason).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_equal_areas: Option<String>,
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
    pub seed: u64,
    /// "random", "slab-near" or "slab-off": a slab whose liquid density is
    /// within 20 % of the equal-areas liquid binodal at its amplitude is
    /// near (null: no binodal to judge by, or another placement).
    pub start: Option<String>,
    pub length_d: f64,
    pub width_d: f64,
    pub restitution: f64,
    pub amplitude_d: f64,
    /// 0: the event engine.
    pub contact_time_s: f64,
    /// Skipped (relaxation) and averaged simulated time, as the group set them.
    #[serde(serialize_with = "finite_opt")]
    pub relax_s: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub average_s: Option<f64>,
    /// Where the run's averaged span starts (`coexistence`'s `span_start_s`):
    /// `relax_s`, or later where the interface count changed after it.
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub span_start_s: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_mean: Option<f64>,
    pub separated: bool,
    pub classification_reason: Option<String>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_pa: Option<f64>,
    /// P*'s region-choice systematic (the bulk regions' bounds moved).
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub p_star_sys_pa: Option<f64>,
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
    /// The dividing-surface systematic of f_l (tanh midpoint against the
    /// equimolar surface), the lever rule's f_l from the run's plateaus, and
    /// f_l − f_lever as the liquid's and the gas's terms (they sum to it).
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub liquid_fraction_equimolar: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub liquid_fraction_dividing_sys: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub liquid_fraction_lever: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub liquid_fraction_shortfall_liquid: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub liquid_fraction_shortfall_gas: Option<f64>,
    /// P_xx, the mechanically conserved component.
    #[serde(serialize_with = "finite_opt")]
    pub p_xx_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_xx_err_pa: Option<f64>,
    /// The whole-cell pressure's autocorrelation at lags of one and two
    /// drive periods, slow motion removed (`analyze coexistence`): lag 2
    /// near +1 and above lag 1 marks a bed bouncing at half the drive
    /// frequency. Absent for runs analysed before the key, whose logs are gone.
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub p_cell_autocorrelation_lag1: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub p_cell_autocorrelation_lag2: Option<f64>,
    /// The liquid slab's acoustic (breathing) mode, measured and 4L/c.
    #[serde(serialize_with = "finite_opt")]
    pub breathing_period_s: Option<f64>,
    /// Half a periodogram bin, as a period.
    #[serde(default, serialize_with = "finite_opt")]
    pub breathing_period_err_s: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub breathing_period_predicted_s: Option<f64>,
    /// From the EOS error of the liquid's sound speed (null where not
    /// computed or undetermined).
    #[serde(default, serialize_with = "finite_opt")]
    pub breathing_period_predicted_err_s: Option<f64>,
    /// P_l − P_g on 60-period blocks (the Fig. 4 caption's "at each time").
    #[serde(serialize_with = "finite_opt")]
    pub p_liquid_minus_gas_pa: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub p_liquid_minus_gas_err_pa: Option<f64>,
    /// P*'s error from blocks longer than the breathing period.
    #[serde(serialize_with = "finite_opt")]
    pub p_star_err_breathing_pa: Option<f64>,
    /// P_l − P_g over blocks of the drive period, 20 and 60 periods.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub p_liquid_minus_gas_blocks: Vec<BalanceBlocks>,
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

/// The lever rule at one amplitude: f_l (tanh midpoints) against φ̄ over
/// the separated ε 0.8 cells of the reference length and contact time,
/// every start and seed pooled (docs/claims.md, lever).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeverAmplitude {
    pub amplitude_d: f64,
    pub n_runs: usize,
    pub n_seeds: usize,
    /// Distinct mean densities: a line is tested from 3.
    pub n_densities: usize,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_err: Option<f64>,
    /// How far the end point moves with the equimolar dividing surface.
    #[serde(serialize_with = "finite_opt")]
    pub phi_gas_dividing_sys: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_err: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub phi_liquid_dividing_sys: Option<f64>,
    /// χ²/(n − 2) of the weighted fit (null: unweighted or n < 3).
    #[serde(serialize_with = "finite_opt")]
    pub chi2_per_dof: Option<f64>,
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
    /// Runs pooled, those whose x-profile contrast says separated, and the
    /// largest contrast (`analyze sizes`; absent before it measured them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_runs: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_separated: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub x_contrast: Option<f64>,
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
    #[serde(serialize_with = "finite_opt")]
    pub zero_lag_p_value: Option<f64>,
    /// The zero-lag correlation of block means, and the low-frequency
    /// coherence with its surrogate p-value (reported, not used for the verdict).
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub correlation_zero_lag: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub coherence_low: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", serialize_with = "finite_opt")]
    pub coherence_low_p_value: Option<f64>,
}

/// A run's work slope, predicted and measured, and over every block length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkSlope {
    pub task: usize,
    pub predicted: f64,
    pub measured: f64,
    pub err: f64,
    pub blocks: Option<Vec<BlockSlope>>,
    #[serde(serialize_with = "finite_opt")]
    pub ratio: Option<f64>,
    #[serde(serialize_with = "finite_opt")]
    pub ratio_err: Option<f64>,
    /// The ratio's error from the prediction's EOS error (absent in older
    /// JSON).
    #[serde(default, serialize_with = "finite_opt", skip_serializing_if = "Option::is_none")]
    pub ratio_eos_err: Option<f64>,
    /// The prediction's EOS error was computed but its fit-range part could
    /// not be (the EOS fit without its densest row has no prediction): the
    /// run is left out of the pooled ratio (docs/claims.md).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub eos_err_undetermined: bool,
}

impl WorkSlope {
    /// Whether the run's ratio enters the pooled verdict.
    pub fn pooled(&self) -> bool {
        self.ratio.is_some() && self.ratio_err.is_some() && !self.eos_err_undetermined
    }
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
