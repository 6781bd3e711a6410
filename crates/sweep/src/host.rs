//! What the program that runs sweeps supplies: this crate knows a task's
//! config only as a TOML table, and runs no simulation. The granlog binary
//! implements both traits over granlog-sim (`granlog::sweep::SimConfig`,
//! and the runner behind `granlog sweep task`).

use crate::error::BoxError;
use std::path::{Path, PathBuf};

/// What planning needs of a task's config once resolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Resolved {
    pub n_particles: u64,
    /// Steps of the whole run (the cost estimate is particles × steps).
    pub steps: u64,
    /// Threads the run uses (Slurm's `--cpus-per-task` by default).
    pub threads: usize,
}

/// Turns a group's base config and a task's `KEY=VALUE` overrides into the
/// complete raw config the manifest's task stands for (the table its log's
/// config attachment must match), and resolves it.
pub trait TaskConfig: Sync {
    /// A group's complete base config, from a preset or a config file (the
    /// spec names exactly one), with the group's own overrides applied.
    fn base(&self, preset: Option<&str>, config: Option<&Path>, set: &[String]) -> Result<toml::Table, BoxError>;
    /// `base` with a task's overrides applied (the same path at plan and at
    /// task time).
    fn apply(&self, base: toml::Table, set: &[String]) -> Result<toml::Table, BoxError>;
    /// Checks a complete config and derives what the plan records.
    fn resolve(&self, config: &toml::Table) -> Result<Resolved, BoxError>;
}

/// Progress of a running task: steps done, steps in all, simulated time (s).
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64, f64);

/// One task to run, as [`crate::task::run_task`] hands it to the runner.
#[derive(Debug)]
pub struct TaskJob<'a> {
    pub index: usize,
    /// The task's complete raw config.
    pub config: &'a toml::Table,
    /// Where the finished log goes (the runner writes a temporary file
    /// beside it, [`crate::task::tmp_path`], and renames it when done).
    pub output: &'a Path,
    /// The task's restart file ([`crate::task::checkpoint_path`]).
    pub checkpoint: PathBuf,
    /// Run from the start even if a checkpoint could be continued.
    pub force: bool,
}

/// Runs one task in this process (a sweep's pool starts one `granlog sweep
/// task` process per task, and that process calls the runner).
pub trait TaskRunner {
    /// What a finished run reports (`sweep task --json`'s `summary`).
    type Summary;
    type Error: std::error::Error + Send + Sync + 'static;
    fn run(&mut self, job: &TaskJob<'_>, progress: Progress<'_>) -> Result<Self::Summary, Self::Error>;
    /// An unstable run: it kept its log as the output, and reruns would end
    /// the same way, so no failure is recorded for `sweep status`.
    fn is_unstable(&self, e: &Self::Error) -> bool;
}
