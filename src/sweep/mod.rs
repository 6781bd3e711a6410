//! Sweeps: many runs from one spec, on a local pool or as Slurm job arrays.
//!
//! The generic job running (plan, manifest, task bookkeeping, pool, Slurm,
//! status, resume, check) is the `granlog-sweep` crate and the paper's
//! science (`collect`, `reproduce`, `summary`, `report`, `figures`,
//! `refine`) the `granlog-repro` crate, both re-exported here under their
//! old paths; this module gives them granlog-sim's configs ([`SimConfig`]).
//! The log files are the only interface between the stages.

mod sim_config;

pub use granlog_repro::{analyzers, collect, figures, refine, report, reproduce, summary};

pub use granlog_sweep::{Manifest, PlanOptions, PlanResult, REFERENCE_RATE, Sweep, Task, plan_planned};
pub use granlog_sweep::{check, manifest, resume, slurm, task};
pub use sim_config::{SimConfig, SweepConfigs, raw_config};

use crate::error::Result;
use std::path::Path;

/// `sweep plan`: validates every task, then writes the sweep directory. An
/// existing different plan is kept unless `force`.
pub fn plan(spec_path: &Path, dir: &Path, opts: &PlanOptions) -> Result<PlanResult> {
    Ok(granlog_sweep::plan(&SimConfig, spec_path, dir, opts)?)
}

/// The sweep spec, planned with granlog-sim's configs.
pub mod spec {
    use super::SimConfig;
    use crate::error::Result;
    use std::path::Path;

    /// The task configs are built as `config::apply_overrides` builds them.
    pub use crate::config::apply_overrides;
    pub use granlog_sweep::spec::{MAX_TASKS, Planned, valid_name};

    /// [`granlog_sweep::spec::plan`] with [`SimConfig`].
    pub fn plan(path: &Path, max_array_size: usize) -> Result<Planned> {
        Ok(granlog_sweep::spec::plan(&SimConfig, path, max_array_size)?)
    }

    /// [`granlog_sweep::spec::plan_text`] with [`SimConfig`].
    pub fn plan_text(path: &Path, text: &str, max_array_size: usize) -> Result<Planned> {
        Ok(granlog_sweep::spec::plan_text(&SimConfig, path, text, max_array_size)?)
    }
}

/// `sweep status` with granlog-sim's configs.
pub mod status {
    use super::{SimConfig, Sweep};
    use std::time::Duration;

    pub use granlog_sweep::status::{Status, TaskStatus, render};

    /// [`granlog_sweep::status::status`] with [`SimConfig`].
    pub fn status(sweep: &Sweep, stale_after: Option<Duration>, measure: bool) -> Status {
        granlog_sweep::status::status(sweep, &SimConfig, stale_after, measure)
    }
}

/// `sweep run`'s pool with granlog-sim's configs; its task processes end
/// with it (`os::stop_with_parent`).
pub mod pool {
    use super::{SimConfig, Sweep};

    pub use granlog_sweep::pool::{PoolOptions, PoolReport, task_executable};

    /// [`granlog_sweep::pool::run_pool`] with [`SimConfig`].
    pub fn run_pool(sweep: &Sweep, opts: &PoolOptions) -> PoolReport {
        granlog_sweep::pool::run_pool(sweep, &SimConfig, opts, &crate::os::stop_with_parent)
    }
}
