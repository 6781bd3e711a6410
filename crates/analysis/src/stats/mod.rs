//! The statistics every analyzer (and the reproduction's summary) shares,
//! each written once and tested against reference values computed outside
//! granlog (numpy/scipy, see each module's tests):
//!
//! - [`moments`]: mean, sample standard deviation, naive standard error.
//! - [`line`]: straight-line fits, ordinary and inverse-variance weighted
//!   (errors scaled by sqrt(χ²/dof) when that exceeds 1).
//! - [`means`]: the inverse-variance weighted mean.
//! - [`fisher`]: Fisher's combination of independent p-values.
//! - [`block`]: errors of the mean of correlated series by block averaging
//!   (Flyvbjerg–Petersen), beyond the autocorrelation time or a given length.
//! - [`corr`]: autocorrelation time, cross-correlation functions, and the
//!   autocorrelation of a gapped series once its slow motion is removed.

pub mod block;
pub mod corr;
pub mod fisher;
pub mod line;
pub mod means;
pub mod moments;

pub use block::{RunError, block_error, block_error_beyond, block_means, run_error};
pub use corr::{autocorrelation_time, cross_correlation, detrended_autocorrelation, pearson};
pub use fisher::{chi2_sf_even, fisher_combination};
pub use line::{LineFit, WeightedLineFit, line_fit, weighted_line_fit};
pub use means::{WeightedMean, inverse_variance_mean};
pub use moments::{mean, std_dev, std_error};
