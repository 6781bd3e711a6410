//! The sweep spec (SWEEP.toml): a base preset or config plus axes, expanded
//! into the tasks of a manifest. Every task config is resolved here, so a bad
//! axis value is reported at plan time, naming the group and task.

use super::manifest::*;
use crate::config::{self, RawConfig};
use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// More tasks than this is a typo, not a sweep.
pub const MAX_TASKS: usize = 1_000_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Option<String>,
    // One group given at top level...
    preset: Option<String>,
    config: Option<PathBuf>,
    set: Option<Vec<String>>,
    role: Option<Role>,
    axes: Option<toml::Table>,
    skip_s: Option<f64>,
    slurm_time: Option<String>,
    // ...or several as [[group]].
    #[serde(default)]
    group: Vec<RawGroup>,
    #[serde(default)]
    slurm: SlurmOptions,
    #[serde(default)]
    collect: CollectOptions,
    report: Option<ReportOptions>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGroup {
    name: String,
    preset: Option<String>,
    config: Option<PathBuf>,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    role: Role,
    axes: Option<toml::Table>,
    skip_s: Option<f64>,
    slurm_time: Option<String>,
    /// An earlier EOS group whose curves this group's runs add points to.
    refines: Option<String>,
}

/// A planned sweep, not yet written: the manifest and each group's complete
/// base config as TOML.
#[derive(Debug, Clone)]
pub struct Planned {
    pub manifest: Manifest,
    pub base_configs: Vec<(String, String)>,
    pub spec_text: String,
}

fn spec_err(path: &Path, message: impl Into<String>) -> Error {
    Error::ConfigFile { path: path.to_path_buf(), message: message.into() }
}

/// Names that end up in file names and Slurm job names.
pub fn valid_name(s: &str) -> bool {
    !s.is_empty() && s.len() <= 64 && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.') && !s.starts_with('.')
}

/// The task configs are built as `config::apply_overrides` builds them.
pub use crate::config::apply_overrides;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Amplitude,
    Restitution,
    ContactTime,
    CellSide,
    CellLength,
    Duration,
    Dotted,
    VolumeFraction,
    Count,
}

const NAMED: &[(&str, Kind, &str)] = &[
    ("amplitude", Kind::Amplitude, "drive.amplitude_d"),
    ("restitution", Kind::Restitution, "contact.restitution"),
    ("contact_time", Kind::ContactTime, "contact.contact_time_s"),
    ("cell_side", Kind::CellSide, "cell.size_d"),
    ("cell_length", Kind::CellLength, "cell.size_d"),
    ("duration", Kind::Duration, "run.duration_s"),
    ("volume_fraction", Kind::VolumeFraction, "particles.volume_fraction"),
    ("count", Kind::Count, "particles.count"),
];

