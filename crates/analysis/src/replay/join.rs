//! Joins a stopped run's partial log and its continuation into one log:
//! every message of the partial log up to the checkpoint's time, then every
//! message of the continuation's segment after it (the segment's preamble,
//! written at the checkpoint's time, is left out), one sequence count
//! throughout, the partial log's `run` metadata and config attachment, and
//! the segment's `run_end`. The messages are those of the uninterrupted run
//! (but for `/stats.steps_per_wall_s`, which measures the machine). It sits
//! beside [`super::recover`], the other tool that rewrites a log record by
//! record; granlog-sweep's resume calls it.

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
    LogReader::open(path)?.read_records(|r| -> Result<()> {
        if let LogRecord::Message { header, .. } = r {
            last = last.max(header.log_time);
        }
        Ok(())
    })?;
    Ok(last)
}

type Writer = mcap::Writer<std::io::BufWriter<std::fs::File>>;

/// The joined log being written: its writer, message count and sequence,
/// and the ids its schemas and channels got.
struct Join<'a> {
    out: &'a Path,
    w: Writer,
    seq: u32,
    n: Joined,
    topics: HashMap<String, u16>,
    schema_names: HashMap<String, u16>,
}

impl Join<'_> {
    fn werr(&self) -> impl Fn(mcap::McapError) -> Error + use<> {
        let path = self.out.to_path_buf();
        move |source| Error::Mcap { path: path.clone(), source }
    }

    /// The next sequence number: one count throughout the joined log.
    fn next_seq(&mut self) -> u32 {
        self.seq = self.seq.wrapping_add(1);
        self.seq
    }

    /// Copies the partial log's messages up to `t0_ns` with its schemas,
    /// channels, metadata but `run_end`, and attachments, under their ids;
    /// returns the latest log time it holds.
    fn copy_partial(&mut self, partial: &Path, t0_ns: u64) -> Result<u64> {
        let werr = self.werr();
        let mut last_ns = 0u64;
        let mut reader = LogReader::open(partial)?;
        while let Some(r) = reader.next_record()? {
            match r {
                LogRecord::Schema { id, name, encoding, data } if id != 0 => {
                    self.w.add_schema_with_id(id, name, encoding, data).map_err(&werr)?;
                    self.schema_names.insert(name.to_string(), id);
                }
                LogRecord::Channel { id, schema_id, topic, message_encoding, metadata } => {
                    self.w.add_channel_with_id(id, schema_id, topic, message_encoding, metadata).map_err(&werr)?;
                    self.topics.insert(topic.to_string(), id);
                }
                LogRecord::Message { header, data, .. } if header.log_time <= t0_ns => {
                    let h = mcap::records::MessageHeader { sequence: self.next_seq(), ..*header };
                    self.w.write_to_known_channel(&h, data).map_err(&werr)?;
                    self.n.from_partial += 1;
                    last_ns = last_ns.max(header.log_time);
                }
                LogRecord::Message { header, .. } => last_ns = last_ns.max(header.log_time),
                LogRecord::Metadata { name, values } if name != "run_end" => {
                    self.w.write_metadata(&mcap::records::Metadata { name: name.to_string(), metadata: values.clone() }).map_err(&werr)?;
                }
                LogRecord::Attachment { name, media_type, log_time, create_time, data } => {
                    self.w.attach(&attachment(name, media_type, log_time, create_time, data)).map_err(&werr)?;
                }
                _ => {}
            }
        }
        Ok(last_ns)
    }

    /// The joined log's id of a segment's schema (added if the partial log
    /// had none of its name).
    fn schema_id(&mut self, name: &str, encoding: &str, data: &[u8]) -> Result<u16> {
        if let Some(&m) = self.schema_names.get(name) {
            return Ok(m);
        }
        let m = self.w.add_schema(name, encoding, data).map_err(self.werr())?;
        self.schema_names.insert(name.to_string(), m);
        Ok(m)
    }

    /// The joined log's id of a segment's channel (added if new).
    fn channel_id(&mut self, schema: u16, topic: &str, encoding: &str, metadata: &std::collections::BTreeMap<String, String>) -> Result<u16> {
        if let Some(&m) = self.topics.get(topic) {
            return Ok(m);
        }
        let m = self.w.add_channel(schema, topic, encoding, metadata).map_err(self.werr())?;
        self.topics.insert(topic.to_string(), m);
        Ok(m)
    }

    /// Copies the segment's messages after `t0_ns` onto the joined log's
    /// channels, and its `run_end`; returns whether the segment is finished.
    fn copy_segment(&mut self, segment: &Path, t0_ns: u64) -> Result<bool> {
        let werr = self.werr();
        let mut seg_channels: HashMap<u16, u16> = HashMap::new();
        let mut seg_schemas: HashMap<u16, u16> = HashMap::new();
        let mut reader = LogReader::open(segment)?;
        while let Some(r) = reader.next_record()? {
            match r {
                LogRecord::Schema { id, name, encoding, data } if id != 0 => {
                    let mine = self.schema_id(name, encoding, data)?;
                    seg_schemas.insert(id, mine);
                }
                LogRecord::Channel { id, schema_id, topic, message_encoding, metadata } => {
                    let s = seg_schemas.get(&schema_id).copied().unwrap_or(0);
                    let mine = self.channel_id(s, topic, message_encoding, metadata)?;
                    seg_channels.insert(id, mine);
                }
                LogRecord::Message { header, data, .. } if header.log_time > t0_ns => {
                    let Some(&ch) = seg_channels.get(&header.channel_id) else {
                        return Err(Error::BadLog { path: segment.to_path_buf(), message: "a message before its channel".into() });
                    };
                    let h = mcap::records::MessageHeader { channel_id: ch, sequence: self.next_seq(), ..*header };
                    self.w.write_to_known_channel(&h, data).map_err(&werr)?;
                    self.n.from_segment += 1;
                }
                LogRecord::Metadata { name: "run_end", values } => {
                    self.w.write_metadata(&mcap::records::Metadata { name: "run_end".into(), metadata: values.clone() }).map_err(&werr)?;
                }
                _ => {}
            }
        }
        Ok(reader.outcome().finished)
    }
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
    let file = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
    let w = log_writer(file, concat!("granlog ", env!("CARGO_PKG_VERSION"))).map_err(|source| Error::Mcap { path: out.to_path_buf(), source })?;
    let mut j = Join { out, w, seq: 0, n: Joined { from_partial: 0, from_segment: 0 }, topics: HashMap::new(), schema_names: HashMap::new() };
    let last_ns = j.copy_partial(partial, t0_ns)?;
    if last_ns < t0_ns {
        return Err(Error::BadLog {
            path: partial.to_path_buf(),
            message: format!("the partial log ends at {:.6} s, before the checkpoint at {:.6} s", last_ns as f64 * 1e-9, t0_ns as f64 * 1e-9),
        });
    }
    let finished = j.copy_segment(segment, t0_ns)?;
    if segment_must_finish && !finished {
        return Err(Error::BadLog { path: segment.to_path_buf(), message: "the continuation's log is not finished".into() });
    }
    let werr = j.werr();
    j.w.finish().map_err(werr)?;
    let file = j.w.into_inner().into_inner().map_err(|e| Error::io(out, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io(out, e))?;
    Ok(j.n)
}
