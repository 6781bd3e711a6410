//! `sweep collect DIR`: a table of every task's log (metadata, mean P and T
//! from /pressure and /stats), pooled points per curve, and the analyzer
//! pipeline of each group's role run through [`Analyzers`]. Writes DIR/collect/.

use super::analyzers::Analyzers;
use super::check::{Measured, State};
use super::manifest::{Role, Sweep};
use super::status::{self, Status};
use crate::error::{Error, Result};
use crate::{Simulator, TaskSettings};
use granlog_sweep::slurm;
use granlog_analysis::stats;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod steps;
mod tables;

use steps::{plan_steps, run_steps};
pub use tables::{points_csv, runs_csv};

/// Where collect writes (named by the sweep crate, which creates it at plan time).
pub use granlog_sweep::manifest::COLLECT_DIR;

use granlog_sweep::manifest::Params;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRow {
    pub index: usize,
    pub group: String,
    pub state: State,
    pub seed: u64,
    pub parameters: Params,
    pub output: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The log's `run` metadata (empty unless the log was readable).
    pub metadata: BTreeMap<String, String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<Measured>,
}

impl RunRow {
    fn meta_f64(&self, k: &str) -> Option<f64> {
        self.metadata.get(k).and_then(|s| s.parse().ok())
    }
}

/// Runs of one group that differ only in the curve's free variable (φ̄ for
/// eos and coexistence, the cell size for sizes) and the seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Curve {
    pub id: String,
    pub group: String,
    pub role: Role,
    pub parameters: Params,
    pub tasks: Vec<usize>,
    pub complete: Vec<usize>,
    /// For coexistence curves: the eos curve at the same drive and contacts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eos_curve: Option<String>,
}

