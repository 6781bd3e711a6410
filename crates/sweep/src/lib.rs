//! granlog-sweep: many runs from one spec, on a local pool or as Slurm job
//! arrays, without knowing what a run computes.
//!
//! `plan` expands a spec into DIR/manifest.json plus the job scripts;
//! `task` runs one index idempotently (through the host's [`TaskRunner`]);
//! `pool` is `sweep run`, each task a process of its own; `status` checks
//! every output; `resume` joins a stopped task's continuation onto its
//! partial log. The log files are the only interface between the stages.
//! A task's config is a TOML table to this crate: the host's [`TaskConfig`]
//! resolves it. This crate does not depend on granlog-sim
//! (.ci/steps/05-crate-graph.sh checks it).
#![forbid(unsafe_code)]

pub mod check;
pub mod error;
mod host;
pub mod manifest;
pub mod pool;
pub mod resume;
pub mod slurm;
pub mod spec;
pub mod status;
pub mod task;

pub use error::{BoxError, Error, Result};
pub use host::{Progress, Resolved, TaskConfig, TaskJob, TaskRunner};
pub use manifest::{Manifest, Sweep, Task};

use std::path::{Path, PathBuf};

/// Particle-steps per second per core assumed for cost estimates: a
/// conservative figure for granlog 0.1 on this project's 2-core machine kind
/// with other jobs running (measured there, t_c = 7e-5 s: 1.2e7 for phi =
/// 0.26 small cells, 1.4e7 for the 160 d long cell at phi = 0.15, 1.6e7 at
/// phi = 0.14; t_c = 1e-4 s dense cells under heavier load: 7.7e6).
pub const REFERENCE_RATE: f64 = 1.0e7;

#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub max_array_size: usize,
    pub force: bool,
    /// Accept a plan that only appends groups and tasks to the existing one
    /// (what `reproduce` does when it adds refinement runs).
    pub extend: bool,
    /// The granlog binary the job scripts call.
    pub granlog: PathBuf,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct PlanResult {
    pub dir: PathBuf,
    pub tasks: usize,
    pub particle_steps: f64,
    pub estimated_core_hours: f64,
    /// True when DIR already held this exact plan.
    pub unchanged: bool,
    /// Tasks appended to the plan DIR held (0 for a new or unchanged plan).
    pub appended_tasks: usize,
    /// One `sbatch` command per array chunk, in submit order.
    pub array_commands: Vec<String>,
    /// The collect job, depending on `$j0:$j1:...` (the chunks' job ids).
    pub collect_command: String,
    pub submit_script: PathBuf,
}

fn write_file(path: &Path, text: &str, executable: bool) -> Result<()> {
    let tmp = path.with_file_name(format!(".{}.tmp", path.file_name().unwrap_or_default().to_string_lossy()));
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    #[cfg(unix)]
    if executable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o755)).map_err(|e| Error::io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// `sweep plan`: validates every task, then writes the sweep directory. An
/// existing different plan is kept unless `force`.
pub fn plan(config: &dyn TaskConfig, spec_path: &Path, dir: &Path, opts: &PlanOptions) -> Result<PlanResult> {
    let planned = spec::plan(config, spec_path, opts.max_array_size)?;
    plan_planned(spec_path, planned, dir, opts)
}

/// Whether DIR's plan is this one, or only gains tasks from it.
struct Prior {
    unchanged: bool,
    appended_tasks: usize,
}

fn compare_with_prior(dir: &Path, m: &Manifest, opts: &PlanOptions) -> Result<Prior> {
    let manifest_path = dir.join(manifest::MANIFEST_FILE);
    let old = Manifest::read(dir).ok();
    let unchanged = old.as_ref().is_some_and(|o| o == m);
    let appended_tasks = match &old {
        Some(o) if !unchanged && opts.extend && m.extends(o) => m.tasks.len() - o.tasks.len(),
        _ => 0,
    };
    if manifest_path.exists() && !unchanged && appended_tasks == 0 && !opts.force {
        return Err(Error::OutputExists(manifest_path));
    }
    Ok(Prior { unchanged, appended_tasks })
}

/// Writes a planned sweep into DIR (`sweep plan`, and `reproduce` with the
/// spec it built).
pub fn plan_planned(spec_path: &Path, planned: spec::Planned, dir: &Path, opts: &PlanOptions) -> Result<PlanResult> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let dir = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
    slurm::check_dir_for_slurm(&dir)?;
    let m = &planned.manifest;
    let prior = compare_with_prior(&dir, m, opts)?;
    for sub in ["logs", "runs", manifest::COLLECT_DIR] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(|e| Error::io(&p, e))?;
    }
    for (name, text) in &planned.base_configs {
        write_file(&dir.join(name), text, false)?;
    }
    let spec_copy = dir.join(&m.spec);
    let same = std::fs::canonicalize(spec_path).is_ok_and(|p| p == spec_copy);
    if !same {
        write_file(&spec_copy, &planned.spec_text, false)?;
    }
    write_file(&dir.join(slurm::ARRAY_SCRIPT), &slurm::array_script(m, &dir, &opts.granlog), true)?;
    write_file(&dir.join(slurm::COLLECT_SCRIPT), &slurm::collect_script(m, &dir, &opts.granlog), true)?;
    write_file(&dir.join(slurm::SUBMIT_SCRIPT), &slurm::submit_script(m, &dir), true)?;
    // The manifest last: a directory with a manifest is a complete plan.
    write_file(&dir.join(manifest::MANIFEST_FILE), &m.to_json(), false)?;
    let array_commands: Vec<String> = m.chunks.iter().map(|c| slurm::chunk_command(m, &dir, c, None)).collect();
    let deps: Vec<String> = (0..m.chunks.len()).map(|k| format!("$j{k}")).collect();
    let particle_steps: f64 = m.tasks.iter().map(Task::cost).sum();
    Ok(PlanResult {
        collect_command: slurm::collect_command(&dir, &deps.join(":")),
        submit_script: dir.join(slurm::SUBMIT_SCRIPT),
        dir,
        tasks: m.tasks.len(),
        particle_steps,
        estimated_core_hours: particle_steps / REFERENCE_RATE / 3600.0,
        unchanged: prior.unchanged,
        appended_tasks: prior.appended_tasks,
        array_commands,
    })
}
