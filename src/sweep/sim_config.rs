//! granlog-sim's configs for granlog-sweep, which knows a task's config only
//! as a TOML table: presets and config files as `config::load` reads them,
//! overrides as `config::apply_overrides` applies them, the plan's figures
//! from `config::resolve`.

use crate::config::{self, RawConfig};
use crate::error::{Error, Result};
use granlog_repro::{Presets, Simulator, TaskSettings};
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

impl Presets for SimConfig {
    fn preset_size_d(&self, name: &str) -> Option<[f64; 3]> {
        config::presets::preset(name).map(|c| c.cell.size_d)
    }
}

impl Simulator for SimConfig {
    fn task_settings(&self, sweep: &Sweep, task: &Task) -> Result<TaskSettings, BoxError> {
        let raw = sweep.task_config(task)?;
        let metadata = config::resolve(raw.clone()).ok().map(|c| c.metadata());
        Ok(TaskSettings {
            amplitude_d: raw.drive.amplitude_d,
            restitution: raw.contact.restitution,
            contact_time_s: raw.contact.contact_time_s,
            size_d: raw.cell.size_d,
            event: raw.engine.kind.name() == "event",
            placement: raw.init.placement.name().to_string(),
            slab_phi_liquid: raw.init.slab_phi_liquid,
            duration_s: raw.run.duration_s,
            metadata,
        })
    }
}
