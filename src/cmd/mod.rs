//! One file per verb: each parses nothing itself (clap did), calls the
//! library and prints. `main.rs` dispatches.

pub mod analyze;
pub mod bench;
pub mod config;
pub mod info;
pub mod recover;
pub mod run;
pub mod thermo;

use crate::cli::ConfigSource;
use granlog::config::{self as cfg, RunConfig};

/// The resolved config of `--preset`/`--config`/`--set`, with `extra`
/// overrides after the user's.
pub fn resolve(source: &ConfigSource, extra: &[String]) -> granlog::Result<RunConfig> {
    let mut sets = source.sets.clone();
    sets.extend_from_slice(extra);
    let raw = cfg::load(source.preset.as_deref(), source.config.as_deref(), &sets)?;
    cfg::resolve(raw)
}
