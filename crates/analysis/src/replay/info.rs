//! `granlog info`: topics, counts, time span and metadata of any MCAP file.

use super::reader::{LogReader, ReadOutcome};
use crate::error::Result;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct TopicInfo {
    pub topic: String,
    pub schema: String,
    pub messages: u64,
    pub first_time_s: f64,
    pub last_time_s: f64,
    /// Message payload bytes before compression.
    pub payload_bytes: u64,
    /// Messages per second of log time (None with fewer than two).
    pub rate_hz: Option<f64>,
}

/// How a finished log is stored (from its summary section).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Storage {
    /// Chunk compression formats ("zstd"; "" means uncompressed).
    pub compression: Vec<String>,
    pub chunks: u64,
    pub chunk_bytes_compressed: u64,
    pub chunk_bytes_uncompressed: u64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct AttachmentInfo {
    pub name: String,
    pub media_type: String,
    pub bytes: u64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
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
    pub attachment_sizes: Vec<AttachmentInfo>,
    /// None for an unfinished log (no summary) or one read from memory.
    pub storage: Option<Storage>,
    pub read: ReadOutcome,
}

/// Topics, counts, time span and metadata of a granlog log. A foreign MCAP,
/// a log of another format version or a corrupt log is an error; a
/// truncated log (killed run) is reported as unfinished.
pub fn info(path: &Path) -> Result<LogInfo> {
    let mut i = info_from(LogReader::open(path)?)?;
    if i.finished {
        i.storage = storage(path);
    }
    Ok(i)
}

/// Chunk counts, sizes and compression from the summary section; None when
/// the file has no readable summary.
pub fn storage(path: &Path) -> Option<Storage> {
    use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};
    use std::io::{Read, Seek};
    let mut f = std::fs::File::open(path).ok()?;
    let mut r = SummaryReader::new();
    while let Some(ev) = r.next_event() {
        match ev.ok()? {
            SummaryReadEvent::ReadRequest(n) => {
                let k = f.read(r.insert(n)).ok()?;
                r.notify_read(k);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = f.seek(to).ok()?;
                r.notify_seeked(pos);
            }
        }
    }
    let s = r.finish()?;
    let mut compression: Vec<String> = s.chunk_indexes.iter().map(|c| c.compression.clone()).collect();
    compression.sort();
    compression.dedup();
    Some(Storage {
        compression,
        chunks: s.chunk_indexes.len() as u64,
        chunk_bytes_compressed: s.chunk_indexes.iter().map(|c| c.compressed_size).sum(),
        chunk_bytes_uncompressed: s.chunk_indexes.iter().map(|c| c.uncompressed_size).sum(),
    })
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
            payload_bytes: 0,
            rate_hz: None,
        });
        e.messages += 1;
        e.payload_bytes += m.data.len() as u64;
        e.first_time_s = e.first_time_s.min(t);
        e.last_time_s = e.last_time_s.max(t);
        Ok(())
    })?;
    reader.check_granlog(&outcome)?;
    let mut topics: Vec<TopicInfo> = topics.into_values().collect();
    for t in &mut topics {
        let span = t.last_time_s - t.first_time_s;
        if t.messages > 1 && span > 0.0 {
            t.rate_hz = Some((t.messages - 1) as f64 / span);
        }
    }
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
        attachment_sizes: reader
            .attachments
            .iter()
            .map(|a| AttachmentInfo { name: a.0.clone(), media_type: a.1.clone(), bytes: a.2.len() as u64 })
            .collect(),
        storage: None,
        read: outcome,
    })
}
