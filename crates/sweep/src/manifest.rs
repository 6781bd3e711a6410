//! `DIR/manifest.json`: every task of a sweep with its parameters, seed and
//! output, plus the Slurm chunks. Written once by `sweep plan`; every other
//! sweep command reads it and nothing else of the spec.

use crate::TaskConfig;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const MANIFEST_FORMAT: &str = "granlog-sweep/1";
pub const MANIFEST_FILE: &str = "manifest.json";
/// Where `sweep collect` writes its tables and the analyzers' outputs.
pub const COLLECT_DIR: &str = "collect";

/// What `sweep collect` analyses a group's logs as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// Only the table of runs.
    #[default]
    None,
    /// Homogeneous small cells: `analyze eos` per curve, then `maxwell`.
    Eos,
    /// Long cells: `coexistence`, `lever`, `compare`, and per log
    /// `phases`, `correlate`, `work` against the matching EOS.
    Coexistence,
    /// Cells of several sizes at fixed φ̄: `analyze sizes` per curve.
    Sizes,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::None => "none",
            Role::Eos => "eos",
            Role::Coexistence => "coexistence",
            Role::Sizes => "sizes",
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// `--partition`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// `--time` of every array task (a group's `slurm_time` overrides it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// `--mem` of every array task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mem: Option<String>,
    /// `--cpus-per-task`; default: the group's `run.threads`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus_per_task: Option<usize>,
    /// At most this many array tasks at once (`--array=...%N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub array_throttle: Option<usize>,
    /// `--time` of the collect job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collect_time: Option<String>,
    /// Extra `#SBATCH` options, e.g. "--account=proj".
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<String>,
    /// Shell lines run before granlog in every job (e.g. `module load ...`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub setup: Vec<String>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectOptions {
    /// Transient skipped before averaging, s (a group's `skip_s` overrides
    /// it). Default: 10 drive periods, as `analyze eos`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skip_s: Option<f64>,
}

/// Present when the sweep came from `granlog reproduce`: collect then writes
/// DIR/REPORT.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportOptions {
    pub protocol: String,
    /// The command line that made the sweep, quoted in the report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<String>,
}

/// One axis value of a sweep as the spec wrote it (a TOML value) and the
/// manifest keeps it: JSON of the same shape, integers apart from floats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    List(Vec<ParamValue>),
    Table(BTreeMap<String, ParamValue>),
}

/// A task's axis values by config key.
pub type Params = BTreeMap<String, ParamValue>;

impl ParamValue {
    /// A number as f64 (an integer converted); None for anything else.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Int(i) => Some(*i as f64),
            ParamValue::Float(x) => Some(*x),
            _ => None,
        }
    }
}

impl From<&toml::Value> for ParamValue {
    fn from(v: &toml::Value) -> Self {
        match v {
            toml::Value::Boolean(b) => ParamValue::Bool(*b),
            toml::Value::Integer(i) => ParamValue::Int(*i),
            toml::Value::Float(x) => ParamValue::Float(*x),
            toml::Value::String(s) => ParamValue::Text(s.clone()),
            toml::Value::Datetime(d) => ParamValue::Text(d.to_string()),
            toml::Value::Array(a) => ParamValue::List(a.iter().map(ParamValue::from).collect()),
            toml::Value::Table(t) => ParamValue::Table(t.iter().map(|(k, v)| (k.clone(), ParamValue::from(v))).collect()),
        }
    }
}

/// The value as JSON (a string quoted).
impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&serde_json::to_string(self).map_err(|_| std::fmt::Error)?)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisInfo {
    /// The name written in the spec (`amplitude`, `drive.amplitude_d`, ...).
    pub name: String,
    /// The config key it sets.
    pub key: String,
    pub values: Vec<ParamValue>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Group {
    pub name: String,
    pub role: Role,
    /// Complete base config of the group, relative to DIR.
    pub base_config: String,
    pub axes: Vec<AxisInfo>,
    pub seeds: Vec<u64>,
    pub first_index: usize,
    pub count: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skip_s: Option<f64>,
    /// EOS groups: the densest φ of the equal-areas construction
    /// (`analyze maxwell --phi-max`; None: every density).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eos_phi_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_time: Option<String>,
    /// An earlier EOS group whose curves this group's runs join (the
    /// densities `reproduce` adds where the equal-areas construction needs
    /// them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refines: Option<String>,
}

/// One `sbatch --array` submission: tasks `offset .. offset + count`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chunk {
    pub group: String,
    pub offset: usize,
    pub count: usize,
    pub cpus_per_task: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub index: usize,
    pub group: String,
    /// Axis values of this task by config key (the seed is separate).
    pub parameters: Params,
    pub seed: u64,
    /// Output log, relative to DIR.
    pub output: String,
    /// The `KEY=VALUE` overrides applied to the group's base config.
    pub set: Vec<String>,
    pub n_particles: u64,
    pub steps: u64,
}

