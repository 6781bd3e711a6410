//! Helpers shared by the integration tests.
#![allow(dead_code)]

use granlog::config::{self, RunConfig};
use granlog::record::MemorySink;
use granlog::schema::v1;
use prost::Message;

pub fn cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    config::resolve(config::load(Some(preset), None, &sets).expect("load")).expect("resolve")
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

pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_granlog")
}
