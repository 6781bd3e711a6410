//! `sweep run`'s pool reads how each task process ended from its JSON
//! result, its exit status and its stderr. Here the task processes are
//! small shell scripts standing in for `granlog sweep task`, so that every
//! way of ending (a panic, an error before any result, garbage on stdout, a
//! signal, warnings) can be produced on purpose.
#![cfg(unix)]

mod common;
use common::Toy;
use granlog_sweep::{Sweep, pool};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

fn fake_task(root: &Path, name: &str, body: &str) -> PathBuf {
    let p = root.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn run_with(root: &Path, exe: PathBuf) -> pool::PoolReport {
    let spec = common::spec(root, "f", "preset = \"toy\"\n[axes]\ncount = [10]\n");
    let dir = root.join("s");
    if !dir.exists() {
        granlog_sweep::plan(&Toy, &spec, &dir, &common::opts(1000)).unwrap();
    }
    let sweep = Sweep::open(&dir).unwrap();
    pool::run_pool(&sweep, &Toy, &pool::PoolOptions { jobs: 1, quiet: true, force: true, granlog: exe, skip: Vec::new() }, &|_| {})
}

fn failure(r: &pool::PoolReport) -> &str {
    assert!(r.ran.is_empty(), "{r:?}");
    assert_eq!(r.failed.len(), 1, "{r:?}");
    &r.failed[0].1
}

/// The pool's report on a one-task sweep whose task process runs `body`.
fn report_of(body: &str) -> pool::PoolReport {
    let tmp = tempfile::tempdir().unwrap();
    let exe = fake_task(tmp.path(), "task", body);
    run_with(tmp.path(), exe)
}

fn failure_of(body: &str) -> String {
    failure(&report_of(body)).to_string()
}

#[test]
fn a_panic_is_named_with_its_message_and_without_its_backtrace() {
    let e = failure_of(r#"echo "thread 'main' panicked at src/step/mod.rs:1:2:" >&2
echo "index out of bounds" >&2
echo "stack backtrace:" >&2
echo "   0: rust_begin_unwind" >&2
echo "note: run with \`RUST_BACKTRACE=full\` for a verbose backtrace." >&2
exit 101"#);
    assert_eq!(e, "the task process panicked: thread 'main' panicked at src/step/mod.rs:1:2: | index out of bounds");
}

#[test]
fn an_error_before_any_result_keeps_its_message() {
    let e = failure_of(r#"echo "granlog: error: invalid config file /x/manifest.json: EOF while parsing" >&2; exit 2"#);
    assert_eq!(e, "the task process exited with code 2 and no result: invalid config file /x/manifest.json: EOF while parsing");
}

#[test]
fn a_byte_that_is_not_utf8_on_stderr_costs_only_itself() {
    let e = failure_of(r#"printf 'granlog: error: bad \377 byte\n' >&2; exit 1"#);
    assert_eq!(e, "the task process exited with code 1 and no result: bad \u{fffd} byte");
}

#[test]
fn a_signal_is_named() {
    let e = failure_of("kill -SEGV $$");
    assert_eq!(e, "the task process was killed by signal 11 (SIGSEGV)");
}

#[test]
fn garbage_on_stdout_is_skipped_and_warnings_are_kept() {
    let r = report_of(r#"echo "not json"
printf '\377\376 not utf-8\n'
echo '{"progress_steps": 5, "total_steps": 10, "sim_time_s": 0.1}'
echo "granlog: warning: the cell is nearly full" >&2
echo '{"index": 0, "outcome": "ran", "error": null}'"#);
    assert_eq!(r.ran, [0], "{r:?}");
    assert!(r.failed.is_empty(), "{r:?}");
    assert_eq!(r.warnings, [(0, "warning: the cell is nearly full".to_string())]);
}

#[test]
fn a_reported_failure_uses_the_result_and_keeps_only_earlier_lines_as_warnings() {
    let r = report_of(r#"echo "granlog: warning: first" >&2
echo "granlog: error: two-line" >&2
echo "message" >&2
echo '{"index": 0, "outcome": "unstable", "error": "numerical instability at t = 1e-3 s"}'
exit 3"#);
    assert_eq!(failure(&r), "unstable: numerical instability at t = 1e-3 s");
    assert_eq!(r.warnings, [(0, "warning: first".to_string())]);
}

#[test]
fn a_missing_program_is_a_failure_not_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let e = failure(&run_with(tmp.path(), tmp.path().join("no-such-granlog"))).to_string();
    assert!(e.starts_with("could not start "), "{e}");
}
