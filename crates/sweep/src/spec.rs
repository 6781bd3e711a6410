//! The sweep spec (SWEEP.toml): a base preset or config plus axes, expanded
//! into the tasks of a manifest. Every task config is resolved here (by the
//! host's [`TaskConfig`]), so a bad axis value is reported at plan time,
//! naming the group and task.

mod axes;

use crate::TaskConfig;
use crate::error::{BoxError, Error, Result};
use crate::manifest::*;
use axes::{Axis, config_partners, parse_axes};
use serde::Deserialize;
use std::collections::HashMap;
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

/// A `[[group]]` table of the spec, and the one group a spec without them
/// gives at top level.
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
    /// EOS groups: the densest φ the equal-areas construction uses
    /// (`analyze maxwell --phi-max`).
    eos_phi_max: Option<f64>,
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

pub(crate) fn spec_err(path: &Path, message: impl Into<String>) -> Error {
    Error::file(path, message)
}

/// The host refused a config: the spec, where in it, and the host's error.
fn host_err(path: &Path, context: String) -> impl FnOnce(BoxError) -> Error {
    let path = path.to_path_buf();
    move |source| Error::Config { path, context, source }
}

/// Names that end up in file names and Slurm job names.
pub fn valid_name(s: &str) -> bool {
    !s.is_empty() && s.len() <= 64 && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.') && !s.starts_with('.')
}

fn set_key(s: &str) -> &str {
    s.split_once('=').map_or(s, |(k, _)| k).trim()
}

/// A parsed group before indices are assigned.
struct Pending {
    /// The axis points, each a list of (config key, value).
    points: Vec<Vec<(String, toml::Value)>>,
    seeds: Vec<u64>,
    /// The complete base config.
    base: toml::Table,
    src: RawGroup,
    axes: Vec<Axis>,
}

impl Pending {
    fn tasks(&self) -> usize {
        self.points.len() * self.seeds.len()
    }
}

/// Parses and expands a spec file. `max_array_size` is the cluster's
/// MaxArraySize: every array chunk has at most that many tasks, indexed
/// 0..count-1, so every SLURM_ARRAY_TASK_ID stays below it.
pub fn plan(config: &dyn TaskConfig, path: &Path, max_array_size: usize) -> Result<Planned> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    plan_text(config, path, &text, max_array_size)
}

/// [`plan`] of a spec's text (`path` names it in errors and places the
/// group's relative config files).
pub fn plan_text(config: &dyn TaskConfig, path: &Path, text: &str, max_array_size: usize) -> Result<Planned> {
    if max_array_size == 0 {
        return Err(Error::setting("--max-array-size", "must be at least 1"));
    }
    let mut raw: RawSpec = toml::from_str(text).map_err(|e| spec_err(path, e.to_string().trim()))?;
    let name = sweep_name(path, &raw)?;
    let groups = group_sources(path, &mut raw)?;
    check_options(path, &raw)?;
    let mut pending: Vec<Pending> = Vec::new();
    for g in groups {
        let p = prepare_group(config, path, g, &pending)?;
        pending.push(p);
    }
    let n_total: usize = pending.iter().map(Pending::tasks).sum();
    let mut out = Expanded { width: (n_total.max(1) - 1).to_string().len().max(5), ..Expanded::default() };
    for p in pending {
        out.expand_group(config, path, p, &raw.slurm, max_array_size)?;
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        name,
        granlog_version: env!("CARGO_PKG_VERSION").into(),
        spec: "sweep.toml".into(),
        max_array_size,
        groups: out.groups,
        slurm: raw.slurm,
        collect: raw.collect,
        report: raw.report,
        chunks: out.chunks,
        tasks: out.tasks,
    };
    Ok(Planned { manifest, base_configs: out.base_configs, spec_text: text.to_string() })
}

/// The spec's `name`, else its file name.
fn sweep_name(path: &Path, raw: &RawSpec) -> Result<String> {
    let name = match raw.name.clone() {
        Some(n) => n,
        None => path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into()),
    };
    if !valid_name(&name) {
        return Err(spec_err(path, format!("name '{name}': use letters, digits, '-', '_' or '.' (it names Slurm jobs)")));
    }
    Ok(name)
}

