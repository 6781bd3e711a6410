//! The equal-areas (Maxwell) construction on P(v), done in v = 1/φ.
//!
//! Method (also in docs/analysis.md):
//! 1. Smooth fit. By default a Gaussian process of P in x = ln v
//!    ([`super::gp`]): Matérn-5/2 covariance plus a straight line, each
//!    point weighted by its own P_err, the amplitude and length scale
//!    averaged over their posterior. Chosen by the calibration study in
//!    `crates/analysis/tests/maxwell_calibration.rs` (known loops, the quick protocol's
//!    sampling and noise), where a global polynomial missed the sharp
//!    gas-side peak. `--method chebyshev` keeps the older fit: a Chebyshev
//!    series in ln v whose degree minimises the leave-one-out error.
//! 2. Spinodals: the local minimum (liquid side, smaller v) and the local
//!    maximum (gas side) of the curve, from sign changes of dP/dv refined by
//!    bisection. Of several extrema the pair with the largest rise is the loop.
//! 3. Binodals: P_EA in (P(v_sl), P(v_sg)) such that with P(v_l) = P(v_g) =
//!    P_EA on the outer branches ∫_{v_l}^{v_g} (P − P_EA) dv = 0. That
//!    integral falls monotonically with P_EA, so bisection finds it.
//! 4. Errors. GP: the construction is repeated on curves drawn from the
//!    posterior (data noise, interpolation between points and the
//!    hyperparameters' spread), and their standard deviation is the
//!    statistical error; the model error is the largest shift of the
//!    result when the covariance family is changed (Matérn-3/2, squared
//!    exponential); the reported error is both in quadrature. Chebyshev:
//!    a parametric bootstrap at the selected degree, no model error.
//!
//! Step 1 is in `smooth.rs`, step 4 in `resample.rs`; steps 2 and 3 are
//! [`construct`], here.

mod resample;
mod smooth;
mod view;

pub use view::{Alternative, MaxwellJson};

pub use smooth::{EosMethod, GRID_NODES, MAX_DEGREE, MIN_DEGREE, SmoothEos, grid_x};

use super::gp::Kernel;
use crate::error::{Error, Result};
use crate::math::numeric::bisect;
use resample::{maxwell_chebyshev, maxwell_gp};

/// The equal-areas result for one curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Construction {
    pub p_coex: f64,
    pub v_liquid: f64,
    pub v_gas: f64,
    pub v_spinodal_liquid: f64,
    pub v_spinodal_gas: f64,
    pub p_spinodal_liquid: f64,
    pub p_spinodal_gas: f64,
}

impl Construction {
    /// The nine results by name (φ = 1/v).
    pub fn quantities(&self) -> Quantities {
        Quantities::from_array(self.values())
    }

    /// The same, as the resampling loops accumulate them.
    pub fn values(&self) -> [f64; 9] {
        [
            self.p_coex,
            self.v_liquid,
            self.v_gas,
            1.0 / self.v_liquid,
            1.0 / self.v_gas,
            self.v_spinodal_liquid,
            self.v_spinodal_gas,
            self.p_spinodal_liquid,
            self.p_spinodal_gas,
        ]
    }
}

/// The nine results of an equal-areas construction, by name: their values
/// (`Construction::quantities`) or one kind of their errors.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Quantities {
    pub p_coex: f64,
    pub v_liquid: f64,
    pub v_gas: f64,
    pub phi_liquid: f64,
    pub phi_gas: f64,
    pub v_spinodal_liquid: f64,
    pub v_spinodal_gas: f64,
    pub p_spinodal_liquid: f64,
    pub p_spinodal_gas: f64,
}