struct Axis {
    name: String,
    kind: Kind,
    key: String,
    values: Vec<toml::Value>,
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The axes of one group, in expansion order, and its seeds.
fn parse_axes(path: &Path, group: &str, axes: Option<&toml::Table>, base: &RawConfig) -> Result<(Vec<Axis>, Vec<u64>)> {
    let mut out = Vec::new();
    let mut seeds = vec![base.run.seed];
    let Some(axes) = axes else { return Ok((out, seeds)) };
    let here = |name: &str| format!("group '{group}': axes.{name}");
    for (name, value) in axes {
        if name == "seeds" {
            seeds = match value {
                toml::Value::Integer(n) if (1..=100_000).contains(n) => (1..=*n as u64).collect(),
                toml::Value::Integer(n) => {
                    return Err(spec_err(path, format!("{}: {n} must be a count in [1, 100000] (seeds 1..=N) or a list of seeds", here(name))));
                }
                toml::Value::Array(a) if !a.is_empty() => {
                    let mut s = Vec::new();
                    for v in a {
                        match v {
                            toml::Value::Integer(i) if *i >= 0 => s.push(*i as u64),
                            _ => return Err(spec_err(path, format!("{}: {v} is not a seed (an integer >= 0)", here(name)))),
                        }
                    }
                    let mut sorted = s.clone();
                    sorted.sort_unstable();
                    if sorted.windows(2).any(|w| w[0] == w[1]) {
                        return Err(spec_err(path, format!("{}: a seed appears twice", here(name))));
                    }
                    s
                }
                _ => return Err(spec_err(path, format!("{}: give a count N (seeds 1..=N) or a non-empty list of seeds", here(name)))),
            };
            continue;
        }
        let (kind, key) = if let Some((_, k, key)) = NAMED.iter().find(|(n, _, _)| n == name) {
            (*k, key.to_string())
        } else if name.contains('.') {
            if name == "run.seed" {
                return Err(spec_err(path, format!("{}: use the `seeds` axis for seeds", here(name))));
            }
            (Kind::Dotted, name.clone())
        } else {
            let names: Vec<&str> = NAMED.iter().map(|n| n.0).chain(["seeds"]).collect();
            return Err(spec_err(
                path,
                format!("{}: unknown axis; named axes are {}, or give a dotted config key such as \"drive.amplitude_d\"", here(name), names.join(", ")),
            ));
        };
        let toml::Value::Array(list) = value else {
            return Err(spec_err(path, format!("{}: must be a list of values, e.g. [0.05, 0.1]", here(name))));
        };
        if list.is_empty() {
            return Err(spec_err(path, format!("{}: the list is empty", here(name))));
        }
        let mut values = Vec::new();
        for v in list {
            let v = match kind {
                Kind::Dotted => v.clone(),
                Kind::Count => match v {
                    toml::Value::Integer(i) if *i > 0 => v.clone(),
                    _ => return Err(spec_err(path, format!("{}: {v} is not a particle count (an integer > 0)", here(name)))),
                },
                _ => match number(v) {
                    Some(x) if x.is_finite() => toml::Value::Float(x),
                    _ => return Err(spec_err(path, format!("{}: {v} is not a number", here(name)))),
                },
            };
            let v = match kind {
                Kind::CellSide => {
                    let l = number(&v).unwrap();
                    toml::Value::Array(vec![l.into(), l.into(), base.cell.size_d[2].into()])
                }
                Kind::CellLength => {
                    let l = number(&v).unwrap();
                    toml::Value::Array(vec![l.into(), base.cell.size_d[1].into(), base.cell.size_d[2].into()])
                }
                _ => v,
            };
            if values.contains(&v) {
                return Err(spec_err(path, format!("{}: the value {v} appears twice", here(name))));
            }
            values.push(v);
        }
        if let Some(other) = out.iter().find(|a: &&Axis| a.key == key || config_partners(&a.key, &key)) {
            return Err(spec_err(path, format!("{}: sets {key}, which axis '{}' already sets", here(name), other.name)));
        }
        out.push(Axis { name: name.clone(), kind, key, values });
    }
    out.sort_by(|a, b| a.kind.cmp(&b.kind).then_with(|| a.key.cmp(&b.key)));
    Ok((out, seeds))
}

/// Keys that exclude each other in a config (setting both is ambiguous).
fn config_partners(a: &str, b: &str) -> bool {
    const PAIRS: &[(&str, &str)] = &[("particles.volume_fraction", "particles.count")];
    PAIRS.iter().any(|(x, y)| (a == *x && b == *y) || (a == *y && b == *x))
}

fn set_key(s: &str) -> &str {
    s.split_once('=').map_or(s, |(k, _)| k).trim()
}

/// A parsed group before indices are assigned: name, axis points, seeds,
/// base table, source, axes.
type Pending = (String, Vec<Vec<(String, toml::Value)>>, Vec<u64>, toml::Table, GroupSrc, Vec<Axis>);

struct GroupSrc {
    name: String,
    preset: Option<String>,
    config: Option<PathBuf>,
    set: Vec<String>,
    role: Role,
    axes: Option<toml::Table>,
    skip_s: Option<f64>,
    slurm_time: Option<String>,
    refines: Option<String>,
}

/// Parses and expands a spec file. `max_array_size` is the cluster's
/// MaxArraySize: every array chunk has at most that many tasks, indexed
/// 0..count-1, so every SLURM_ARRAY_TASK_ID stays below it.
pub fn plan(path: &Path, max_array_size: usize) -> Result<Planned> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    plan_text(path, &text, max_array_size)
}

