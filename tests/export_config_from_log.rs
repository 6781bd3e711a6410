//! `granlog export` and a run's config reused from its log: the tables hold
//! the log's values, the output is checked before any work, and
//! `run --config RUN.mcap` repeats the run message for message.

mod common;
use common::bin;
use granlog::replay::typed::{Log, Message, Topic};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RUN: &[&str] = &["run", "--preset", "small-cell", "--duration", "0.1", "--quiet", "--set", "contact.contact_time_s=1e-4"];

fn granlog(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("run granlog")
}

fn make_log(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    let o = Command::new(bin()).args(RUN).arg("--output").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every granlog message of a log (topic, log time, decoded message).
fn messages(path: &Path) -> Vec<(u64, Message)> {
    let mut log = Log::open(path).unwrap().topics(&Topic::ALL);
    let mut v = Vec::new();
    while let Some(m) = log.next_message().unwrap() {
        // /stats carries the machine's speed, which differs between runs.
        let msg = match m.message {
            Message::Stats(mut st) => {
                st.steps_per_wall_s = 0.0;
                Message::Stats(st)
            }
            other => other,
        };
        v.push((m.log_time_ns, msg));
    }
    v
}

#[test]
fn a_run_from_its_log_repeats_it() {
    let dir = tempfile::tempdir().unwrap();
    let a = make_log(dir.path(), "a.mcap");
    let shown = granlog(&["config", "--from-log", s(&a)]);
    assert!(shown.status.success());
    let text = String::from_utf8(shown.stdout).unwrap();
    assert_eq!(text, granlog::replay::embedded::embedded_config(&a).unwrap());
    assert!(text.contains("contact_time_s = 0.0001"), "{text}");
    let b = dir.path().join("b.mcap");
    let o = granlog(&["run", "--config", s(&a), "--quiet", "--output", s(&b)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ma, mb) = (messages(&a), messages(&b));
    assert!(ma.len() > 10);
    assert!(ma == mb, "run --config LOG did not repeat the run");
    // A CSV where a log belongs is named as such.
    let csv = dir.path().join("x.csv");
    std::fs::write(&csv, "v,P\n1,2\n").unwrap();
    let o = granlog(&["config", "--from-log", s(&csv)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an MCAP log"));
}

#[test]
fn export_tables_hold_the_logs_values_and_outputs_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let a = make_log(dir.path(), "a.mcap");
    let o = granlog(&["export", s(&a), "--format", "csv"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("a.pressure.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "p_pa").unwrap();
    let got: Vec<f64> = lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect();
    let want: Vec<f64> = Log::open(&a).unwrap().stream::<granlog::schema::v1::Pressure>().map(|m| m.unwrap().1.p_pa).collect();
    assert!(!want.is_empty());
    assert_eq!(got, want, "CSV p_pa must read back to the log's values exactly");

    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--format".into(), "csv".into()], "already exists"),
        (vec!["--format".into(), "csv".into(), "-o".into(), s(&dir.path().join("t.parquet")).into()], "extension of parquet"),
        (vec!["--format".into(), "parquet".into(), "-o".into(), s(&dir.path().join("no/t.parquet")).into()], "does not exist"),
        (vec!["--format".into(), "extxyz".into(), "-o".into(), s(dir.path()).into()], "is a directory"),
        (vec!["--format".into(), "csv".into(), "--topic".into(), "/nope".into(), "-o".into(), s(&dir.path().join("n.csv")).into()], "not a table topic"),
    ];
    for (args, msg) in cases {
        let mut all = vec!["export".to_string(), s(&a).to_string()];
        all.extend(args.clone());
        let o = Command::new(bin()).args(&all).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
    }
    // A CSV given as the log: exit 1, named, and nothing written.
    let o = granlog(&["export", s(&dir.path().join("a.pressure.csv")), "--format", "extxyz", "-o", s(&dir.path().join("p.xyz"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an MCAP file"));
    assert!(!dir.path().join("p.xyz").exists());
    let names: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "a temporary file was left: {names:?}");
}
