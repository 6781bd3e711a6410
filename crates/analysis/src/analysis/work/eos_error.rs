//! The work model's prediction carries the EOS fit's error: g_l is the
//! slope of the fit near the liquid's density, close to where the small
//! cells pack, and moves with the fit ([`eos_spread`]).

use super::prediction;
use crate::analysis::eos_spread::{EosSpread, eos_spread};
use crate::analysis::long::LongRun;
use crate::error::Result;

/// The EOS error of a run's predicted slope (`value`, gas particles per Pa).
pub type PredictionError = EosSpread;

/// The EOS error of run `r`'s predicted slope, from the EOS points
/// (v, p, p_err) the fit is made of.
pub fn prediction_error(r: &LongRun, v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<PredictionError> {
    eos_spread(v, p, p_err, samples, seed, |eos| prediction(r, eos).map(|q| q.slope))
}