impl Quantities {
    /// From the [`KEYS`]-ordered array the resampling loops fill.
    pub fn from_array(a: [f64; 9]) -> Self {
        let [p_coex, v_liquid, v_gas, phi_liquid, phi_gas, v_spinodal_liquid, v_spinodal_gas, p_spinodal_liquid, p_spinodal_gas] = a;
        Quantities { p_coex, v_liquid, v_gas, phi_liquid, phi_gas, v_spinodal_liquid, v_spinodal_gas, p_spinodal_liquid, p_spinodal_gas }
    }

    pub fn to_array(&self) -> [f64; 9] {
        [
            self.p_coex,
            self.v_liquid,
            self.v_gas,
            self.phi_liquid,
            self.phi_gas,
            self.v_spinodal_liquid,
            self.v_spinodal_gas,
            self.p_spinodal_liquid,
            self.p_spinodal_gas,
        ]
    }

    /// (key, value) pairs, in [`KEYS`] order.
    pub fn named(&self) -> [(&'static str, f64); 9] {
        let a = self.to_array();
        std::array::from_fn(|k| (KEYS[k], a[k]))
    }
}

/// The JSON keys of [`Quantities`], in its field order (docs/glossary.md);
/// each has its total error under [`err_key`].
pub const KEYS: [&str; 9] = [
    "p_ea_pa",
    "v_liquid",
    "v_gas",
    "phi_liquid",
    "phi_gas",
    "v_spinodal_liquid",
    "v_spinodal_gas",
    "p_spinodal_liquid_pa",
    "p_spinodal_gas_pa",
];

/// The key of the total error of a [`KEYS`] quantity: `x_err`, or
/// `x_err_pa` for a pressure `x_pa`.
pub fn err_key(key: &str) -> String {
    match key.strip_suffix("_pa") {
        Some(base) => format!("{base}_err_pa"),
        None => format!("{key}_err"),
    }
}

/// Equal areas on a smooth curve.
pub fn construct(eos: &SmoothEos) -> Result<Construction> {
    let ext = eos.extrema();
    let mut best: Option<(f64, f64, f64)> = None;
    for (i, &(va, a_min)) in ext.iter().enumerate() {
        if !a_min {
            continue;
        }
        for &(vb, b_min) in &ext[i + 1..] {
            if b_min {
                continue;
            }
            let rise = eos.p(vb) - eos.p(va);
            if rise > 0.0 && best.is_none_or(|b| rise > b.2) {
                best = Some((va, vb, rise));
            }
        }
    }
    let Some((v_sl, v_sg, _)) = best else {
        return Err(Error::Analysis(format!(
            "no van der Waals loop: the fitted P(v) has no local minimum followed by a local maximum \
             on v = {:.4}..{:.4} (monotonic curve); no equal-areas construction exists",
            eos.v_min, eos.v_max
        )));
    };
    let (p_sl, p_sg) = (eos.p(v_sl), eos.p(v_sg));
    // The tie line must cut both outer branches inside the data.
    let lo = p_sl.max(eos.p(eos.v_max));
    let hi = p_sg.min(eos.p(eos.v_min));
    if !(hi > lo) {
        return Err(Error::Analysis(format!(
            "the EOS does not extend far enough past the loop: a tie line between P = {p_sl:.4e} and {p_sg:.4e} Pa \
             must meet both outer branches inside v = {:.4}..{:.4}; add points at smaller and larger v",
            eos.v_min, eos.v_max
        )));
    }
    let area = |level: f64| -> Option<(f64, f64, f64)> {
        let vl = eos.solve(eos.v_min, v_sl, level)?;
        let vg = eos.solve(v_sg, eos.v_max, level)?;
        Some((eos.integral(vl, vg) - level * (vg - vl), vl, vg))
    };
    let eps = 1e-9 * (hi - lo);
    let (a_lo, a_hi) = (area(lo + eps), area(hi - eps));
    let (Some(a_lo), Some(a_hi)) = (a_lo, a_hi) else {
        return Err(Error::Analysis("equal areas: the tie line does not meet the outer branches".into()));
    };
    if !(a_lo.0 > 0.0 && a_hi.0 < 0.0) {
        return Err(Error::Analysis(format!(
            "equal areas: no balancing pressure inside the sampled range (area {:.3e} at P = {lo:.4e}, {:.3e} at {hi:.4e}); \
             extend the EOS past the binodals",
            a_lo.0, a_hi.0
        )));
    }
    let p_coex = bisect(lo + eps, hi - eps, |l| area(l).map_or(f64::NAN, |a| a.0))
        .ok_or_else(|| Error::Analysis("equal areas: bisection failed".into()))?;
    let (_, v_liquid, v_gas) = area(p_coex).ok_or_else(|| Error::Analysis("equal areas: lost the tie line".into()))?;
    Ok(Construction { p_coex, v_liquid, v_gas, v_spinodal_liquid: v_sl, v_spinodal_gas: v_sg, p_spinodal_liquid: p_sl, p_spinodal_gas: p_sg })
}

/// How to run the construction.
#[derive(Debug, Clone, Copy)]
pub struct MaxwellOptions {
    pub method: EosMethod,
    /// Posterior curves (GP) or bootstrap replicates (Chebyshev).
    pub samples: usize,
    pub seed: u64,
    /// Densities to suggest for new runs (0: none).
    pub suggest: usize,
}

impl Default for MaxwellOptions {
    fn default() -> Self {
        MaxwellOptions { method: EosMethod::Gp, samples: 200, seed: 1, suggest: 0 }
    }
}

/// One data point against the fitted curve (fields in the sorted order of
/// their JSON keys, see [`super::json`]).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Residual {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_err_pa: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_fit_pa: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_pa: f64,
    /// (P − P_fit)/P_err.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub pull: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub v: f64,
}

