//! granlog-sim's configs for granlog-sweep, which knows a task's config only
//! as a TOML table: presets and config files as `config::load` reads them,
//! overrides as `config::apply_overrides` applies them, the plan's figures
//! from `config::resolve`.

use crate::config::{self, RawConfig};
use crate::error::{Error, Result};
use granlog_sweep::{BoxError, Resolved, Sweep, Task, TaskConfig};
use std::path::Path;

/// granlog-sim's [`TaskConfig`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SimConfig;

fn table(raw: &RawConfig) -> Result<toml::Table> {
    toml::Table::try_from(raw).map_err(|e| Error::config("config", e.to_string()))
}

/// A complete config table as the raw config it stands for.
pub fn raw_config(t: &toml::Table) -> Result<RawConfig> {
    Ok(config::apply_overrides(t.clone(), &[])?)
}

impl TaskConfig for SimConfig {
    fn base(&self, preset: Option<&str>, file: Option<&Path>, set: &[String]) -> Result<toml::Table, BoxError> {
        Ok(table(&config::load(preset, file, set)?)?)
    }
    fn apply(&self, base: toml::Table, set: &[String]) -> Result<toml::Table, BoxError> {
        Ok(table(&config::apply_overrides(base, set)?)?)
    }
    fn resolve(&self, t: &toml::Table) -> Result<Resolved, BoxError> {
        let cfg = config::resolve(raw_config(t)?)?;
        Ok(Resolved { n_particles: cfg.n_particles as u64, steps: cfg.steps_total, threads: cfg.threads })
    }
}

/// A sweep's task configs as granlog-sim's raw configs.
pub trait SweepConfigs {
    /// The task's complete raw config: its group's base plus its overrides.
    fn task_config(&self, task: &Task) -> Result<RawConfig>;
}

impl SweepConfigs for Sweep {
    fn task_config(&self, task: &Task) -> Result<RawConfig> {
        raw_config(&self.task_table(&SimConfig, task)?)
    }
}
