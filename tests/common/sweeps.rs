//! Helpers shared by the tests/sweep_*.rs files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

// Re-exported so that `use common::<module>::*` brings the binary along.
#[allow(unused_imports)]
pub use super::{bin, granlog};

/// Writes a stand-in `granlog analyze` into DIR (for GRANLOG_ANALYZE_BIN):
/// `analyzer-flags` gives every analyzer but sizes the flags of `options`
/// (as granlog's own `analyzer-flags` does from clap); every call
/// is logged to $FAKE_LOG; maxwell fails when $FAKE_MAXWELL_FAILS is set;
/// --output and --plot files are written; with --json it prints `json`
/// (a shell word, so `$sub` expands to the subcommand).
pub fn fake_analyzers(dir: &Path, options: &str, json: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let flags: Vec<&str> = options.split_whitespace().filter(|w| w.starts_with("--")).collect();
    let subs = ["eos", "maxwell", "coexistence", "lever", "phases", "correlate", "work", "compare"];
    let table: serde_json::Map<String, serde_json::Value> = subs.iter().map(|s| (s.to_string(), serde_json::json!(flags))).collect();
    let table = serde_json::Value::Object(table).to_string();
    let script = format!(
        r#"#!/bin/bash
[ "$1" = analyzer-flags ] && {{ echo '{table}'; exit 0; }}
[ "$1" = analyze ] || exit 2
sub=$2; shift 2
echo "$sub $*" >> "$FAKE_LOG"
if [ "$sub" = maxwell ] && [ -n "$FAKE_MAXWELL_FAILS" ]; then echo "granlog: error: no van der Waals loop" >&2; exit 1; fi
prev=
for a in "$@"; do
  [ "$prev" = --output ] && echo "v,phi,P" > "$a"
  [ "$prev" = --plot ] && echo png > "$a"
  prev=$a
done
case " $* " in *" --json "*) echo {json};; esac
exit 0
"#
    );
    let path = dir.join("fake-granlog");
    std::fs::write(&path, script).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

/// Tiny small-cell runs: t_c = 1e-4 s, 2 drive periods (17 000 steps), 125
/// or 251 particles: ~0.1-0.3 s each.
pub const TINY_SETS: &str = r#"set = [
  "contact.contact_time_s=1e-4",
  "run.duration_s=0.034",
  "sampling.snapshot_interval_s=0.017",
]"#;

pub fn tiny_spec(dir: &Path, name: &str, axes: &str) -> PathBuf {
    let text = format!("name = \"{name}\"\npreset = \"small-cell\"\n{TINY_SETS}\nrole = \"eos\"\nskip_s = 0.0\n[axes]\n{axes}\n");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// A spec of runs long enough to be caught mid-run (t_c = 7e-5 s, 1.2 s:
/// ~860 000 steps of 125 particles at phi 0.01, about 0.8 s on a free Zen 5
/// core; at 0.3 s a fast host finished within the 200 ms a test waits
/// before its kill), with `axes`.
pub fn slow_spec(dir: &Path, name: &str, axes: &str) -> PathBuf {
    let text = format!(
        "preset = \"small-cell\"\nset = [\"contact.contact_time_s=7e-5\", \"run.duration_s=1.2\", \"sampling.flush_interval_s=0.05\"]\n[axes]\n{axes}\n"
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// The names of the temporary files (`.NAME.TAG.tmp`) in DIR/runs.
pub fn tmp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

pub fn granlog_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(bin());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("granlog runs")
}

pub fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[track_caller]
pub fn ok(o: Output) -> String {
    let (out, err) = text(&o);
    assert!(o.status.success(), "granlog failed ({:?}):\nstdout:\n{out}\nstderr:\n{err}", o.status.code());
    out
}

pub fn plan(spec: &Path, dir: &Path, extra: &[&str]) -> String {
    let mut args = vec!["sweep", "plan", spec.to_str().unwrap(), "--dir", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    ok(granlog(&args))
}

pub fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

/// Mean of p_pa over every /pressure window of a log, decoded here with the
/// prost types independently of granlog's sweep code.
pub fn mean_pressure(path: &Path) -> f64 {
    use prost::Message;
    let mut r = granlog::replay::LogReader::open(path).unwrap();
    let mut ps = Vec::new();
    let o = r
        .read(|m| {
            if m.channel.topic == "/pressure" {
                ps.push(granlog::schema::v1::Pressure::decode(m.data).unwrap().p_pa);
            }
            Ok(())
        })
        .unwrap();
    assert!(o.finished && !ps.is_empty());
    ps.iter().sum::<f64>() / ps.len() as f64
}

/// (topic, log time, data) of every message of a finished log, /stats with
/// its wall-clock rate zeroed: what a bit-identical rerun must reproduce.
pub fn log_messages(path: &Path) -> Vec<(String, u64, Vec<u8>)> {
    use prost::Message;
    let mut r = granlog::replay::LogReader::open(path).unwrap();
    let mut out = Vec::new();
    let o = r
        .read(|m| {
            let data = if m.channel.topic == "/stats" {
                let mut s = granlog::schema::v1::Stats::decode(m.data).unwrap();
                s.steps_per_wall_s = 0.0;
                s.encode_to_vec()
            } else {
                m.data.to_vec()
            };
            out.push((m.channel.topic.clone(), m.log_time_ns, data));
            Ok(())
        })
        .unwrap();
    assert!(o.finished, "{} is not finished", path.display());
    out
}