/// The `[[group]]` tables, or the one group `main` given at top level.
fn group_sources(path: &Path, raw: &mut RawSpec) -> Result<Vec<RawGroup>> {
    let top_level = raw.preset.is_some()
        || raw.config.is_some()
        || raw.set.is_some()
        || raw.role.is_some()
        || raw.axes.is_some()
        || raw.skip_s.is_some()
        || raw.slurm_time.is_some();
    if raw.group.is_empty() {
        Ok(vec![RawGroup {
            name: "main".into(),
            preset: raw.preset.take(),
            config: raw.config.take(),
            set: raw.set.take().unwrap_or_default(),
            role: raw.role.take().unwrap_or_default(),
            axes: raw.axes.take(),
            skip_s: raw.skip_s,
            eos_phi_max: None,
            slurm_time: raw.slurm_time.take(),
            refines: None,
        }])
    } else if top_level {
        Err(spec_err(path, "give either [[group]] tables or a top-level preset/config/set/axes, not both"))
    } else {
        Ok(std::mem::take(&mut raw.group))
    }
}

/// The sweep-wide `[collect]` and `[slurm]` options.
fn check_options(path: &Path, raw: &RawSpec) -> Result<()> {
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
    Ok(())
}

/// A group's name, options and `refines` against the groups before it.
fn check_group(path: &Path, g: &RawGroup, earlier: &[Pending]) -> Result<()> {
    if !valid_name(&g.name) {
        return Err(spec_err(path, format!("group name '{}': use letters, digits, '-', '_' or '.'", g.name)));
    }
    if earlier.iter().any(|p| p.src.name == g.name) {
        return Err(spec_err(path, format!("group name '{}' appears twice", g.name)));
    }
    if let Some(s) = g.skip_s
        && !(s.is_finite() && s >= 0.0)
    {
        return Err(spec_err(path, format!("group '{}': skip_s: {s} must be a number >= 0", g.name)));
    }
    if let Some(phi) = g.eos_phi_max
        && !(g.role == Role::Eos && phi.is_finite() && phi > 0.0 && phi <= 1.0)
    {
        return Err(spec_err(path, format!("group '{}': eos_phi_max: {phi} must be a volume fraction in (0, 1], in a group with role = \"eos\"", g.name)));
    }
    if let Some(target) = &g.refines {
        let earlier = earlier.iter().find(|p| p.src.name == *target).map(|p| p.src.role);
        if g.role != Role::Eos || earlier != Some(Role::Eos) {
            return Err(spec_err(
                path,
                format!("group '{}': refines = \"{target}\" must name an earlier group, and both must have role = \"eos\"", g.name),
            ));
        }
    }
    Ok(())
}

/// The group's complete base config from its preset or config file.
fn base_config(config: &dyn TaskConfig, path: &Path, g: &RawGroup) -> Result<toml::Table> {
    let spec_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base = match (&g.preset, &g.config) {
        (Some(p), None) => config.base(Some(p), None, &g.set),
        (None, Some(c)) => {
            let c = if c.is_relative() { spec_dir.join(c) } else { c.clone() };
            config.base(None, Some(&c), &g.set)
        }
        _ => return Err(spec_err(path, format!("group '{}': give preset = \"NAME\" or config = \"FILE\" (one of them)", g.name))),
    };
    let mut base = base.map_err(host_err(path, format!("group '{}': base config", g.name)))?;
    // A sweep runs its tasks side by side, each on one thread unless the
    // spec says otherwise, not each on every CPU of the planning host.
    if let Some(run) = base.get_mut("run").and_then(toml::Value::as_table_mut) {
        run.entry("threads").or_insert(toml::Value::Integer(1));
    }
    Ok(base)
}

