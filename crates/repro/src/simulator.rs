//! What the reproduction needs of the simulator, behind traits the binary
//! implements with granlog-sim: the presets' cell sizes (protocols name
//! presets) and, per task, the drive, contacts, cell and start of its
//! config. Everything else comes from the logs and the analyzers.

use granlog_schema::meta::RunMetadata;
use granlog_sweep::{BoxError, Sweep, Task, TaskConfig};

/// The simulator's presets, as protocols name them.
pub trait Presets {
    /// The cell size [x, y, z] in d of preset `name`; None when no preset
    /// has that name.
    fn preset_size_d(&self, name: &str) -> Option<[f64; 3]>;
}

/// A task's config as the summary reads it: its group's base plus its
/// overrides, resolved by the simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSettings {
    pub amplitude_d: f64,
    pub restitution: f64,
    /// None for a soft config without one (the event engine has none).
    pub contact_time_s: Option<f64>,
    pub size_d: [f64; 3],
    /// The event engine (hard spheres).
    pub event: bool,
    pub placement: String,
    /// The slab start's liquid density.
    pub slab_phi_liquid: f64,
    pub duration_s: f64,
    /// The `run` metadata the task's log will carry; None when the config
    /// does not resolve.
    pub metadata: Option<RunMetadata>,
}

/// The simulator side of a reproduction: task configs (granlog-sweep's
/// [`TaskConfig`]), presets and each task's [`TaskSettings`].
pub trait Simulator: TaskConfig + Presets + Sync {
    /// The settings of `task` of `sweep`.
    fn task_settings(&self, sweep: &Sweep, task: &Task) -> Result<TaskSettings, BoxError>;
}
