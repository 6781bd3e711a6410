//! The work model's prediction carries the EOS fit's error: g_l is the
//! slope of the fit near the liquid's density, close to where the small
//! cells pack, and moves with the fit. It is made as P_EA's error is
//! (`maxwell`, step 4): the prediction repeated on curves drawn from the
//! GP's posterior (data noise, interpolation, hyperparameters), their
//! standard deviation the statistical part; the largest shift under the
//! other covariance families (Matérn-3/2, squared exponential) the model
//! part; and the fit range's part, the shift when the fit leaves out its
//! densest row (docs/claims.md: the liquid's density lies near the top of
//! the fitted range, and what the smoother does there is set by the rows
//! it has on either side).

use super::{Prediction, prediction};
use crate::analysis::gp::Kernel;
use crate::analysis::long::LongRun;
use crate::analysis::maxwell::{SmoothEos, grid_x};
use crate::error::Result;
use crate::math::numeric::Normal;

/// The EOS error of run `r`'s predicted slope, from the EOS points
/// (v, p, p_err) the fit is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionError {
    /// The prediction from the fit itself (Matérn-5/2, as `work` uses).
    pub slope: f64,
    /// Standard deviation over the posterior curves whose prediction exists.
    pub stat: f64,
    /// Largest |shift| under the other covariance families.
    pub model: f64,
    /// |shift| when the fit leaves out its densest row; NaN where it then
    /// has no prediction (the liquid's density past its densest row, or no
    /// loop): the error is then undetermined.
    pub range: f64,
    /// Posterior curves drawn, and those without a prediction (no loop, or
    /// P* off a branch).
    pub samples: usize,
    pub failures: usize,
}

impl PredictionError {
    /// stat ⊕ model ⊕ range; NaN where the range part is undetermined.
    pub fn total(&self) -> f64 {
        self.stat.hypot(self.model).hypot(self.range)
    }
}

pub fn prediction_error(r: &LongRun, v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<PredictionError> {
    let (eos, gp) = SmoothEos::fit_gp(v, p, p_err, Kernel::Matern52)?;
    let base = prediction(r, &eos)?.slope;
    let xs = grid_x(eos.v_min, eos.v_max);
    let mut rng = Normal::new(seed);
    let drawn = gp.samples(&xs, samples, &mut rng);
    let slopes: Vec<f64> = drawn
        .into_iter()
        .filter_map(|c| prediction(r, &SmoothEos::from_grid(eos.v_min, eos.v_max, c, Some(Kernel::Matern52))).ok().map(|q: Prediction| q.slope))
        .filter(|s| s.is_finite())
        .collect();
    let stat = if slopes.len() >= 2 { crate::stats::std_dev(&slopes) } else { f64::NAN };
    let model = [Kernel::Matern32, Kernel::SquaredExponential]
        .into_iter()
        .filter_map(|k| SmoothEos::fit_gp(v, p, p_err, k).ok().and_then(|(e, _)| prediction(r, &e).ok()))
        .map(|q| (q.slope - base).abs())
        .fold(0.0, f64::max);
    let range = without_densest(v, p, p_err)
        .and_then(|(v, p, e)| SmoothEos::fit_gp(&v, &p, e.as_deref(), Kernel::Matern52).ok())
        .and_then(|(e, _)| prediction(r, &e).ok())
        .map_or(f64::NAN, |q| (q.slope - base).abs());
    Ok(PredictionError { slope: base, stat, model, range, samples, failures: samples - slopes.len() })
}

/// The EOS points without the densest one (the smallest v).
type Rows = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);
fn without_densest(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Option<Rows> {
    let densest = (0..v.len()).min_by(|&a, &b| v[a].total_cmp(&v[b]))?;
    let keep = |x: &[f64]| -> Vec<f64> { x.iter().enumerate().filter(|&(i, _)| i != densest).map(|(_, &y)| y).collect() };
    Some((keep(v), keep(p), p_err.map(keep)))
}
