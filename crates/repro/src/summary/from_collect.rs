//! A collected sweep read back from the tables `sweep collect` wrote
//! (DIR/collect/{collected.json, runs.json}), so that summary.json and the
//! reports can be written again where the logs are gone: a reproduction
//! folder copied into a repository keeps its collect/ tables, never its logs.
//! `granlog reproduce --dir DIR --from-collect` calls it.

use crate::error::{Error, Result};
use crate::Simulator;
use crate::check::{Measured, State};
use crate::collect::{COLLECT_DIR, Collected, Curve, Point, RunRow, StatusSummary, Step, StepState, task_settings};
use crate::manifest::{Role, Sweep};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The curves' and runs' fixed parameters, as collect types them.
use granlog_sweep::manifest::Params;

/// The states as collect writes them (kebab-case), in both directions.
const STATES: [State; 7] = [State::Complete, State::Missing, State::Running, State::Broken, State::Unstable, State::Stale, State::Failed];
const STEP_STATES: [(StepState, &str); 5] = [
    (StepState::Ok, "ok"),
    (StepState::Failed, "failed"),
    (StepState::AwaitingAnalyzer, "awaiting-analyzer"),
    (StepState::Blocked, "blocked"),
    (StepState::NoInput, "no-input"),
];

#[derive(Deserialize)]
struct StatusIn {
    tasks: usize,
    complete: usize,
    counts: BTreeMap<String, usize>,
    array: String,
    resubmit: Vec<String>,
}

#[derive(Deserialize)]
struct CurveIn {
    id: String,
    group: String,
    role: Role,
    parameters: Params,
    tasks: Vec<usize>,
    complete: Vec<usize>,
    eos_curve: Option<String>,
}

#[derive(Deserialize)]
struct PointIn {
    curve: String,
    parameters: Params,
    volume_fraction: f64,
    v: f64,
    n_runs: usize,
    p_pa: Option<f64>,
    p_err_pa: Option<f64>,
    temperature_j: Option<f64>,
    box_m: String,
}

#[derive(Deserialize)]
struct StepIn {
    id: String,
    curve: String,
    subcommand: String,
    args: Vec<String>,
    command: String,
    stdout_file: Option<String>,
    outputs: Vec<String>,
    needs: Vec<String>,
    state: String,
    message: Option<String>,
}

#[derive(Deserialize)]
struct CollectedIn {
    name: String,
    dir: String,
    status: StatusIn,
    curves: Vec<CurveIn>,
    points: Vec<PointIn>,
    steps: Vec<StepIn>,
    analyzers_available: BTreeMap<String, bool>,
}

#[derive(Deserialize)]
struct MeasuredIn {
    windows_total: usize,
    windows_used: usize,
    skip_s: f64,
    p_pa: Option<f64>,
    p_err_pa: Option<f64>,
    temperature_j: Option<f64>,
    sim_time_s: Option<f64>,
}

#[derive(Deserialize)]
struct RowIn {
    index: usize,
    group: String,
    state: String,
    seed: u64,
    parameters: Params,
    output: String,
    reason: Option<String>,
    metadata: BTreeMap<String, String>,
    measured: Option<MeasuredIn>,
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::ConfigFile { path: path.to_path_buf(), message: format!("not a table of `sweep collect`: {e}") })
}

fn state(path: &Path, s: &str) -> Result<State> {
    STATES.into_iter().find(|x| x.as_str() == s).ok_or_else(|| Error::ConfigFile { path: path.to_path_buf(), message: format!("unknown run state '{s}'") })
}

fn step_state(path: &Path, s: &str) -> Result<StepState> {
    STEP_STATES.iter().find(|x| x.1 == s).map(|x| x.0).ok_or_else(|| Error::ConfigFile { path: path.to_path_buf(), message: format!("unknown step state '{s}'") })
}

fn row(path: &Path, r: RowIn) -> Result<RunRow> {
    let measured = r.measured.map(|m| Measured {
        windows_total: m.windows_total,
        windows_used: m.windows_used,
        skip_s: m.skip_s,
        p_mean_pa: m.p_pa,
        p_err_pa: m.p_err_pa,
        temperature_mean_j: m.temperature_j,
        sim_time_s: m.sim_time_s,
    });
    Ok(RunRow {
        index: r.index,
        group: r.group,
        state: state(path, &r.state)?,
        seed: r.seed,
        parameters: r.parameters,
        output: r.output,
        reason: r.reason,
        metadata: r.metadata,
        measured,
    })
}

fn step(path: &Path, s: StepIn) -> Result<Step> {
    Ok(Step {
        state: step_state(path, &s.state)?,
        id: s.id,
        curve: s.curve,
        subcommand: s.subcommand,
        args: s.args,
        command: s.command,
        stdout_file: s.stdout_file,
        outputs: s.outputs,
        needs: s.needs,
        message: s.message,
    })
}

/// The status counts under collect's own names (a count of a state this
/// granlog does not know is an error, not silently dropped).
fn counts(path: &Path, c: BTreeMap<String, usize>) -> Result<BTreeMap<&'static str, usize>> {
    c.into_iter().map(|(k, n)| Ok((state(path, &k)?.as_str(), n))).collect()
}

/// The rows of DIR/collect/runs.json, as an earlier collect wrote them.
pub(crate) fn read_rows(sweep: &Sweep) -> Result<Vec<RunRow>> {
    let rpath = sweep.dir.join(COLLECT_DIR).join("runs.json");
    let rows: Vec<RowIn> = read_json(&rpath)?;
    rows.into_iter().map(|r| row(&rpath, r)).collect()
}

/// The `Collected` that `collect` returned when it wrote DIR/collect, read
/// from its tables (the analyzers' JSON stays in DIR/collect, where the
/// summary reads it).
pub fn read_collected(sweep: &Sweep, sim: &dyn Simulator) -> Result<Collected> {
    let dir = sweep.dir.join(COLLECT_DIR);
    let (cpath, rpath) = (dir.join("collected.json"), dir.join("runs.json"));
    let c: CollectedIn = read_json(&cpath)?;
    let rows = read_rows(sweep)?;
    if rows.len() != sweep.manifest.tasks.len() || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(Error::ConfigFile { path: rpath, message: format!("{} rows for the {} tasks of the manifest, or out of order", rows.len(), sweep.manifest.tasks.len()) });
    }
    let s = c.status;
    let status = StatusSummary { tasks: s.tasks, complete: s.complete, counts: counts(&cpath, s.counts)?, array: s.array, resubmit: s.resubmit };
    let curves = c
        .curves
        .into_iter()
        .map(|v| Curve { id: v.id, group: v.group, role: v.role, parameters: v.parameters, tasks: v.tasks, complete: v.complete, eos_curve: v.eos_curve })
        .collect();
    let points = c
        .points
        .into_iter()
        .map(|p| Point {
            curve: p.curve,
            parameters: p.parameters,
            volume_fraction: p.volume_fraction,
            v: p.v,
            n_runs: p.n_runs,
            p_mean_pa: p.p_pa,
            p_err_pa: p.p_err_pa,
            temperature_mean_j: p.temperature_j,
            box_m: p.box_m,
        })
        .collect();
    let steps = c.steps.into_iter().map(|s| step(&cpath, s)).collect::<Result<Vec<_>>>()?;
    Ok(Collected { name: c.name, dir: c.dir, status, curves, points, steps, analyzers_available: c.analyzers_available, rows, settings: task_settings(sweep, sim) })
}
