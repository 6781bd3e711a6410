//! Helpers shared by the integration tests, in one module: each test file
//! declares `mod common;` and uses what it needs.
//!
//! - here: the granlog binary (`bin`, `granlog`) and in-memory runs of the
//!   library (`cfg`, `run_memory`, `decode`, `stats`);
//! - `reliability`: real runs of the binary read back from their logs (the
//!   kill, checkpoint, bad-input and fuzz tests);
//! - `sweeps`: sweep specs and directories (the tests/sweep_*.rs files);
//! - `synthetic`: synthetic logs with known answers (the tests/analysis_*.rs
//!   files).
#![allow(dead_code)]

pub mod reliability;
pub mod sweeps;
pub mod synthetic;

use granlog::config::{self, RunConfig};
use granlog::record::MemorySink;
use granlog::schema::v1;
use prost::Message;

pub fn cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    config::resolve(config::load(Some(preset), None, &sets).expect("load")).expect("resolve")
}

/// `v` serialised directly and through a `serde_json::Value` (whose map
/// sorts its keys) give the same text: its fields are declared in the sorted
/// order of their keys at every level, as `granlog::analysis::json` asks, so
/// its `--json` output has the key order the analyzers' files always had.
pub fn assert_sorted_keys<T: serde::Serialize>(v: &T) {
    let direct = serde_json::to_string_pretty(v).unwrap();
    let via_map = serde_json::to_string_pretty(&serde_json::to_value(v).unwrap()).unwrap();
    assert_eq!(direct, via_map);
}

/// Runs into memory and returns the sink.
pub fn run_memory(cfg: RunConfig) -> MemorySink {
    granlog::run::run_config(cfg, MemorySink::default()).expect("run").1
}

pub fn decode<M: Message + Default>(sink: &MemorySink, topic: &str) -> Vec<M> {
    sink.messages.iter().filter(|m| m.topic == topic).map(|m| M::decode(&m.data[..]).expect("decode")).collect()
}

pub fn stats(sink: &MemorySink) -> Vec<v1::Stats> {
    decode(sink, "/stats")
}

/// Message bytes with the one wall-clock field (/stats.steps_per_wall_s) zeroed.
pub fn physical_bytes(sink: &MemorySink) -> Vec<(String, u64, Vec<u8>)> {
    sink.messages
        .iter()
        .map(|m| {
            let data = if m.topic == "/stats" {
                let mut s = v1::Stats::decode(&m.data[..]).unwrap();
                s.steps_per_wall_s = 0.0;
                s.encode_to_vec()
            } else {
                m.data.clone()
            };
            (m.topic.clone(), m.log_time_ns, data)
        })
        .collect()
}


/// The granlog binary built for these tests (the only place that names it).
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_granlog")
}

/// Runs the granlog binary with `args` and waits for it.
pub fn granlog(args: &[&str]) -> std::process::Output {
    std::process::Command::new(bin()).args(args).output().expect("run granlog")
}

/// Instantaneous granular temperature (J) of an event-engine state, the
/// mean velocity removed.
pub fn event_temperature(sim: &granlog::event::EventSim) -> f64 {
    let p = &sim.state.particles;
    let n = p.len() as f64;
    let mean = [&p.vx, &p.vy, &p.vz].map(|v| v.iter().sum::<f64>() / n);
    let s: f64 = [&p.vx, &p.vy, &p.vz].iter().zip(mean).map(|(v, m)| v.iter().map(|x| (x - m) * (x - m)).sum::<f64>()).sum();
    sim.cfg.mass_kg * s / (3.0 * n)
}
