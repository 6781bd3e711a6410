//! `sweep status`: the state of every task's output, and the indices to run
//! again in `--array=` syntax with the sbatch commands that do it.

use crate::TaskConfig;
use crate::check::{self, Inspection, State};
use crate::manifest::Sweep;
use crate::slurm;
use crate::task::{self, STALE_AFTER};
use granlog_schema::error::with_causes;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Duration;

#[derive(Debug, Clone, Serialize)]
pub struct TaskStatus {
    pub index: usize,
    pub group: String,
    pub output: String,
    #[serde(flatten)]
    pub inspection: Inspection,
}

#[derive(Debug, Clone, Serialize)]
pub struct Status {
    pub dir: String,
    pub tasks: usize,
    pub complete: usize,
    pub counts: std::collections::BTreeMap<&'static str, usize>,
    /// Indices whose rerun can help (missing, broken, stale), sorted.
    pub rerun: Vec<usize>,
    /// `rerun` as a Slurm array list.
    pub array: String,
    pub resubmit: Vec<String>,
    pub unstable: Vec<usize>,
    pub running: Vec<usize>,
    pub per_task: Vec<TaskStatus>,
}

impl Status {
    pub fn is_complete(&self) -> bool {
        self.complete == self.tasks
    }
}

/// Inspects every output (in parallel); `measure` as in [`check::inspect`]
/// per task (None: no decoding).
pub fn status(sweep: &Sweep, config: &dyn TaskConfig, stale_after: Option<Duration>, measure: bool) -> Status {
    let stale_after = stale_after.unwrap_or(STALE_AFTER);
    let m = &sweep.manifest;
    let per_task: Vec<TaskStatus> = m
        .tasks
        .par_iter()
        .map(|t| {
            let out = sweep.output_path(t);
            let skip = m.group(&t.group).and_then(|g| g.skip_s).or(m.collect.skip_s);
            let mut insp = match sweep.task_table(config, t) {
                Ok(exp) => check::inspect(&out, Some(&exp), measure.then_some(skip)),
                Err(e) => Inspection { state: State::Broken, reason: Some(with_causes(&e)), metadata: Default::default(), measured: None },
            };
            if insp.state == State::Missing {
                let tmps = check::tmp_files(&out);
                let live = tmps.iter().filter(|(p, age)| check::tmp_is_live(p, *age, stale_after)).count();
                if live > 0 {
                    insp.state = State::Running;
                    insp.reason = Some(format!("{live} temporary file(s) written to in the last {} s", stale_after.as_secs()));
                }
                // The last attempt failed after its last write, unless a
                // temporary file changed since (a newer attempt runs).
                let newest_tmp = tmps.iter().map(|(_, age)| *age).min();
                if let Some((age, reason)) = failure(sweep, &out)
                    && newest_tmp.is_none_or(|t| t >= age)
                {
                    insp.state = State::Failed;
                    insp.reason = Some(reason);
                }
            }
            TaskStatus { index: t.index, group: t.group.clone(), output: t.output.clone(), inspection: insp }
        })
        .collect();
    let mut counts = std::collections::BTreeMap::new();
    for s in [State::Complete, State::Missing, State::Running, State::Broken, State::Unstable, State::Stale, State::Failed] {
        counts.insert(s.as_str(), per_task.iter().filter(|t| t.inspection.state == s).count());
    }
    let pick = |f: &dyn Fn(State) -> bool| per_task.iter().filter(|t| f(t.inspection.state)).map(|t| t.index).collect::<Vec<_>>();
    let rerun = pick(&|s: State| s.rerun_helps());
    let resubmit = slurm::resubmit_commands(m, &sweep.dir, &rerun);
    Status {
        dir: sweep.dir.display().to_string(),
        tasks: m.tasks.len(),
        complete: counts["complete"],
        counts,
        array: slurm::array_list(&rerun),
        rerun,
        resubmit,
        unstable: pick(&|s| s == State::Unstable),
        running: pick(&|s| s == State::Running),
        per_task,
    }
}

/// The age and description of a task's recorded failure, if any.
fn failure(sweep: &Sweep, output: &std::path::Path) -> Option<(Duration, String)> {
    let path = task::failure_path(sweep, output);
    let age = std::fs::metadata(&path).and_then(|m| m.modified()).ok()?.elapsed().unwrap_or_default();
    let text = std::fs::read_to_string(&path).ok()?;
    let Ok(note) = serde_json::from_str::<task::FailureNote>(&text) else {
        return Some((age, format!("failed (unreadable record {})", path.display())));
    };
    let job = note.slurm_job_id.map(|j| format!(", Slurm job {j}")).unwrap_or_default();
    Some((age, format!("failed {} s ago on {}{job}: {}", age.as_secs(), note.host, note.error)))
}

/// The human-readable report of `sweep status`.
pub fn render(st: &Status) -> String {
    let mut s = format!("sweep {}: {} tasks, {} complete", st.dir, st.tasks, st.complete);
    for (k, n) in &st.counts {
        if *k != "complete" && *n > 0 {
            s.push_str(&format!(", {n} {k}"));
        }
    }
    s.push('\n');
    for t in &st.per_task {
        if t.inspection.state != State::Complete && t.inspection.state != State::Missing {
            s.push_str(&format!(
                "  {:>6}  {:<9} {}  {}\n",
                t.index,
                t.inspection.state.as_str(),
                t.output,
                t.inspection.reason.as_deref().unwrap_or("")
            ));
        }
    }
    if !st.rerun.is_empty() {
        s.push_str(&format!("to run again (missing, failed, broken or stale): --array={}\n", st.array));
        s.push_str("resubmit on Slurm:\n");
        for c in &st.resubmit {
            s.push_str(&format!("  {c}\n"));
        }
        s.push_str(&format!("or locally: granlog sweep run {}\n", slurm::sh_quote(&st.dir)));
    }
    if !st.unstable.is_empty() {
        s.push_str(&format!(
            "unstable (same result when rerun; change the config, e.g. a longer contact_time_s): {}\n",
            slurm::array_list(&st.unstable)
        ));
    }
    if !st.running.is_empty() {
        s.push_str(&format!("running (or killed less than a few minutes ago): {}\n", slurm::array_list(&st.running)));
    }
    s
}
