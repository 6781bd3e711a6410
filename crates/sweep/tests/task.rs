//! A task's books with a runner that is not granlog-sim: a complete output
//! is not run again, a failure is noted for `sweep status` (an unstable run
//! is not), and a log of another config is stale.

mod common;
use common::{Toy, opts, spec, write_log};
use granlog_sweep::check::State;
use granlog_sweep::task::{self, Outcome};
use granlog_sweep::{Error, Sweep, TaskJob, TaskRunner, status};

#[derive(Debug, thiserror::Error)]
enum ToyError {
    #[error("disk full")]
    Full,
    #[error("numerical instability")]
    Unstable,
}

/// Writes the task's log into its temporary file and renames it, as a
/// runner must; or fails as told. Counts its runs.
#[derive(Default)]
struct ToyRunner {
    runs: usize,
    fail: Option<fn() -> ToyError>,
}

impl TaskRunner for ToyRunner {
    type Summary = usize;
    type Error = ToyError;
    fn run(&mut self, job: &TaskJob<'_>, progress: granlog_sweep::Progress<'_>) -> Result<usize, ToyError> {
        self.runs += 1;
        if let Some(f) = self.fail {
            return Err(f());
        }
        progress(1, 1, 0.1);
        let tmp = task::tmp_path(job.output);
        write_log(&tmp, job.config, Some("complete"), &[1, 2, 3], true);
        std::fs::rename(&tmp, job.output).unwrap();
        Ok(self.runs)
    }
    fn is_unstable(&self, e: &ToyError) -> bool {
        matches!(e, ToyError::Unstable)
    }
}

fn sweep(root: &std::path::Path) -> Sweep {
    let s = spec(root, "t", "preset = \"toy\"\n[axes]\ncount = [10, 20]\n");
    granlog_sweep::plan(&Toy, &s, &root.join("sw"), &opts(1000)).unwrap();
    Sweep::open(&root.join("sw")).unwrap()
}

fn state(sw: &Sweep, index: usize) -> (State, Option<String>) {
    let st = status::status(sw, &Toy, None, false);
    let t = &st.per_task[index].inspection;
    (t.state, t.reason.clone())
}

#[test]
fn a_complete_output_is_not_run_again_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let sw = sweep(tmp.path());
    let mut r = ToyRunner::default();
    let mut seen = Vec::new();
    let out = task::run_task(&sw, &Toy, &mut r, 1, false, &mut |d, n, t| seen.push((d, n, t))).unwrap();
    assert!(matches!(out, Outcome::Ran(s) if *s == 1));
    assert_eq!(seen, [(1, 1, 0.1)]);
    assert_eq!(state(&sw, 1).0, State::Complete);
    assert_eq!(state(&sw, 0).0, State::Missing);
    assert!(matches!(task::run_task(&sw, &Toy, &mut r, 1, false, &mut |_, _, _| {}).unwrap(), Outcome::AlreadyComplete));
    assert_eq!(r.runs, 1);
    assert!(matches!(task::run_task(&sw, &Toy, &mut r, 1, true, &mut |_, _, _| {}).unwrap(), Outcome::Ran(_)));
    assert_eq!(r.runs, 2);
}

#[test]
fn a_failure_is_noted_for_status_and_cleared_by_the_next_attempt() {
    let tmp = tempfile::tempdir().unwrap();
    let sw = sweep(tmp.path());
    let mut r = ToyRunner { fail: Some(|| ToyError::Full), ..ToyRunner::default() };
    let e = task::run_task(&sw, &Toy, &mut r, 0, false, &mut |_, _, _| {}).unwrap_err();
    // The runner's error is kept as it is, not as a string of it.
    let Error::Run(inner) = &e else { panic!("{e:?}") };
    assert!(matches!(inner.downcast_ref::<ToyError>(), Some(ToyError::Full)));
    let (st, reason) = state(&sw, 0);
    assert_eq!(st, State::Failed);
    assert!(reason.as_deref().is_some_and(|r| r.ends_with(": disk full")), "{reason:?}");
    r.fail = None;
    task::run_task(&sw, &Toy, &mut r, 0, false, &mut |_, _, _| {}).unwrap();
    assert_eq!(state(&sw, 0).0, State::Complete);
    assert!(!sw.dir.join("logs").join(".00000-main.mcap.failed").exists());
}

#[test]
fn an_unstable_run_is_not_noted_as_a_failure() {
    let tmp = tempfile::tempdir().unwrap();
    let sw = sweep(tmp.path());
    let mut r = ToyRunner { fail: Some(|| ToyError::Unstable), ..ToyRunner::default() };
    assert!(task::run_task(&sw, &Toy, &mut r, 0, false, &mut |_, _, _| {}).is_err());
    assert_eq!(state(&sw, 0).0, State::Missing);
}

#[test]
fn outputs_of_another_config_or_unfinished_or_unstable_are_told_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let sw = sweep(tmp.path());
    let table = |i: usize| sw.task_table(&Toy, &sw.manifest.tasks[i]).unwrap();
    // Task 1's log where task 0's belongs: another config.
    write_log(&sw.output_path(&sw.manifest.tasks[0]), &table(1), Some("complete"), &[1], true);
    let (st, reason) = state(&sw, 0);
    assert_eq!(st, State::Stale);
    assert_eq!(reason.as_deref(), Some("particles.count is 20 in the log, 10 in the manifest"));
    write_log(&sw.output_path(&sw.manifest.tasks[1]), &table(1), Some("unstable"), &[1], true);
    assert_eq!(state(&sw, 1).0, State::Unstable);
    write_log(&sw.output_path(&sw.manifest.tasks[1]), &table(1), None, &[1], false);
    let (st, reason) = state(&sw, 1);
    assert_eq!(st, State::Broken);
    assert!(reason.is_some_and(|r| r.starts_with("unfinished log")));
    // The array of what a rerun can fix: the stale and the broken task.
    assert_eq!(status::status(&sw, &Toy, None, false).array, "0-1");
}