/// Checks a group, builds its base config and its axis points.
fn prepare_group(config: &dyn TaskConfig, path: &Path, g: RawGroup, earlier: &[Pending]) -> Result<Pending> {
    check_group(path, &g, earlier)?;
    let base = base_config(config, path, &g)?;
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
    if total.saturating_add(earlier.iter().map(Pending::tasks).sum::<usize>()) > MAX_TASKS {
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
    Ok(Pending { points, seeds, base, src: g, axes })
}

/// The manifest's groups, tasks and chunks as the groups are expanded.
#[derive(Default)]
struct Expanded {
    groups: Vec<Group>,
    tasks: Vec<Task>,
    chunks: Vec<Chunk>,
    base_configs: Vec<(String, String)>,
    /// Each task's config, to find two tasks of one config.
    seen: HashMap<String, usize>,
    /// Digits of the task index in output names.
    width: usize,
}

impl Expanded {
    /// Appends a group's tasks (seeds outermost), its base config file, its
    /// array chunks and its manifest entry.
    fn expand_group(&mut self, config: &dyn TaskConfig, path: &Path, p: Pending, slurm: &SlurmOptions, max_array_size: usize) -> Result<()> {
        let gname = p.src.name.clone();
        let first = self.tasks.len();
        let mut max_threads = 1;
        // Seeds outermost: a partly finished sweep already covers every point once.
        for &seed in &p.seeds {
            for point in &p.points {
                max_threads = max_threads.max(self.add_task(config, path, &gname, &p.base, point, seed)?);
            }
        }
        let count = self.tasks.len() - first;
        let base_file = format!("base-{gname}.toml");
        let mut text = format!("# Base config of sweep group '{gname}' (written by `granlog sweep plan`).\n");
        text.push_str(&toml::to_string_pretty(&p.base).map_err(|e| Error::setting("config", e.to_string()))?);
        self.base_configs.push((base_file.clone(), text));
        let cpus = slurm.cpus_per_task.unwrap_or(max_threads);
        let time = p.src.slurm_time.clone().or_else(|| slurm.time.clone());
        let mut off = first;
        while off < first + count {
            let n = (first + count - off).min(max_array_size);
            self.chunks.push(Chunk { group: gname.clone(), offset: off, count: n, cpus_per_task: cpus, time: time.clone() });
            off += n;
        }
        let axes = p.axes.iter().map(|a| AxisInfo { name: a.name.clone(), key: a.key.clone(), values: a.values.iter().map(ParamValue::from).collect() });
        self.groups.push(Group {
            name: gname,
            role: p.src.role,
            base_config: base_file,
            axes: axes.collect(),
            seeds: p.seeds,
            first_index: first,
            count,
            skip_s: p.src.skip_s,
            eos_phi_max: p.src.eos_phi_max,
            slurm_time: p.src.slurm_time,
            refines: p.src.refines,
        });
        Ok(())
    }

    /// Resolves one task's config and appends the task; returns its threads.
    fn add_task(&mut self, config: &dyn TaskConfig, path: &Path, gname: &str, base: &toml::Table, point: &[(String, toml::Value)], seed: u64) -> Result<usize> {
        let index = self.tasks.len();
        let mut set: Vec<String> = point.iter().map(|(k, v)| format!("{k}={v}")).collect();
        set.push(format!("run.seed={seed}"));
        let where_ = || {
            let mut d: Vec<String> = point.iter().map(|(k, v)| format!("{k}={v}")).collect();
            d.push(format!("seed={seed}"));
            format!("group '{gname}' task {index} ({})", d.join(", "))
        };
        let raw_cfg = config.apply(base.clone(), &set).map_err(host_err(path, where_()))?;
        let key = toml::to_string(&raw_cfg).map_err(|e| Error::setting("config", e.to_string()))?;
        if let Some(other) = self.seen.insert(key, index) {
            return Err(spec_err(path, format!("{}: same config as task {other}", where_())));
        }
        let cfg = config.resolve(&raw_cfg).map_err(host_err(path, where_()))?;
        let parameters: Params = point.iter().map(|(k, v)| (k.clone(), ParamValue::from(v))).collect();
        let width = self.width;
        self.tasks.push(Task {
            index,
            group: gname.to_string(),
            parameters,
            seed,
            output: format!("runs/{index:0width$}-{gname}.mcap"),
            set,
            n_particles: cfg.n_particles,
            steps: cfg.steps,
        });
        Ok(cfg.threads)
    }
}
