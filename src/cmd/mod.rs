//! One file per verb: each parses nothing itself (clap did), calls the
//! library and prints. `main.rs` dispatches.

pub mod analyze;
pub mod bench;
pub mod config;
pub mod export;
pub mod info;
pub mod recover;
pub mod reproduce;
pub mod run;
pub mod run_event;
pub mod sweep;
pub mod sweep_task;
pub mod thermo;

use crate::cli::ConfigSource;
use granlog::config::{self as cfg, RunConfig};

/// The resolved config of `--preset`/`--config`/`--set`, with `extra`
/// overrides after the user's. `--config` may name a log (an MCAP file,
/// whatever its extension): its embedded config is read.
pub fn resolve(source: &ConfigSource, extra: &[String]) -> granlog::Result<RunConfig> {
    let mut sets = source.sets.clone();
    sets.extend_from_slice(extra);
    let raw = match source.config.as_deref() {
        // A log as --config: the config it embeds (its config.toml attachment).
        Some(log) if source.preset.is_none() && granlog::replay::embedded::is_mcap(log) => {
            cfg::load_str(&granlog::replay::embedded::embedded_config(log)?, log, &sets)?
        }
        _ => cfg::load(source.preset.as_deref(), source.config.as_deref(), &sets)?,
    };
    Ok(cfg::resolve(raw)?)
}