/// Seeds of one parameter point pooled (a stand-in for `analyze eos`, which
/// skips and weights windows its own way).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Point {
    pub curve: String,
    pub parameters: Params,
    pub volume_fraction: f64,
    pub v: f64,
    pub n_runs: usize,
    #[serde(rename = "p_pa")]
    pub p_mean_pa: Option<f64>,
    /// Standard error over seeds (n_runs >= 2), else the run's block error.
    pub p_err_pa: Option<f64>,
    #[serde(rename = "temperature_j")]
    pub temperature_mean_j: Option<f64>,
    pub box_m: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepState {
    Ok,
    Failed,
    /// `granlog analyze SUB` does not exist in this binary yet.
    AwaitingAnalyzer,
    /// A step it needs did not succeed.
    Blocked,
    /// No complete input logs.
    NoInput,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Step {
    pub id: String,
    pub curve: String,
    pub subcommand: String,
    pub args: Vec<String>,
    pub command: String,
    /// stdout is saved here (JSON for `--json` steps), relative to DIR.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stdout_file: Option<String>,
    /// Files the step writes, relative to DIR.
    pub outputs: Vec<String>,
    pub needs: Vec<String>,
    pub state: StepState,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// How a step's message begins when collect kept its whole earlier result
/// because its input logs are gone (the file was written by the granlog of
/// that earlier collect).
pub const KEPT_WHOLE: &str = "kept from the earlier collect:";

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Collected {
    pub name: String,
    pub dir: String,
    pub status: StatusSummary,
    pub curves: Vec<Curve>,
    pub points: Vec<Point>,
    pub steps: Vec<Step>,
    pub analyzers_available: BTreeMap<String, bool>,
    #[serde(skip)]
    pub rows: Vec<RunRow>,
    /// Each task's settings (by task index), from the simulator; None
    /// where its config does not resolve.
    #[serde(skip)]
    pub settings: Vec<Option<TaskSettings>>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StatusSummary {
    pub tasks: usize,
    /// Tasks with a complete row: a complete log, or a row kept from the
    /// earlier collect for a log that is gone (`kept` of them).
    pub complete: usize,
    /// Of `complete`, the rows kept for logs that are gone; their tasks are
    /// not in `array` or `resubmit` (rerunning them gives the same log).
    #[serde(default)]
    pub kept: usize,
    /// Tasks by state, under the states' names (`State::as_str`).
    #[serde(deserialize_with = "state_counts")]
    pub counts: BTreeMap<&'static str, usize>,
    pub array: String,
    pub resubmit: Vec<String>,
}

/// Reads [`StatusSummary::counts`]: each key the name of a run state this
/// granlog knows.
fn state_counts<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<BTreeMap<&'static str, usize>, D::Error> {
    let counts: BTreeMap<State, usize> = Deserialize::deserialize(d)?;
    Ok(counts.into_iter().map(|(k, n)| (k.as_str(), n)).collect())
}

impl Collected {
    pub fn is_complete(&self) -> bool {
        self.status.complete == self.status.tasks
    }
    pub fn failed_steps(&self) -> Vec<&Step> {
        self.steps.iter().filter(|s| s.state == StepState::Failed).collect()
    }
    pub fn curve(&self, id: &str) -> Option<&Curve> {
        self.curves.iter().find(|c| c.id == id)
    }
    pub fn step(&self, id: &str) -> Option<&Step> {
        self.steps.iter().find(|s| s.id == id)
    }
}

fn free_keys(role: Role) -> &'static [&'static str] {
    match role {
        Role::Eos | Role::Coexistence => &["particles.volume_fraction", "particles.count"],
        Role::Sizes => &["cell.size_d"],
        Role::None => &[],
    }
}

fn rows_from(sweep: &Sweep, st: &Status) -> Vec<RunRow> {
    st.per_task
        .iter()
        .map(|t| {
            let task = &sweep.manifest.tasks[t.index];
            RunRow {
                index: t.index,
                group: t.group.clone(),
                state: t.inspection.state,
                seed: task.seed,
                parameters: task.parameters.clone(),
                output: t.output.clone(),
                reason: t.inspection.reason.clone(),
                metadata: t.inspection.metadata.clone(),
                measured: t.inspection.measured.clone(),
            }
        })
        .collect()
}

/// A run whose log is gone keeps the row an earlier collect wrote for it
/// (DIR/collect/runs.json) if that row was complete for the same task
/// (output, seed, parameters): its metadata and measured P and T stay in
/// the tables and the pooled points, its reason says where they come from.
/// Returns the tasks kept so, in order.
fn keep_rows_of_gone_logs(sweep: &Sweep, rows: &mut [RunRow]) -> Vec<usize> {
    if !rows.iter().any(|r| r.state == State::Missing) {
        return Vec::new();
    }
    let Ok(earlier) = crate::summary::read_rows(sweep) else { return Vec::new() };
    let mut kept = Vec::new();
    for r in rows.iter_mut().filter(|r| r.state == State::Missing) {
        if let Some(e) = earlier.iter().find(|e| e.index == r.index && e.state == State::Complete && same_task(e, r)) {
            *r = RunRow { reason: Some(format!("log gone: row of the earlier {COLLECT_DIR}/runs.json")), ..e.clone() };
            kept.push(r.index);
        }
    }
    kept
}

fn same_task(a: &RunRow, b: &RunRow) -> bool {
    a.output == b.output && a.seed == b.seed && a.parameters == b.parameters
}

/// The tasks whose logs are missing and whose rows collect would keep
/// (see `keep_rows_of_gone_logs`), in order: what `reproduce` does not run
/// again.
pub fn kept_tasks(sweep: &Sweep, sim: &dyn Simulator) -> Vec<usize> {
    let st = status::status(sweep, sim, None, false);
    keep_rows_of_gone_logs(sweep, &mut rows_from(sweep, &st))
}

fn curves_from(sweep: &Sweep, rows: &[RunRow], settings: &[Option<TaskSettings>]) -> Vec<Curve> {
    let mut curves = Vec::new();
    for g in &sweep.manifest.groups {
        if g.role == Role::None {
            continue;
        }
        let free = free_keys(g.role);
        let mut by_key: Vec<(Params, Vec<usize>)> = Vec::new();
        for t in sweep.manifest.tasks.iter().filter(|t| t.group == g.name) {
            let p: Params = t.parameters.iter().filter(|(k, _)| !free.contains(&k.as_str())).map(|(k, v)| (k.clone(), v.clone())).collect();
            match by_key.iter_mut().find(|(q, _)| *q == p) {
                Some((_, v)) => v.push(t.index),
                None => by_key.push((p, vec![t.index])),
            }
        }
        let many = by_key.len() > 1;
        for (k, (parameters, tasks)) in by_key.into_iter().enumerate() {
            let complete: Vec<usize> = tasks.iter().copied().filter(|&i| rows[i].state == State::Complete).collect();
            // Refinement runs join the curve they were planned for.
            if let Some(target) = &g.refines
                && let Some(c) = curves.iter_mut().find(|c: &&mut Curve| c.group == *target && c.parameters == parameters)
            {
                c.tasks.extend(tasks);
                c.complete.extend(complete);
                continue;
            }
            curves.push(Curve {
                id: if many { format!("{}-{k}", g.name) } else { g.name.clone() },
                group: g.name.clone(),
                role: g.role,
                parameters,
                tasks,
                complete,
                eos_curve: None,
            });
        }
    }
    // Match each long-cell curve to the EOS measured with the same drive and
    // contacts, from the task configs (so the match exists before any run
    // ends): the typed `run` metadata the task's log will carry, compared
    // bit for bit.
    let signature = |c: &Curve| -> Option<Vec<u64>> {
        let m = settings[*c.tasks.first()?].as_ref()?.metadata.as_ref()?;
        Some([m.amplitude_m, m.frequency_hz, m.restitution, m.contact_time_s, m.gravity_m_per_s2, m.diameter_m].map(f64::to_bits).to_vec())
    };
    let eos: Vec<(String, Option<Vec<u64>>)> = curves.iter().filter(|c| c.role == Role::Eos).map(|c| (c.id.clone(), signature(c))).collect();
    for c in curves.iter_mut().filter(|c| c.role == Role::Coexistence) {
        let sig = signature(c);
        c.eos_curve = eos.iter().find(|(_, s)| sig.is_some() && *s == sig).map(|(id, _)| id.clone());
    }
    curves
}

fn points_from(curves: &[Curve], rows: &[RunRow]) -> Vec<Point> {
    let mut points = Vec::new();
    for c in curves {
        let mut by: Vec<(Params, Vec<&RunRow>)> = Vec::new();
        for &i in &c.complete {
            let r = &rows[i];
            match by.iter_mut().find(|(p, _)| *p == r.parameters) {
                Some((_, v)) => v.push(r),
                None => by.push((r.parameters.clone(), vec![r])),
            }
        }
        for (parameters, runs) in by {
            let phi = runs[0].meta_f64("volume_fraction").unwrap_or(f64::NAN);
            let ps: Vec<f64> = runs.iter().filter_map(|r| r.measured.as_ref()?.p_mean_pa).collect();
            let ts: Vec<f64> = runs.iter().filter_map(|r| r.measured.as_ref()?.temperature_mean_j).collect();
            let err = if ps.len() >= 2 { Some(stats::std_error(&ps)) } else { runs[0].measured.as_ref().and_then(|m| m.p_err_pa) };
            points.push(Point {
                curve: c.id.clone(),
                parameters,
                volume_fraction: phi,
                v: 1.0 / phi,
                n_runs: ps.len(),
                p_mean_pa: (!ps.is_empty()).then(|| stats::mean(&ps)),
                p_err_pa: err.filter(|e| e.is_finite()),
                temperature_mean_j: (!ts.is_empty()).then(|| stats::mean(&ts)),
                box_m: runs[0].metadata.get("box_m").cloned().unwrap_or_default(),
            });
        }
    }
    points.sort_by(|a, b| a.curve.cmp(&b.curve).then(a.volume_fraction.total_cmp(&b.volume_fraction)));
    points
}

/// Every task's settings, by task index.
pub fn task_settings(sweep: &Sweep, sim: &dyn Simulator) -> Vec<Option<TaskSettings>> {
    sweep.manifest.tasks.iter().map(|t| sim.task_settings(sweep, t).ok()).collect()
}

pub(super) fn write(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Collects a sweep: inspects every log, writes DIR/collect/{runs.csv,
/// runs.json, points.csv, analysis.json, collected.json} and runs the
/// analyzer steps. The reports of a sweep from `reproduce` are written from
/// the result by `report::write_reports`, which the CLI calls next.
pub fn collect(sweep: &Sweep, an: &dyn Analyzers, sim: &dyn Simulator, quiet: bool) -> Result<Collected> {
    let st = status::status(sweep, sim, None, true);
    let mut rows = rows_from(sweep, &st);
    let kept = keep_rows_of_gone_logs(sweep, &mut rows);
    if !kept.is_empty() {
        eprintln!(
            "granlog: collect: the logs of {} complete task(s) are gone (tasks {}): their rows, and the analyzer results that need those logs, are kept from the earlier {COLLECT_DIR}/",
            kept.len(),
            slurm::array_list(&kept).replace(',', ", ")
        );
    }
    let settings = task_settings(sweep, sim);
    let curves = curves_from(sweep, &rows, &settings);
    let points = points_from(&curves, &rows);
    let out_dir = sweep.dir.join(COLLECT_DIR);
    std::fs::create_dir_all(&out_dir).map_err(|e| Error::io(&out_dir, e))?;
    let mut steps = plan_steps(sweep, an, &curves);
    // Each log's φ̄ (kept rows included), by file name: what an EOS table
    // merged from an earlier collect's rows and new ones is matched on.
    let phi_of: BTreeMap<String, f64> = rows
        .iter()
        .filter_map(|r| Some((Path::new(&r.output).file_name()?.to_string_lossy().into_owned(), r.meta_f64("volume_fraction")?)))
        .collect();
    run_steps(sweep, an, &mut steps, &phi_of, quiet)?;
    let mut param_keys: Vec<String> = sweep.manifest.tasks.iter().flat_map(|t| t.parameters.keys().cloned()).collect();
    param_keys.sort();
    param_keys.dedup();
    write(&out_dir.join("runs.csv"), &runs_csv(&rows, &param_keys))?;
    write(&out_dir.join("runs.json"), &(serde_json::to_string_pretty(&rows).unwrap_or_default() + "\n"))?;
    write(&out_dir.join("points.csv"), &points_csv(&points))?;
    let mut subs: Vec<&str> = steps.iter().map(|s| s.subcommand.as_str()).collect();
    subs.sort_unstable();
    subs.dedup();
    let analyzers_available = subs.iter().map(|s| (s.to_string(), an.available(s))).collect();
    let collected = Collected {
        name: sweep.manifest.name.clone(),
        dir: sweep.dir.display().to_string(),
        status: status_with_kept(sweep, &st, &kept),
        curves,
        points,
        steps,
        analyzers_available,
        rows,
        settings,
    };
    write(&out_dir.join("analysis.json"), &(serde_json::to_string_pretty(&collected.steps).unwrap_or_default() + "\n"))?;
    write(&out_dir.join("collected.json"), &(serde_json::to_string_pretty(&collected).unwrap_or_default() + "\n"))?;
    Ok(collected)
}

/// The sweep's status with the kept rows counted as complete: they leave
/// `missing` and the lists of tasks to run again.
fn status_with_kept(sweep: &Sweep, st: &Status, kept: &[usize]) -> StatusSummary {
    let mut counts = st.counts.clone();
    if let Some(n) = counts.get_mut(State::Missing.as_str()) {
        *n -= kept.len();
    }
    *counts.entry(State::Complete.as_str()).or_insert(0) += kept.len();
    let rerun: Vec<usize> = st.rerun.iter().copied().filter(|i| kept.binary_search(i).is_err()).collect();
    StatusSummary {
        tasks: st.tasks,
        complete: st.complete + kept.len(),
        kept: kept.len(),
        counts,
        array: slurm::array_list(&rerun),
        resubmit: slurm::resubmit_commands(&sweep.manifest, &sweep.dir, &rerun),
    }
}

/// The text summary of `sweep collect`.
pub fn render(c: &Collected) -> String {
    let kept = if c.status.kept > 0 { format!(" ({} of them kept from the earlier collect, their logs gone)", c.status.kept) } else { String::new() };
    let mut s = format!("sweep {} ({}): {} of {} tasks complete{kept}\n", c.name, c.dir, c.status.complete, c.status.tasks);
    if !c.status.array.is_empty() {
        s.push_str(&format!("  to run again: --array={}\n", c.status.array));
    }
    s.push_str(&format!("  tables: {0}/runs.csv, {0}/points.csv\n", COLLECT_DIR));
    if !c.points.is_empty() {
        s.push_str("  pooled points (mean of seeds; `analyze eos` supersedes these):\n");
        s.push_str(&format!("  {:<14} {:>9} {:>9} {:>4} {:>12} {:>10}\n", "curve", "phi", "v", "runs", "P [Pa]", "err [Pa]"));
        for p in &c.points {
            s.push_str(&format!(
                "  {:<14} {:>9.5} {:>9.3} {:>4} {:>12} {:>10}\n",
                p.curve,
                p.volume_fraction,
                p.v,
                p.n_runs,
                p.p_mean_pa.map_or("-".into(), |x| format!("{x:.5}")),
                p.p_err_pa.map_or("-".into(), |x| format!("{x:.5}"))
            ));
        }
    }
    let count = |st: StepState| c.steps.iter().filter(|x| x.state == st).count();
    if !c.steps.is_empty() {
        s.push_str(&format!(
            "  analyzer steps: {} ok, {} failed, {} awaiting `granlog analyze`, {} blocked, {} without input (see {}/analysis.json)\n",
            count(StepState::Ok),
            count(StepState::Failed),
            count(StepState::AwaitingAnalyzer),
            count(StepState::Blocked),
            count(StepState::NoInput),
            COLLECT_DIR
        ));
        for st in c.steps.iter().filter(|x| x.state == StepState::Failed) {
            s.push_str(&format!("    failed {}: {}\n", st.id, st.message.as_deref().unwrap_or("")));
        }
    }
    s
}

pub fn collect_dir(dir: &Path) -> PathBuf {
    dir.join(COLLECT_DIR)
}