pub fn plan_text(path: &Path, text: &str, max_array_size: usize) -> Result<Planned> {
    if max_array_size == 0 {
        return Err(Error::config("--max-array-size", "must be at least 1"));
    }
    let raw: RawSpec = toml::from_str(text).map_err(|e| spec_err(path, e.to_string().trim().to_string()))?;
    let spec_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = match raw.name.clone() {
        Some(n) => n,
        None => path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into()),
    };
    if !valid_name(&name) {
        return Err(spec_err(path, format!("name '{name}': use letters, digits, '-', '_' or '.' (it names Slurm jobs)")));
    }
    let top_level = raw.preset.is_some()
        || raw.config.is_some()
        || raw.set.is_some()
        || raw.role.is_some()
        || raw.axes.is_some()
        || raw.skip_s.is_some()
        || raw.slurm_time.is_some();
    let groups: Vec<GroupSrc> = if raw.group.is_empty() {
        vec![GroupSrc {
            name: "main".into(),
            preset: raw.preset,
            config: raw.config,
            set: raw.set.unwrap_or_default(),
            role: raw.role.unwrap_or_default(),
            axes: raw.axes,
            skip_s: raw.skip_s,
            slurm_time: raw.slurm_time,
            refines: None,
        }]
    } else if top_level {
        return Err(spec_err(path, "give either [[group]] tables or a top-level preset/config/set/axes, not both"));
    } else {
        raw.group
            .into_iter()
            .map(|g| GroupSrc {
                name: g.name,
                preset: g.preset,
                config: g.config,
                set: g.set,
                role: g.role,
                axes: g.axes,
                skip_s: g.skip_s,
                slurm_time: g.slurm_time,
                refines: g.refines,
            })
            .collect()
    };
    if let Some(s) = raw.collect.skip_s
        && !(s.is_finite() && s >= 0.0)
    {
        return Err(spec_err(path, format!("collect.skip_s: {s} must be a number >= 0")));
    }
    if raw.slurm.cpus_per_task == Some(0) || raw.slurm.array_throttle == Some(0) {
        return Err(spec_err(path, "slurm.cpus_per_task and slurm.array_throttle must be >= 1"));
    }
    for line in raw.slurm.extra.iter() {
        if !line.starts_with('-') || line.contains('\n') {
            return Err(spec_err(path, format!("slurm.extra: '{line}' is not one sbatch option such as \"--account=proj\"")));
        }
    }

    let mut groups_out = Vec::new();
    let mut tasks: Vec<Task> = Vec::new();
    let mut chunks = Vec::new();
    let mut base_configs = Vec::new();
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut pending: Vec<Pending> = Vec::new();

    for g in groups {
        if !valid_name(&g.name) {
            return Err(spec_err(path, format!("group name '{}': use letters, digits, '-', '_' or '.'", g.name)));
        }
        if pending.iter().any(|p| p.0 == g.name) {
            return Err(spec_err(path, format!("group name '{}' appears twice", g.name)));
        }
        if let Some(s) = g.skip_s
            && !(s.is_finite() && s >= 0.0)
        {
            return Err(spec_err(path, format!("group '{}': skip_s: {s} must be a number >= 0", g.name)));
        }
        if let Some(target) = &g.refines {
            let earlier = pending.iter().find(|p| p.0 == *target).map(|p| p.4.role);
            if g.role != Role::Eos || earlier != Some(Role::Eos) {
                return Err(spec_err(
                    path,
                    format!("group '{}': refines = \"{target}\" must name an earlier group, and both must have role = \"eos\"", g.name),
                ));
            }
        }
        let base = match (&g.preset, &g.config) {
            (Some(p), None) => config::load(Some(p), None, &g.set),
            (None, Some(c)) => {
                let c = if c.is_relative() { spec_dir.join(c) } else { c.clone() };
                config::load(None, Some(&c), &g.set)
            }
            _ => return Err(spec_err(path, format!("group '{}': give preset = \"NAME\" or config = \"FILE\" (one of them)", g.name))),
        }
        .map_err(|e| spec_err(path, format!("group '{}': base config: {e}", g.name)))?;
        // A sweep runs its tasks side by side, each on one thread unless the
        // spec says otherwise, not each on every CPU of the planning host.
        let mut base = base;
        base.run.threads.get_or_insert(1);
        let (axes, seeds) = parse_axes(path, &g.name, g.axes.as_ref(), &base)?;
        for s in &g.set {
            let k = set_key(s);
            if let Some(a) = axes.iter().find(|a| a.key == k || config_partners(&a.key, k)) {
                return Err(spec_err(path, format!("group '{}': '{k}' is both in set and swept by axis '{}'", g.name, a.name)));
            }
            if k == "run.seed" && g.axes.as_ref().is_some_and(|t| t.contains_key("seeds")) {
                return Err(spec_err(path, format!("group '{}': run.seed is both in set and swept by axis 'seeds'", g.name)));
            }
        }
        let n_points: usize = axes.iter().map(|a| a.values.len()).try_fold(1usize, |acc, n| acc.checked_mul(n)).unwrap_or(usize::MAX);
        let total = n_points.saturating_mul(seeds.len());
        if total.saturating_add(pending.iter().map(|p| p.1.len() * p.2.len()).sum::<usize>()) > MAX_TASKS {
            return Err(spec_err(path, format!("group '{}': {total} tasks; a sweep holds at most {MAX_TASKS}", g.name)));
        }
        // Cartesian product; the first axis (in expansion order) varies slowest.
        let mut points: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
        for a in &axes {
            let mut next = Vec::with_capacity(points.len() * a.values.len());
            for p in &points {
                for v in &a.values {
                    let mut q = p.clone();
                    q.push((a.key.clone(), v.clone()));
                    next.push(q);
                }
            }
            points = next;
        }
        let base_table = toml::Table::try_from(&base).map_err(|e| Error::config("config", e.to_string()))?;
        pending.push((g.name.clone(), points, seeds, base_table, g, axes));
    }

    let n_total: usize = pending.iter().map(|p| p.1.len() * p.2.len()).sum();
    let width = (n_total.max(1) - 1).to_string().len().max(5);
    for (gname, points, seeds, base_table, g, axes) in pending {
        let first = tasks.len();
        let mut max_threads = 1;
        // Seeds outermost: a partly finished sweep already covers every point once.
        for &seed in &seeds {
            for p in &points {
                let index = tasks.len();
                let mut set: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v}")).collect();
                set.push(format!("run.seed={seed}"));
                let where_ = || {
                    let mut d: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v}")).collect();
                    d.push(format!("seed={seed}"));
                    format!("group '{gname}' task {index} ({})", d.join(", "))
                };
                let raw_cfg = apply_overrides(base_table.clone(), &set).map_err(|e| spec_err(path, format!("{}: {e}", where_())))?;
                let key = toml::to_string(&raw_cfg).map_err(|e| Error::config("config", e.to_string()))?;
                if let Some(other) = seen.insert(key, index) {
                    return Err(spec_err(path, format!("{}: same config as task {other}", where_())));
                }
                let cfg = config::resolve(raw_cfg).map_err(|e| spec_err(path, format!("{}: {e}", where_())))?;
                max_threads = max_threads.max(cfg.threads);
                let parameters: BTreeMap<String, serde_json::Value> =
                    p.iter().map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or(serde_json::Value::Null))).collect();
                tasks.push(Task {
                    index,
                    group: gname.clone(),
                    parameters,
                    seed,
                    output: format!("runs/{index:0width$}-{gname}.mcap"),
                    set,
                    n_particles: cfg.n_particles as u64,
                    steps: cfg.steps_total,
                });
            }
        }
        let count = tasks.len() - first;
        let base_file = format!("base-{gname}.toml");
        let mut text = format!("# Base config of sweep group '{gname}' (written by `granlog sweep plan`).\n");
        text.push_str(&toml::to_string_pretty(&base_table).map_err(|e| Error::config("config", e.to_string()))?);
        base_configs.push((base_file.clone(), text));
        let cpus = raw.slurm.cpus_per_task.unwrap_or(max_threads);
        let time = g.slurm_time.clone().or_else(|| raw.slurm.time.clone());
        let mut off = first;
        while off < first + count {
            let n = (first + count - off).min(max_array_size);
            chunks.push(Chunk { group: gname.clone(), offset: off, count: n, cpus_per_task: cpus, time: time.clone() });
            off += n;
        }
        groups_out.push(Group {
            name: gname,
            role: g.role,
            base_config: base_file,
            axes: axes
                .iter()
                .map(|a| AxisInfo {
                    name: a.name.clone(),
                    key: a.key.clone(),
                    values: a.values.iter().map(|v| serde_json::to_value(v).unwrap_or(serde_json::Value::Null)).collect(),
                })
                .collect(),
            seeds,
            first_index: first,
            count,
            skip_s: g.skip_s,
            slurm_time: g.slurm_time,
            refines: g.refines,
        });
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        name,
        granlog_version: env!("CARGO_PKG_VERSION").into(),
        spec: "sweep.toml".into(),
        max_array_size,
        groups: groups_out,
        slurm: raw.slurm,
        collect: raw.collect,
        report: raw.report,
        chunks,
        tasks,
    };
    Ok(Planned { manifest, base_configs, spec_text: text.to_string() })
}
