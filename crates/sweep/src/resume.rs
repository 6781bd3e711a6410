//! A sweep task that was stopped (a killed pool, a Slurm preemption, the
//! end of a session) continues from its last checkpoint instead of from
//! zero. The task left two files: `runs/.NAME.ckpt` and the temporary log
//! it was writing, which a kill leaves readable up to its last complete
//! chunk. The continuation is run into a segment of its own
//! ([`crate::checkpoint`]), and the two are joined into one log: every
//! message of the partial log up to the checkpoint's time, then every
//! message of the segment after it (the segment's preamble, written at
//! the checkpoint's time, is left out), one sequence count throughout, the
//! partial log's `run` metadata and config attachment, and the segment's
//! `run_end`. The messages are those of the uninterrupted run (but for
//! `/stats.steps_per_wall_s`, which measures the machine).

use crate::error::{Error, Result};
use crate::replay::LogReader;
use crate::replay::reader::LogRecord;
use crate::replay::recover::{attachment, log_writer};
use std::collections::HashMap;
use std::path::Path;

/// What [`join`] wrote.
#[derive(Debug, Clone, Copy)]
pub struct Joined {
    pub from_partial: u64,
    pub from_segment: u64,
}

/// The latest log time among the readable messages of `path` (0 if none).
pub fn last_log_time_ns(path: &Path) -> Result<u64> {
    let mut last = 0u64;
    LogReader::open(path)?.read_records(|r| {
        if let LogRecord::Message { header, .. } = r {
            last = last.max(header.log_time);
        }
        Ok(())
    })?;
    Ok(last)
}

/// Joins `partial` (messages with log time ≤ `t0_ns`) and `segment`
/// (messages after it) into `out`. Fails, writing nothing usable, when the
/// partial log does not reach `t0_ns` (its tail before the checkpoint was
/// lost), so that the task runs from the start instead.
///
/// `segment_must_finish`: the continuation that just ended must be a whole
/// log; an earlier continuation, itself stopped at a later checkpoint, is
/// read up to its last complete chunk (the next join takes what it needs).
pub fn join(partial: &Path, segment: &Path, t0_ns: u64, out: &Path, segment_must_finish: bool) -> Result<Joined> {
    let werr = |e: mcap::McapError| Error::Mcap { path: out.to_path_buf(), message: crate::error::with_causes(&e) };
    let file = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
    let mut w = log_writer(file, concat!("granlog ", env!("CARGO_PKG_VERSION"))).map_err(werr)?;
    let mut seq = 0u32;
    let mut n = Joined { from_partial: 0, from_segment: 0 };
    let mut topics: HashMap<String, u16> = HashMap::new();
    let mut schema_names: HashMap<String, u16> = HashMap::new();
    let mut last_ns = 0u64;
    let mut reader = LogReader::open(partial)?;
    reader.read_records(|r| {
        match r {
            LogRecord::Schema { id, name, encoding, data } if id != 0 => {
                w.add_schema_with_id(id, name, encoding, data).map_err(werr)?;
                schema_names.insert(name.to_string(), id);
            }
            LogRecord::Channel { id, schema_id, topic, message_encoding, metadata } => {
                w.add_channel_with_id(id, schema_id, topic, message_encoding, metadata).map_err(werr)?;
                topics.insert(topic.to_string(), id);
            }
            LogRecord::Message { header, data, .. } if header.log_time <= t0_ns => {
                seq = seq.wrapping_add(1);
                let h = mcap::records::MessageHeader { sequence: seq, ..*header };
                w.write_to_known_channel(&h, data).map_err(werr)?;
                n.from_partial += 1;
                last_ns = last_ns.max(header.log_time);
            }
            LogRecord::Message { header, .. } => last_ns = last_ns.max(header.log_time),
            LogRecord::Metadata { name, values } if name != "run_end" => {
                w.write_metadata(&mcap::records::Metadata { name: name.to_string(), metadata: values.clone() }).map_err(werr)?;
            }
            LogRecord::Attachment { name, media_type, log_time, create_time, data } => {
                w.attach(&attachment(name, media_type, log_time, create_time, data)).map_err(werr)?;
            }
            _ => {}
        }
        Ok(())
    })?;
    if last_ns < t0_ns {
        return Err(Error::BadLog {
            path: partial.to_path_buf(),
            message: format!("the partial log ends at {:.6} s, before the checkpoint at {:.6} s", last_ns as f64 * 1e-9, t0_ns as f64 * 1e-9),
        });
    }
    let mut seg_channels: HashMap<u16, u16> = HashMap::new();
    let mut seg_schemas: HashMap<u16, u16> = HashMap::new();
    let mut reader = LogReader::open(segment)?;
    let outcome = reader.read_records(|r| {
        match r {
            LogRecord::Schema { id, name, encoding, data } if id != 0 => {
                let mine = match schema_names.get(name) {
                    Some(&m) => m,
                    None => {
                        let m = w.add_schema(name, encoding, data).map_err(werr)?;
                        schema_names.insert(name.to_string(), m);
                        m
                    }
                };
                seg_schemas.insert(id, mine);
            }
            LogRecord::Channel { id, schema_id, topic, message_encoding, metadata } => {
                let mine = match topics.get(topic) {
                    Some(&m) => m,
                    None => {
                        let s = seg_schemas.get(&schema_id).copied().unwrap_or(0);
                        let m = w.add_channel(s, topic, message_encoding, metadata).map_err(werr)?;
                        topics.insert(topic.to_string(), m);
                        m
                    }
                };
                seg_channels.insert(id, mine);
            }
            LogRecord::Message { header, data, .. } if header.log_time > t0_ns => {
                let Some(&ch) = seg_channels.get(&header.channel_id) else {
                    return Err(Error::BadLog { path: segment.to_path_buf(), message: "a message before its channel".into() });
                };
                seq = seq.wrapping_add(1);
                let h = mcap::records::MessageHeader { channel_id: ch, sequence: seq, ..*header };
                w.write_to_known_channel(&h, data).map_err(werr)?;
                n.from_segment += 1;
            }
            LogRecord::Metadata { name: "run_end", values } => {
                w.write_metadata(&mcap::records::Metadata { name: "run_end".into(), metadata: values.clone() }).map_err(werr)?;
            }
            _ => {}
        }
        Ok(())
    })?;
    if segment_must_finish && !outcome.finished {
        return Err(Error::BadLog { path: segment.to_path_buf(), message: "the continuation's log is not finished".into() });
    }
    w.finish().map_err(werr)?;
    let file = w.into_inner().into_inner().map_err(|e| Error::io(out, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io(out, e))?;
    Ok(n)
}
