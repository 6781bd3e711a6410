//! Helpers of the reliability tests: run the real binary, read logs back.
#![allow(dead_code)]

use granlog::replay::{LogReader, ReadOutcome};
use granlog::schema::v1;
use prost::Message;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Output;

// Re-exported so that `use common::<module>::*` brings the binary along.
#[allow(unused_imports)]
pub use super::{bin, granlog};

/// A small, fast driven run: 501 particles, soft contacts (dt = 2 µs).
pub const SMALL: &[&str] = &[
    "--preset",
    "small-cell",
    "--set",
    "contact.contact_time_s=1e-4",
    "--set",
    "particles.volume_fraction=0.04",
    "--quiet",
];

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[derive(Debug, Clone, PartialEq)]
pub struct Msg {
    pub topic: String,
    pub log_time_ns: u64,
    pub data: Vec<u8>,
}

pub struct Log {
    pub messages: Vec<Msg>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<(String, String, Vec<u8>)>,
    pub outcome: ReadOutcome,
}

pub fn read_log(path: &Path) -> Log {
    let mut r = LogReader::open(path).expect("open log");
    let mut messages = Vec::new();
    let outcome = r
        .read(|m| {
            messages.push(Msg { topic: m.channel.topic.clone(), log_time_ns: m.log_time_ns, data: m.data.to_vec() });
            Ok(())
        })
        .expect("read log");
    Log { messages, metadata: r.metadata.clone(), attachments: r.attachments.clone(), outcome }
}

/// The message with the machine-dependent field (/stats.steps_per_wall_s) zeroed.
pub fn canonical(m: &Msg) -> Msg {
    if m.topic != "/stats" {
        return m.clone();
    }
    let mut s = v1::Stats::decode(&m.data[..]).expect("decode /stats");
    s.steps_per_wall_s = 0.0;
    Msg { data: s.encode_to_vec(), ..m.clone() }
}

pub fn stats(log: &Log) -> Vec<v1::Stats> {
    log.messages.iter().filter(|m| m.topic == "/stats").map(|m| v1::Stats::decode(&m.data[..]).unwrap()).collect()
}
