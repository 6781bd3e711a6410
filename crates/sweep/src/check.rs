//! Is a task's output complete? A finished log (footer reached, CRCs good)
//! whose `run_end` status is `complete` and whose config is the task's.
//! Optionally measures the mean pressure and temperature from /pressure and
//! /stats on the way (one streaming pass either way).

use granlog_analysis::replay::LogReader;
use granlog_analysis::stats;
use granlog_schema::Result;
use granlog_schema::meta::RunStatus;
use granlog_schema::{CONFIG_ATTACHMENT, RUN_METADATA, RunEnd, topic, v1};
use prost::Message;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum State {
    Complete,
    /// No output and no live temporary file.
    Missing,
    /// No output, but a temporary file written to recently.
    Running,
    /// An output that is unreadable, unfinished or not a granlog run.
    Broken,
    /// A finished log whose run stopped on a numerical instability; running
    /// it again gives the same result, so it is not resubmitted.
    Unstable,
    /// A complete log of another config (the sweep was planned again).
    Stale,
    /// No output: the task's last attempt ended on an error (a full or
    /// read-only disk, say) that it recorded in `logs/.NAME.failed`.
    Failed,
}

impl State {
    pub fn as_str(self) -> &'static str {
        match self {
            State::Complete => "complete",
            State::Missing => "missing",
            State::Running => "running",
            State::Broken => "broken",
            State::Unstable => "unstable",
            State::Stale => "stale",
            State::Failed => "failed",
        }
    }
    /// Whether running the task again can fix it.
    pub fn rerun_helps(self) -> bool {
        matches!(self, State::Missing | State::Broken | State::Stale | State::Failed)
    }
}

#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct Measured {
    pub windows_total: usize,
    pub windows_used: usize,
    pub skip_s: f64,
    /// Mean horizontal pressure P = (Pxx + Pyy)/2 over the used windows, Pa.
    #[serde(rename = "p_pa")]
    pub p_mean_pa: Option<f64>,
    /// Its standard error (block average over windows), Pa.
    pub p_err_pa: Option<f64>,
    #[serde(rename = "temperature_j")]
    pub temperature_mean_j: Option<f64>,
    pub sim_time_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Inspection {
    pub state: State,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    #[serde(skip)]
    pub metadata: BTreeMap<String, String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<Measured>,
}

impl Inspection {
    fn new(state: State, reason: Option<String>) -> Self {
        Inspection { state, reason, metadata: BTreeMap::new(), measured: None }
    }
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            _ => {
                out.insert(key, v.clone());
            }
        }
    }
}

fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    match (a, b) {
        (toml::Value::Integer(_) | toml::Value::Float(_), toml::Value::Integer(_) | toml::Value::Float(_)) => {
            let f = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)).unwrap();
            f(a) == f(b)
        }
        (toml::Value::Array(x), toml::Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_value(p, q)),
        _ => a == b,
    }
}

/// The first config key where a log's recorded config differs from the
/// task's. Keys only one side has are skipped, so logs stay valid across
/// granlog versions that add config fields; `run.threads` never changes results.
pub fn config_difference(expected: &toml::Table, recorded: &toml::Table) -> Option<String> {
    let (mut e, mut r) = (BTreeMap::new(), BTreeMap::new());
    flatten("", expected, &mut e);
    flatten("", recorded, &mut r);
    e.iter().find_map(|(k, v)| {
        if k == "run.threads" {
            return None;
        }
        match r.get(k) {
            Some(w) if !same_value(v, w) => Some(format!("{k} is {w} in the log, {v} in the manifest")),
            _ => None,
        }
    })
}

/// Inspects a task output. `expected` is the task's raw config as a table;
/// `measure` decodes /pressure and /stats, skipping windows that start
/// before `skip_s` (None: 10 drive periods, or nothing when undriven).
pub fn inspect(path: &Path, expected: Option<&toml::Table>, measure: Option<Option<f64>>) -> Inspection {
    if !path.exists() {
        return Inspection::new(State::Missing, None);
    }
    match inspect_file(path, expected, measure) {
        Ok(i) => i,
        Err(e) => Inspection::new(State::Broken, Some(e.to_string())),
    }
}

