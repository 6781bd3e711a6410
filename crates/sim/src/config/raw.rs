//! The config file as written: every field a user can set, in SI units
//! (lengths of the cell and drive in particle diameters, as the paper does).

use serde::{Deserialize, Serialize};

// The enums a log's `run` metadata names are the log format's: they live
// in granlog-schema, beside the record that writes them.
pub use granlog_schema::meta::{Boundary, Placement, ViewerLevel};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Name of the preset this config started from (informational).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    pub particles: RawParticles,
    pub contact: RawContact,
    pub cell: RawCell,
    pub drive: RawDrive,
    pub gravity: RawGravity,
    pub init: RawInit,
    pub integration: RawIntegration,
    pub run: RawRun,
    pub sampling: RawSampling,
    /// Channels for log viewers; absent in configs older than this section.
    #[serde(default)]
    pub viewer: RawViewer,
    /// Which dynamics integrate the run; absent (soft) in configs older
    /// than this section, and left out of a soft config when it is the
    /// default, so soft configs read and print as before.
    #[serde(default, skip_serializing_if = "RawEngine::is_default")]
    pub engine: RawEngine,
}

/// `engine.kind`: soft-sphere DEM (time-driven) or event-driven hard spheres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineKind {
    /// Linear spring-dashpot contacts, velocity Verlet (docs/physics.md §2).
    #[default]
    Soft,
    /// Inelastic hard spheres, instantaneous collisions (docs/physics.md §10).
    Event,
}

