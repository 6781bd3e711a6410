//! A host that is not granlog-sim, so that the crate's tests show it needs
//! nothing of the simulator: a config is a TOML table with
//! `particles.count`, `run.duration_s`, `run.dt_s`, `run.seed` and
//! optionally `run.threads`; the one preset is "toy".
#![allow(dead_code)]

use granlog_sweep::{BoxError, Resolved, TaskConfig};
use std::path::{Path, PathBuf};

pub const TOY: &str = "[particles]\ncount = 10\n[run]\nduration_s = 1.0\ndt_s = 0.01\nseed = 7\n[cell]\nsize_d = [20.0, 20.0, 16.4]\n";

pub struct Toy;

fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}")).ok().and_then(|mut t| t.remove("v")).unwrap_or_else(|| toml::Value::String(text.to_string()))
}

impl TaskConfig for Toy {
    fn base(&self, preset: Option<&str>, file: Option<&Path>, set: &[String]) -> Result<toml::Table, BoxError> {
        let text = match (preset, file) {
            (Some("toy"), None) => TOY.to_string(),
            (Some(p), None) => return Err(format!("no preset '{p}'").into()),
            (None, Some(f)) => std::fs::read_to_string(f)?,
            _ => unreachable!("the spec checks that one is given"),
        };
        self.apply(toml::from_str(&text)?, set)
    }

    fn apply(&self, mut base: toml::Table, set: &[String]) -> Result<toml::Table, BoxError> {
        for s in set {
            let (key, value) = s.split_once('=').ok_or_else(|| format!("'{s}' is not KEY=VALUE"))?;
            let parts: Vec<&str> = key.trim().split('.').collect();
            let mut t = &mut base;
            for p in &parts[..parts.len() - 1] {
                t = t.entry(p.to_string()).or_insert_with(|| toml::Table::new().into()).as_table_mut().ok_or("not a section")?;
            }
            t.insert(parts[parts.len() - 1].to_string(), parse_value(value.trim()));
        }
        Ok(base)
    }

    fn resolve(&self, t: &toml::Table) -> Result<Resolved, BoxError> {
        let get = |s: &str, k: &str| t.get(s).and_then(|v| v.get(k)).cloned();
        let count = get("particles", "count").and_then(|v| v.as_integer()).ok_or("particles.count: missing")?;
        if count <= 0 {
            return Err(format!("particles.count: {count} must be > 0").into());
        }
        let num = |v: Option<toml::Value>| v.and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        let duration = num(get("run", "duration_s")).ok_or("run.duration_s: missing")?;
        let dt = num(get("run", "dt_s")).ok_or("run.dt_s: missing")?;
        let threads = get("run", "threads").and_then(|v| v.as_integer()).unwrap_or(1) as usize;
        Ok(Resolved { n_particles: count as u64, steps: (duration / dt).round() as u64, threads })
    }
}

/// Writes `text` as `dir/NAME.toml`.
pub fn spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

pub fn opts(max_array_size: usize) -> granlog_sweep::PlanOptions {
    granlog_sweep::PlanOptions { max_array_size, force: false, extend: false, granlog: PathBuf::from("/opt/granlog/bin/granlog") }
}

/// A finished MCAP log as a granlog run ends one: messages on `/x` at
/// `times_ns` (payload: the time's bytes), a `run` record, a `run_end` of
/// `status` (None: no run_end) and the config attachment. `finish`: false
/// leaves it as a killed run does (no footer).
pub fn write_log(path: &Path, config: &toml::Table, status: Option<&str>, times_ns: &[u64], finish: bool) {
    use std::collections::BTreeMap;
    let file = std::fs::File::create(path).unwrap();
    let mut w = granlog_analysis::replay::recover::log_writer(file, "toy").unwrap();
    let run: BTreeMap<String, String> = [("format_version".to_string(), "1".to_string())].into();
    w.write_metadata(&mcap::records::Metadata { name: granlog_schema::RUN_METADATA.into(), metadata: run }).unwrap();
    let text = toml::to_string(config).unwrap();
    let a = granlog_analysis::replay::recover::attachment(granlog_schema::CONFIG_ATTACHMENT, "application/toml", 0, 0, text.as_bytes());
    w.attach(&a).unwrap();
    let ch = w.add_channel(0, "/x", "raw", &BTreeMap::new()).unwrap();
    for (k, &t) in times_ns.iter().enumerate() {
        let h = mcap::records::MessageHeader { channel_id: ch, sequence: k as u32 + 1, log_time: t, publish_time: t };
        w.write_to_known_channel(&h, &t.to_le_bytes()).unwrap();
    }
    if let Some(s) = status {
        let end: BTreeMap<String, String> = [("status".to_string(), s.to_string())].into();
        w.write_metadata(&mcap::records::Metadata { name: "run_end".into(), metadata: end }).unwrap();
    }
    if finish {
        w.finish().unwrap();
    } else {
        // Flushed chunks but no summary or footer: what a SIGKILL leaves.
        w.flush().unwrap();
        std::mem::forget(w);
    }
}

/// Every message of a log: (topic, sequence, log time, payload).
pub fn messages(path: &Path) -> Vec<(String, u32, u64, Vec<u8>)> {
    use granlog_analysis::replay::{LogReader, LogRecord};
    let mut out = Vec::new();
    let mut r = LogReader::open(path).unwrap();
    while let Some(rec) = r.next_record().unwrap() {
        if let LogRecord::Message { channel, header, data } = rec {
            out.push((channel.topic.clone(), header.sequence, header.log_time, data.to_vec()));
        }
    }
    out
}