impl Task {
    /// Work estimate in particle-steps.
    pub fn cost(&self) -> f64 {
        self.n_particles as f64 * self.steps as f64
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: String,
    pub name: String,
    pub granlog_version: String,
    /// Copy of the spec, relative to DIR.
    pub spec: String,
    pub max_array_size: usize,
    pub groups: Vec<Group>,
    pub slurm: SlurmOptions,
    pub collect: CollectOptions,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<ReportOptions>,
    pub chunks: Vec<Chunk>,
    pub tasks: Vec<Task>,
}

impl Manifest {
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// True when `self` is `old` with groups and tasks appended: every task of
    /// `old` keeps its index, config and output, so its logs stay valid.
    pub fn extends(&self, old: &Manifest) -> bool {
        let prefix = |a: &[Group], b: &[Group]| a.len() >= b.len() && a[..b.len()] == *b;
        self.format == old.format
            && self.name == old.name
            && self.spec == old.spec
            && self.max_array_size == old.max_array_size
            && self.slurm == old.slurm
            && self.collect == old.collect
            && self.report == old.report
            && prefix(&self.groups, &old.groups)
            && self.tasks.len() >= old.tasks.len()
            && self.tasks[..old.tasks.len()] == old.tasks[..]
            && self.chunks.len() >= old.chunks.len()
            && self.chunks[..old.chunks.len()] == old.chunks[..]
    }

    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("manifest serializes");
        s.push('\n');
        s
    }

    /// Reads DIR/manifest.json; a missing or foreign file is invalid input.
    pub fn read(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(Error::setting(
                    "DIR",
                    format!("{} is not a sweep directory: no {MANIFEST_FILE} (run `granlog sweep plan SPEC DIR` first)", dir.display()),
                ));
            }
            Err(e) => return Err(Error::io(&path, e)),
        };
        let m: Manifest = serde_json::from_str(&text).map_err(|source| Error::Manifest { path: path.clone(), source })?;
        if m.format != MANIFEST_FORMAT {
            return Err(Error::file(path, format!("manifest format '{}' is not '{MANIFEST_FORMAT}'", m.format)));
        }
        if let Some(g) = m.groups.iter().find(|g| !safe_relative(&g.base_config)) {
            return Err(Error::file(path, format!("group '{}': base_config must be a file inside DIR", g.name)));
        }
        for (i, t) in m.tasks.iter().enumerate() {
            if t.index != i || m.group(&t.group).is_none() || !safe_relative(&t.output) {
                return Err(Error::file(path, format!("task {i} is inconsistent (index, group or output)")));
            }
        }
        Ok(m)
    }
}

/// A relative path that stays inside DIR.
fn safe_relative(p: &str) -> bool {
    let p = Path::new(p);
    p.is_relative() && p.components().all(|c| matches!(c, std::path::Component::Normal(_)))
}

/// A sweep directory with its manifest.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

impl Sweep {
    pub fn open(dir: &Path) -> Result<Sweep> {
        let manifest = Manifest::read(dir)?;
        let dir = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
        Ok(Sweep { dir, manifest })
    }

    pub fn task(&self, index: usize) -> Result<&Task> {
        self.manifest.tasks.get(index).ok_or_else(|| {
            Error::setting(
                "--index",
                format!("{index} is out of range: the sweep in {} has tasks 0..={}", self.dir.display(), self.manifest.tasks.len().saturating_sub(1)),
            )
        })
    }

    pub fn output_path(&self, task: &Task) -> PathBuf {
        self.dir.join(&task.output)
    }

    /// The task's complete raw config as a table: its group's base plus its
    /// overrides (what its log must record).
    pub fn task_table(&self, config: &dyn TaskConfig, task: &Task) -> Result<toml::Table> {
        let group = self.manifest.group(&task.group).expect("checked in Manifest::read");
        let path = self.dir.join(&group.base_config);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        // toml's message ends in a newline and a quoted excerpt: trimmed, it reads as one error.
        let table: toml::Table = toml::from_str(&text).map_err(|e| Error::file(&path, e.to_string().trim()))?;
        config.apply(table, &task.set).map_err(|source| Error::Config { path, context: format!("task {}", task.index), source })
    }
}