/// A density whose new run would most reduce σ(P_EA) (fields in the sorted
/// order of their JSON keys).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Suggestion {
    /// The expected σ(P_EA) once this and the suggestions before it are
    /// run (linearised, at the most probable hyperparameters), Pa.
    #[serde(rename = "expected_p_ea_err_pa", alias = "expected_p_coex_err", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub expected_p_coex_err: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub v: f64,
}

/// Construction with errors. Serialises as [`view::MaxwellJson`]: the
/// `analyze maxwell --json` object.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(into = "view::MaxwellJson")]
pub struct MaxwellResult {
    pub eos: SmoothEos,
    pub value: Construction,
    /// Total errors (statistical and model in quadrature).
    pub errors: Quantities,
    /// Standard deviations over the posterior curves or bootstrap replicates.
    pub stat_errors: Quantities,
    /// Largest shift under another covariance family (GP); 0 for Chebyshev.
    pub model_errors: Quantities,
    /// P_EA of each alternative covariance family (None: no loop).
    pub alternatives: Vec<(Kernel, Option<f64>)>,
    pub bootstrap_samples: usize,
    pub bootstrap_failures: usize,
    /// Where the resampling widths came from: "P_err" or "fit residuals".
    pub error_source: &'static str,
    pub n_points: usize,
    pub chi2_per_dof: f64,
    /// Parameters the fit spends: degree + 1, or the GP's tr(K (K+Σ)⁻¹).
    pub effective_parameters: f64,
    /// The most probable GP length scale, in ln v.
    pub length_scale_ln_v: Option<f64>,
    pub residuals: Vec<Residual>,
    pub suggest: Vec<Suggestion>,
    /// Linearised σ(P_EA) with the present points (the start of `suggest`).
    pub linear_p_coex_err: Option<f64>,
}

pub fn maxwell(v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<MaxwellResult> {
    maxwell_with(v, p, p_err, MaxwellOptions { samples, seed, ..MaxwellOptions::default() })
}

pub fn maxwell_with(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    match o.method {
        EosMethod::Chebyshev => maxwell_chebyshev(v, p, p_err, o),
        EosMethod::Gp => maxwell_gp(v, p, p_err, o),
    }
}