impl EngineKind {
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Soft => "soft",
            EngineKind::Event => "event",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEngine {
    /// soft or event (`granlog run --engine`).
    #[serde(default)]
    pub kind: EngineKind,
    /// Event engine: a collision within this time of either partner's
    /// previous collision is elastic (TC model, Luding & McNamara), s.
    /// 0 turns the model off.
    #[serde(default = "default_tc_time_s")]
    pub tc_time_s: f64,
}

/// Default of `engine.tc_time_s`: far below the mean free time of the
/// cells granlog runs (≈ 1.6 ms at φ̄ 0.08), where P no longer moves with
/// it within its errors (docs/physics.md §10).
pub const DEFAULT_TC_TIME_S: f64 = 1e-7;

fn default_tc_time_s() -> f64 {
    DEFAULT_TC_TIME_S
}

impl Default for RawEngine {
    fn default() -> Self {
        RawEngine { kind: EngineKind::Soft, tc_time_s: DEFAULT_TC_TIME_S }
    }
}

impl RawEngine {
    fn is_default(&self) -> bool {
        *self == RawEngine::default()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawParticles {
    pub diameter_m: f64,
    pub density_kg_per_m3: f64,
    /// Mean volume fraction φ̄ = N v_p / V. Give this or `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume_fraction: Option<f64>,
    /// Number of particles N. Give this or `volume_fraction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// Normal restitution coefficient ε of every contact, in (e^-2, 1].
    pub restitution: f64,
    /// Duration of a pair contact, s. Give this or `max_overlap_fraction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_time_s: Option<f64>,
    /// Largest pair overlap, as a fraction of d, at `reference_speed_m_per_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_overlap_fraction: Option<f64>,
    /// Relative impact speed for `max_overlap_fraction`, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_speed_m_per_s: Option<f64>,
    /// Restitution of sphere–plate and sphere–wall contacts, in (e^-2, 1];
    /// default `restitution`. Both engines use it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_restitution: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCell {
    /// Cell size [x, y, z] in particle diameters (z is the plate gap).
    pub size_d: [f64; 3],
    pub boundary_x: Boundary,
    pub boundary_y: Boundary,
    pub boundary_z: Boundary,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDrive {
    /// Plate amplitude A in particle diameters.
    pub amplitude_d: f64,
    /// Drive frequency f, Hz.
    pub frequency_hz: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGravity {
    /// Gravitational acceleration along −z, m/s².
    pub g_m_per_s2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInit {
    pub placement: Placement,
    /// Standard deviation of each Maxwellian velocity component, m/s.
    pub velocity_std_m_per_s: f64,
    /// Slab start: volume fraction of the dense slab.
    pub slab_phi_liquid: f64,
    /// Slab start: volume fraction of the gas around it.
    pub slab_phi_gas: f64,
    /// Slab start: velocity spread (each component) of the slab's particles,
    /// m/s; default `velocity_std_m_per_s`. A liquid and a gas each started
    /// near their own steady granular temperature nucleate at once instead
    /// of relaxing through a common start temperature.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slab_velocity_std_liquid_m_per_s: Option<f64>,
    /// Slab start: velocity spread of the gas's particles, m/s; default
    /// `velocity_std_m_per_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slab_velocity_std_gas_m_per_s: Option<f64>,
    /// Pair start: relative approach speed, m/s.
    pub pair_speed_m_per_s: f64,
    /// Pair start: surface-to-surface gap, in particle diameters.
    pub pair_gap_d: f64,
    /// Log start: path of the MCAP log whose last snapshot is the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_log: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawIntegration {
    /// Time steps per pair contact duration (dt = t_c / this, rounded down so
    /// a drive period is a whole number of steps). At least 10.
    pub steps_per_contact: f64,
    /// Verlet skin, in particle diameters.
    pub neighbour_skin_d: f64,
    /// A run stops as numerically unstable when any overlap (pair, plate or
    /// wall) passes this many diameters. Default 0.2 d: far past what a
    /// resolved contact reaches at the configured t_c, but where two
    /// spheres start to pass through one another within a few steps. A
    /// user with deliberately soft contacts may raise it (at most 0.5 d).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub abort_overlap_d: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Seed of the random placement and velocities.
    pub seed: u64,
    /// Worker threads; results depend only on the config and seed, not on
    /// this. Absent: as many as the CPUs this process may run on
    /// (`config::available_cpus`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSampling {
    /// Averaging window of /pressure, /density, /interface and /stats, s.
    /// 0 means one drive period (driven cells only).
    pub window_s: f64,
    /// Observers read the state every this many steps inside a window
    /// (soft engine).
    pub observe_every_steps: u64,
    /// Observers read the state every this many simulated seconds (rounded
    /// to a whole number per window). The event engine uses it (default:
    /// 100 observations per window); the soft engine ignores it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observe_interval_s: Option<f64>,
    /// Interval of /particles snapshots, s (0: none).
    pub snapshot_interval_s: f64,
    /// Interval of /wall messages, s (0: none).
    pub wall_interval_s: f64,
    /// Longest wall-clock time between two closed MCAP chunks, s.
    pub flush_interval_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneColor {
    /// Speed |v| on a fixed scale (see docs/viewers.md).
    #[default]
    Speed,
    /// Instantaneous volume fraction of the particle's 5 d slab along x.
    Density,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// Positions rounded to float32 (about 2e-8 m in a 0.3 m cell); /points
    /// stores 4-byte coordinates.
    #[default]
    Float32,
    /// Exact copies of /particles; /points stores 8-byte coordinates.
    Float64,
    /// 16-bit fixed point relative to the cell: each coordinate rounded to a
    /// power-of-two grid of at most 65536 steps across the cell's extent on
    /// that axis, so that zstd packs it into about half the bytes.
    Fixed16,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawViewer {
    /// Which viewer channels to record: off, light or full (`granlog run --viewer`).
    #[serde(default)]
    pub level: ViewerLevel,
    /// Interval of /scene updates at level full, s (0: none).
    #[serde(default = "default_scene_interval_s")]
    pub scene_interval_s: f64,
    /// Sphere colour in /scene: speed or density.
    #[serde(default)]
    pub scene_color: SceneColor,
    /// Position precision of /points and /scene: float32, float64 or fixed16.
    #[serde(default)]
    pub precision: Precision,
}

fn default_scene_interval_s() -> f64 {
    0.25
}

impl Default for RawViewer {
    fn default() -> Self {
        RawViewer {
            level: ViewerLevel::default(),
            scene_interval_s: default_scene_interval_s(),
            scene_color: SceneColor::default(),
            precision: Precision::default(),
        }
    }
}
