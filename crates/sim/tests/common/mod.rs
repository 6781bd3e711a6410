//! Helpers shared by granlog-sim's integration tests: in-memory runs of the
//! library (`cfg`, `run_memory`, `decode`, `stats`, `physical_bytes`) and
//! the event engine's temperature. The root harness (tests/common/mod.rs)
//! includes this file too, so each helper is written once.
#![allow(dead_code)]

use granlog_schema::v1;
use granlog_sim::config::{self, RunConfig};
use granlog_sim::record::MemorySink;
use prost::Message;

pub fn cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    config::resolve(config::load(Some(preset), None, &sets).expect("load")).expect("resolve")
}

/// Runs into memory and returns the sink.
pub fn run_memory(cfg: RunConfig) -> MemorySink {
    granlog_sim::run::run_config(cfg, MemorySink::default()).expect("run").1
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

/// Instantaneous granular temperature (J) of an event-engine state, the
/// mean velocity removed.
pub fn event_temperature(sim: &granlog_sim::event::EventSim) -> f64 {
    let p = &sim.state.particles;
    let n = p.len() as f64;
    let mean = [&p.vx, &p.vy, &p.vz].map(|v| v.iter().sum::<f64>() / n);
    let s: f64 = [&p.vx, &p.vy, &p.vz].iter().zip(mean).map(|(v, m)| v.iter().map(|x| (x - m) * (x - m)).sum::<f64>()).sum();
    sim.cfg.mass_kg * s / (3.0 * n)
}
