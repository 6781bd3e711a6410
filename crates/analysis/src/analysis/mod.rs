//! The paper's analyses, computed from recorded logs alone (docs/physics.md §5).
//! Reads logs through [`crate::replay::typed`]; never imports the simulator.
//!
//! - [`eos`]: P(v) from small cells, pooled over seeds.
//! - [`maxwell`]: the equal-areas construction in v, with bootstrap errors.
//! - [`long`]: one pass over a long-cell log (phase regions, profiles, blocks).
//! - [`coexistence`]: binodals, P*, interface, f_l, P_xx flatness; the lever rule.
//! - [`phases`]: per-phase P̄ against v over time, against the EOS.
//! - [`breathing`]: the liquid's breathing mode against 4L/c, P_l − P_g at
//!   several block lengths, P*'s error with blocks beyond the breathing period.
//! - [`correlate`]: pressure fluctuations against interface displacement.
//! - [`zero_lag`]: the one-sided zero-lag test and low-frequency coherence.
//! - [`work`]: the quadratic work model against the measured fluctuations.
//! - [`compare`]: P_EA against P*, binodals predicted against measured.
//! - [`sizes`]: P against cell size at fixed φ̄.
//! - [`runs`]: the same run never pooled twice; a run's own error of the mean.
//! - [`json`]: how the results above are written as JSON.

pub mod breathing;
pub mod coexistence;
pub mod compare;
pub mod correlate;
pub mod eos_spread;
pub mod eos;
pub mod gp;
pub mod json;
pub mod long;
pub mod maxwell;
pub mod phases;
pub mod runs;
pub mod sizes;
pub mod work;
pub mod zero_lag;

use crate::error::Result;
use rayon::prelude::*;
use std::path::PathBuf;

/// Applies `f` to every path in parallel (rayon), keeping the input order;
/// the first error wins.
pub fn par_map<T: Send>(paths: &[PathBuf], f: impl Fn(&PathBuf) -> Result<T> + Sync + Send) -> Result<Vec<T>> {
    paths.par_iter().map(f).collect()
}