fn inspect_file(path: &Path, expected: Option<&toml::Table>, measure: Option<Option<f64>>) -> Result<Inspection> {
    let mut reader = LogReader::open(path)?;
    let (mut p, mut t_p, mut temps, mut t_s) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let want = measure.is_some();
    let outcome = reader.read(|m| {
        if !want {
            return Ok(());
        }
        if m.channel.topic == topic::PRESSURE
            && let Ok(msg) = v1::Pressure::decode(m.data)
        {
            p.push(msg.p_pa);
            t_p.push(msg.time_s - msg.window_s);
        } else if m.channel.topic == topic::STATS
            && let Ok(msg) = v1::Stats::decode(m.data)
        {
            temps.push(msg.temperature_j);
            t_s.push(msg.time_s);
        }
        Ok(())
    })?;
    if !outcome.finished {
        let why = outcome.stopped_by.unwrap_or_else(|| "no footer".into());
        return Ok(Inspection::new(State::Broken, Some(format!("unfinished log: {why}"))));
    }
    let metadata = reader.metadata.get(RUN_METADATA).cloned().unwrap_or_default();
    let Some(end) = reader.metadata.get("run_end") else {
        return Ok(Inspection::new(State::Broken, Some("finished file without run_end metadata (not a granlog run?)".into())));
    };
    // The typed record the run wrote (granlog_schema::RunEnd), not its keys one by one.
    let mut insp = match RunEnd::from_map(end) {
        Ok(RunEnd { status: RunStatus::Complete, .. }) => Inspection::new(State::Complete, None),
        Ok(RunEnd { status: RunStatus::Unstable, error, .. }) => Inspection::new(State::Unstable, error.or(Some("run_end status unstable".into()))),
        Ok(RunEnd { status, .. }) => Inspection::new(State::Broken, Some(format!("run_end status '{}'", status.name()))),
        Err(e) => Inspection::new(State::Broken, Some(format!("run_end: {e}"))),
    };
    if let Some(exp) = expected {
        match reader.attachments.iter().find(|a| a.0 == CONFIG_ATTACHMENT) {
            None => return Ok(Inspection::new(State::Broken, Some(format!("no {CONFIG_ATTACHMENT} attachment")))),
            Some(a) => {
                let text = String::from_utf8_lossy(&a.2);
                match toml::from_str::<toml::Table>(&text) {
                    Err(e) => return Ok(Inspection::new(State::Broken, Some(format!("unreadable {CONFIG_ATTACHMENT}: {e}")))),
                    Ok(rec) => {
                        // Another config's log, whatever its state, is not this task's.
                        if let Some(d) = config_difference(exp, &rec) {
                            insp = Inspection::new(State::Stale, Some(d));
                        }
                    }
                }
            }
        }
    }
    if want {
        let freq: f64 = metadata.get("frequency_hz").and_then(|s| s.parse().ok()).unwrap_or(0.0);
        let skip = match measure.flatten() {
            Some(s) => s,
            None if freq > 0.0 => 10.0 / freq,
            None => 0.0,
        };
        // Window start times carry rounding; a window starting within 1e-9 s of skip counts.
        let used: Vec<f64> = p.iter().zip(&t_p).filter(|(_, t)| **t >= skip - 1e-9).map(|(x, _)| *x).collect();
        let used_t: Vec<f64> = temps.iter().zip(&t_s).filter(|(_, t)| **t > skip + 1e-9).map(|(x, _)| *x).collect();
        let err = if used.len() >= 16 { stats::block_error(&used) } else { stats::std_error(&used) };
        insp.measured = Some(Measured {
            windows_total: p.len(),
            windows_used: used.len(),
            skip_s: skip,
            p_mean_pa: (!used.is_empty()).then(|| stats::mean(&used)),
            p_err_pa: err.is_finite().then_some(err),
            temperature_mean_j: (!used_t.is_empty()).then(|| stats::mean(&used_t)),
            sim_time_s: end.get("sim_time_s").and_then(|s| s.parse().ok()),
        });
    }
    insp.metadata = metadata;
    Ok(insp)
}

/// Temporary files of an output: `runs/.NAME.TAG.tmp`.
pub(crate) fn tmp_prefix(output: &Path) -> (PathBuf, String) {
    let dir = output.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = output.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    (dir, format!(".{name}."))
}

