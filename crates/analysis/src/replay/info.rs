//! `granlog info`: topics, counts, time span and metadata of any MCAP file.

use super::reader::{LogReader, ReadOutcome};
use crate::error::Result;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, serde::Serialize)]
pub struct TopicInfo {
    pub topic: String,
    pub schema: String,
    pub messages: u64,
    pub first_time_s: f64,
    pub last_time_s: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct LogInfo {
    pub path: String,
    pub finished: bool,
    pub status: String,
    pub bytes: u64,
    pub messages: u64,
    pub start_time_s: Option<f64>,
    pub end_time_s: Option<f64>,
    pub topics: Vec<TopicInfo>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<String>,
    pub read: ReadOutcome,
}

/// Topics, counts, time span and metadata of a granlog log. A foreign MCAP,
/// a log of another format version or a corrupt log is an error; a
/// truncated log (killed run) is reported as unfinished.
pub fn info(path: &Path) -> Result<LogInfo> {
    info_from(LogReader::open(path)?)
}

/// [`info`] of an already opened reader (e.g. bytes in memory).
pub fn info_from(mut reader: LogReader) -> Result<LogInfo> {
    let path = reader.path().to_path_buf();
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let outcome = reader.read(|m| {
        let t = m.log_time_ns as f64 * 1e-9;
        let e = topics.entry(m.channel.topic.clone()).or_insert_with(|| TopicInfo {
            topic: m.channel.topic.clone(),
            schema: m.channel.schema_name.clone(),
            messages: 0,
            first_time_s: t,
            last_time_s: t,
        });
        e.messages += 1;
        e.first_time_s = e.first_time_s.min(t);
        e.last_time_s = e.last_time_s.max(t);
        Ok(())
    })?;
    reader.check_granlog(&outcome)?;
    let topics: Vec<TopicInfo> = topics.into_values().collect();
    let start = topics.iter().map(|t| t.first_time_s).reduce(f64::min);
    let end = topics.iter().map(|t| t.last_time_s).reduce(f64::max);
    let status = if !outcome.finished {
        "unfinished".to_string()
    } else {
        reader.metadata.get("run_end").and_then(|m| m.get("status")).cloned().unwrap_or_else(|| "finished".into())
    };
    Ok(LogInfo {
        path: path.display().to_string(),
        finished: outcome.finished,
        status,
        bytes: outcome.bytes_read,
        messages: outcome.messages,
        start_time_s: start,
        end_time_s: end,
        topics,
        metadata: reader.metadata.clone(),
        attachments: reader.attachments.iter().map(|a| a.0.clone()).collect(),
        read: outcome,
    })
}