/// This host's name as used in temporary file tags (letters and digits only).
pub fn host_tag() -> String {
    let h = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_else(|_| "host".into());
    let h: String = h.trim().chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    if h.is_empty() { "host".into() } else { h }
}

/// A Slurm job's incarnation: its job id and how often it was requeued
/// (`SLURM_RESTART_COUNT`, absent before the first requeue).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SlurmIncarnation {
    pub job: u64,
    pub restart: u64,
}

impl SlurmIncarnation {
    /// This process's, when it runs inside a Slurm job.
    pub fn current() -> Option<SlurmIncarnation> {
        let job = std::env::var("SLURM_JOB_ID").ok()?.parse().ok()?;
        let restart = std::env::var("SLURM_RESTART_COUNT").ok().and_then(|r| r.parse().ok()).unwrap_or(0);
        Some(SlurmIncarnation { job, restart })
    }
    /// The writer part of a temporary file's tag: `slurmJOB` or `slurmJOBrN`.
    pub fn tag(self) -> String {
        if self.restart == 0 { format!("slurm{}", self.job) } else { format!("slurm{}r{}", self.job, self.restart) }
    }
    pub fn parse(who: &str) -> Option<SlurmIncarnation> {
        let rest = who.strip_prefix("slurm")?;
        let (job, restart) = match rest.split_once('r') {
            Some((j, r)) => (j.parse().ok()?, r.parse().ok()?),
            None => (rest.parse().ok()?, 0),
        };
        Some(SlurmIncarnation { job, restart })
    }
}

/// Whether a temporary file may still be written to: touched within
/// `stale_after`, and, when its tag names a process on this host, that
/// process is alive (so a killed local run is rerun at once). A file of an
/// earlier incarnation of the Slurm job this process runs in is dead
/// however fresh: Slurm requeues a job (node failure, preemption) only
/// once its previous run has ended, usually on another host whose
/// processes cannot be checked from here. Without this, a task requeued
/// within `stale_after` would take its own predecessor for a live
/// duplicate and start from zero instead of its checkpoint.
pub fn tmp_is_live(path: &Path, age: Duration, stale_after: Duration) -> bool {
    if age > stale_after {
        return false;
    }
    let name = path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let Some(tag) = name.strip_suffix(".tmp").and_then(|n| n.rsplit('.').next()) else { return true };
    let Some((who, pid)) = tag.rsplit_once('-') else { return true };
    if let (Some(theirs), Some(mine)) = (SlurmIncarnation::parse(who), SlurmIncarnation::current())
        && theirs.job == mine.job
        && theirs.restart < mine.restart
    {
        return false;
    }
    if who == host_tag() && Path::new("/proc/self").exists() {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    true
}

/// The temporary files of `output` with their age.
pub fn tmp_files(output: &Path) -> Vec<(PathBuf, Duration)> {
    let (dir, prefix) = tmp_prefix(output);
    let Ok(rd) = std::fs::read_dir(&dir) else { return Vec::new() };
    let now = SystemTime::now();
    rd.filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with(&prefix) && n.ends_with(".tmp")
        })
        .map(|e| {
            let age = e.metadata().and_then(|m| m.modified()).ok().and_then(|t| now.duration_since(t).ok()).unwrap_or_default();
            (e.path(), age)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_tags_round_trip() {
        for inc in [SlurmIncarnation { job: 17, restart: 0 }, SlurmIncarnation { job: 17, restart: 3 }] {
            assert_eq!(SlurmIncarnation::parse(&inc.tag()), Some(inc));
        }
        assert_eq!(SlurmIncarnation::parse("gl_n1"), None);
        assert_eq!(SlurmIncarnation::parse("slurmx"), None);
    }

    #[test]
    fn config_difference_ignores_threads_and_new_keys() {
        let a: toml::Table = toml::from_str("[run]\nseed = 1\nthreads = 1\n[x]\nv = 2.0\nnew = 1").unwrap();
        let b: toml::Table = toml::from_str("[run]\nseed = 1\nthreads = 4\n[x]\nv = 2").unwrap();
        assert_eq!(config_difference(&a, &b), None);
        let c: toml::Table = toml::from_str("[run]\nseed = 2\nthreads = 1\n[x]\nv = 2.0").unwrap();
        assert!(config_difference(&a, &c).unwrap().starts_with("run.seed"));
    }
}
