//! Streaming reader for any MCAP file: bounded memory whatever the file's
//! size, records yielded as they are decompressed. A file cut short (a killed
//! run) is read up to its last complete chunk and reported as unfinished.
//!
//! Hostile input: every length in the file is untrusted. The reader asks the
//! source for at most [`READ_BLOCK`] bytes at a time (a huge claimed record
//! length does not allocate until the bytes are really there), and records
//! and decompressed chunks are capped by [`record_limit`], which scales with
//! the file's size: a zstd chunk claiming a 1 GiB uncompressed size inside a
//! 1 kB file is refused instead of allocated.

use crate::error::{Error, Result};
use mcap::McapError;
use mcap::records::{MessageHeader, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{BTreeMap, HashMap};
use std::io::Read as Read_;
use std::path::{Path, PathBuf};

/// Largest record the reader ever accepts, whatever the file's size.
pub const MAX_RECORD_BYTES: usize = 1 << 30;
/// Records and uncompressed chunks up to this size are accepted in any file.
pub const MIN_RECORD_LIMIT: usize = 32 << 20;
/// Largest uncompressed/compressed ratio assumed for a chunk above
/// [`MIN_RECORD_LIMIT`]. granlog's chunks compress by 1.1–10×.
pub const MAX_EXPANSION: usize = 256;
/// Bytes requested from the source per read.
pub const READ_BLOCK: usize = 1 << 20;

/// Record-length limit for a file of `file_len` bytes.
pub fn record_limit(file_len: u64) -> usize {
    let scaled = usize::try_from(file_len).unwrap_or(usize::MAX).saturating_mul(MAX_EXPANSION);
    scaled.clamp(MIN_RECORD_LIMIT, MAX_RECORD_BYTES)
}

/// Key of the `run` metadata holding the log time of simulated t = 0, ns
/// since 1970 (absent: 0).
pub const START_TIME_NS: &str = "start_time_ns";

#[derive(Debug, Clone)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema_name: String,
    pub message_encoding: String,
}

/// A message as read: its channel and raw bytes.
pub struct RawMessage<'a> {
    pub channel: &'a ChannelInfo,
    pub log_time_ns: u64,
    pub data: &'a [u8],
}

/// How a read ended short of the footer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Damage {
    /// Read to the footer: nothing wrong.
    #[default]
    None,
    /// The file ends early (a killed or still running writer): everything
    /// before the last incomplete chunk is intact.
    Truncated,
    /// Bytes that are present are wrong (bad CRC, malformed record): the
    /// file was damaged after it was written, or is not what it claims.
    Corrupt,
}

/// How far a read got.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ReadOutcome {
    /// The footer was reached: the file was finished by its writer.
    pub finished: bool,
    /// Why reading stopped early, for an unfinished or damaged file.
    pub stopped_by: Option<String>,
    /// Whether an early stop was a truncation or corruption.
    pub damage: Damage,
    /// Reading stopped on damage (bad CRC, malformed record), not merely on
    /// the end of a file that was cut short (`damage == Damage::Corrupt`).
    #[serde(default)]
    pub damaged: bool,
    pub bytes_read: u64,
    pub messages: u64,
}

/// A record as handed out by [`LogReader::next_record`]. Messages come with
/// their channel resolved.
pub enum LogRecord<'a> {
    Schema { id: u16, name: &'a str, encoding: &'a str, data: &'a [u8] },
    Channel { id: u16, schema_id: u16, topic: &'a str, message_encoding: &'a str, metadata: &'a BTreeMap<String, String> },
    Message { channel: &'a ChannelInfo, header: &'a MessageHeader, data: &'a [u8] },
    Metadata { name: &'a str, values: &'a BTreeMap<String, String> },
    Attachment { name: &'a str, media_type: &'a str, log_time: u64, create_time: u64, data: &'a [u8] },
}

/// What [`LogReader::advance`] stored.
enum Read {
    Schema(u16),
    Channel(u16),
    Message,
    Metadata(String),
    Attachment(usize),
}

pub struct LogReader {
    path: PathBuf,
    source: Box<dyn Read_ + Send>,
    file_len: u64,
    reader: LinearReader,
    pub channels: HashMap<u16, ChannelInfo>,
    /// (name, encoding, data) of each schema id.
    pub schemas: HashMap<u16, (String, String, Vec<u8>)>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// (name, media type, data) of each attachment.
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// (log_time, create_time) of each attachment.
    pub attachment_times: Vec<(u64, u64)>,
    /// (schema id, metadata) of each channel.
    channel_extra: HashMap<u16, (u16, BTreeMap<String, String>)>,
    outcome: ReadOutcome,
    saw_header: bool,
    first_error: Option<McapError>,
    done: bool,
    // The current message, copied out of the decompressed chunk so that it
    // can be lent to the caller while the reader keeps its own buffers.
    msg_header: MessageHeader,
    msg_data: Vec<u8>,
    /// The run's `start_time_ns` (its log time of simulated t = 0), once
    /// its `run` metadata has been read; `next_message` subtracts it.
    time_origin_ns: u64,
}

use mcap::records::op;

/// The record kinds the reader parses.
const WANTED: [u8; 7] = [op::HEADER, op::FOOTER, op::SCHEMA, op::CHANNEL, op::MESSAGE, op::ATTACHMENT, op::METADATA];

/// Walks the length-prefixed fields of a record before mcap parses it.
/// mcap's string parser reserves a string's claimed length (up to 4 GiB)
/// before reading it, and its attachment parser slices `body.len() - 4`
/// without checking; both are refused here when a length exceeds the bytes
/// the record really has.
fn precheck(opcode: u8, body: &[u8]) -> std::result::Result<(), String> {
    struct Walk<'a> {
        b: &'a [u8],
        at: usize,
    }
    impl Walk<'_> {
        fn left(&self) -> usize {
            self.b.len() - self.at
        }
        fn skip(&mut self, n: u64, what: &str) -> std::result::Result<(), String> {
            if n > self.left() as u64 {
                return Err(format!("{what} of {n} bytes, but only {} bytes remain in the record", self.left()));
            }
            self.at += n as usize;
            Ok(())
        }
        fn u32(&mut self) -> std::result::Result<u32, String> {
            let at = self.at;
            self.skip(4, "length field")?;
            Ok(u32::from_le_bytes(self.b[at..at + 4].try_into().expect("4 bytes")))
        }
        fn u64(&mut self) -> std::result::Result<u64, String> {
            let at = self.at;
            self.skip(8, "length field")?;
            Ok(u64::from_le_bytes(self.b[at..at + 8].try_into().expect("8 bytes")))
        }
        fn string(&mut self) -> std::result::Result<(), String> {
            let n = self.u32()?;
            self.skip(n as u64, "string")
        }
        fn string_map(&mut self) -> std::result::Result<(), String> {
            let n = self.u32()? as u64;
            if n > self.left() as u64 {
                return Err(format!("map of {n} bytes, but only {} bytes remain in the record", self.left()));
            }
            let end = self.at + n as usize;
            while self.at < end {
                self.string()?;
                self.string()?;
            }
            Ok(())
        }
    }
    let mut w = Walk { b: body, at: 0 };
    match opcode {
        op::HEADER => {
            w.string()?;
            w.string()?;
        }
        op::SCHEMA => {
            w.skip(2, "schema id")?;
            w.string()?;
            w.string()?;
            let n = w.u32()?;
            w.skip(n as u64, "schema data")?;
        }
        op::CHANNEL => {
            w.skip(4, "channel ids")?;
            w.string()?;
            w.string()?;
            w.string_map()?;
        }
        op::ATTACHMENT => {
            w.skip(16, "attachment times")?;
            w.string()?;
            w.string()?;
            let n = w.u64()?;
            w.skip(n, "attachment data")?;
            w.skip(4, "attachment CRC")?;
        }
        op::METADATA => {
            w.string()?;
            w.string_map()?;
        }
        _ => {}
    }
    Ok(())
}

fn is_truncation(e: &McapError) -> bool {
    matches!(e, McapError::UnexpectedEof)
}

impl LogReader {
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let meta = file.metadata().map_err(|e| Error::io(path, e))?;
        if meta.is_dir() {
            return Err(Error::BadLog { path: path.to_path_buf(), message: "is a directory, not an MCAP file".into() });
        }
        Ok(Self::from_source(path, Box::new(file), meta.len()))
    }

    /// A reader over bytes in memory (tests, fuzzing); `name` names them in errors.
    pub fn from_bytes(name: &Path, bytes: Vec<u8>) -> Self {
        let len = bytes.len() as u64;
        Self::from_source(name, Box::new(std::io::Cursor::new(bytes)), len)
    }

    fn from_source(path: &Path, source: Box<dyn Read_ + Send>, file_len: u64) -> Self {
        let opts = LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(record_limit(file_len));
        LogReader {
            path: path.to_path_buf(),
            source,
            file_len,
            reader: LinearReader::new_with_options(opts),
            channels: HashMap::new(),
            schemas: HashMap::new(),
            metadata: BTreeMap::new(),
            attachments: Vec::new(),
            attachment_times: Vec::new(),
            channel_extra: HashMap::new(),
            outcome: ReadOutcome::default(),
            time_origin_ns: 0,
            saw_header: false,
            first_error: None,
            done: false,
            msg_header: MessageHeader { channel_id: 0, sequence: 0, log_time: 0, publish_time: 0 },
            msg_data: Vec::new(),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Size of the file in bytes.
    pub fn file_len(&self) -> u64 {
        self.file_len
    }

    /// How far reading has got so far (final once `next_*` returned None).
    pub fn outcome(&self) -> &ReadOutcome {
        &self.outcome
    }

    fn corrupt(&mut self, why: String) {
        self.outcome.stopped_by = Some(why);
        self.outcome.damage = Damage::Corrupt;
        self.outcome.damaged = true;
        self.done = true;
    }

    /// Reads up to the next schema, channel, message, metadata or attachment
    /// record, stores it, and says which it was. None at the end of the
    /// readable part of the file.
    fn advance(&mut self) -> Result<Option<Read>> {
        if self.done {
            return Ok(None);
        }
        loop {
            let event = match self.reader.next_event() {
                None => break,
                Some(Ok(ev)) => ev,
                Some(Err(e)) => {
                    self.first_error = Some(e);
                    break;
                }
            };
            match event {
                LinearReadEvent::ReadRequest(n) => {
                    let want = n.clamp(1, READ_BLOCK);
                    let buf = self.reader.insert(want);
                    let got = loop {
                        match self.source.read(buf) {
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                            r => break r.map_err(|e| Error::io(&self.path, e))?,
                        }
                    };
                    self.reader.notify_read(got);
                    self.outcome.bytes_read += got as u64;
                }
                LinearReadEvent::Record { data, opcode } => {
                    // Index and summary records are not needed to read a log
                    // linearly; not parsing them keeps hostile bytes away.
                    if !WANTED.contains(&opcode) {
                        continue;
                    }
                    if let Err(e) = precheck(opcode, data) {
                        self.corrupt(format!("bad record (opcode {opcode:#04x}): {e}"));
                        return self.finish_read();
                    }
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(r) => r,
                        Err(e) => {
                            self.corrupt(format!("bad record (opcode {opcode:#04x}): {e}"));
                            return self.finish_read();
                        }
                    };
                    match record {
                        Record::Header(_) => self.saw_header = true,
                        Record::Schema { header, data } => {
                            let id = header.id;
                            self.schemas.insert(id, (header.name, header.encoding, data.into_owned()));
                            return Ok(Some(Read::Schema(id)));
                        }
                        Record::Channel(c) => {
                            let schema_name = self.schemas.get(&c.schema_id).map(|s| s.0.clone()).unwrap_or_default();
                            let id = c.id;
                            self.channel_extra.insert(id, (c.schema_id, c.metadata));
                            self.channels.insert(
                                id,
                                ChannelInfo { topic: c.topic, schema_name, message_encoding: c.message_encoding },
                            );
                            return Ok(Some(Read::Channel(id)));
                        }
                        Record::Message { header, data } => {
                            if !self.channels.contains_key(&header.channel_id) {
                                self.corrupt(format!("message on unknown channel {}", header.channel_id));
                                return self.finish_read();
                            }
                            self.msg_header = header;
                            self.msg_data.clear();
                            self.msg_data.extend_from_slice(&data);
                            self.outcome.messages += 1;
                            return Ok(Some(Read::Message));
                        }
                        Record::Metadata(m) => {
                            let name = m.name.clone();
                            if name == crate::schema::RUN_METADATA {
                                self.time_origin_ns = m.metadata.get(START_TIME_NS).and_then(|v| v.parse().ok()).unwrap_or(0);
                            }
                            self.metadata.insert(m.name, m.metadata);
                            return Ok(Some(Read::Metadata(name)));
                        }
                        Record::Attachment { header, data, .. } => {
                            self.attachments.push((header.name, header.media_type, data.into_owned()));
                            self.attachment_times.push((header.log_time, header.create_time));
                            return Ok(Some(Read::Attachment(self.attachments.len() - 1)));
                        }
                        Record::Footer(_) => self.outcome.finished = true,
                        _ => {}
                    }
                }
            }
        }
        self.finish_read()
    }

    /// Ends the read: classifies how the file ended. Not MCAP at all is an error.
    fn finish_read(&mut self) -> Result<Option<Read>> {
        self.done = true;
        let first_error = self.first_error.take();
        if !self.saw_header {
            let message = if self.outcome.bytes_read == 0 {
                "empty file (0 bytes): not an MCAP log".to_string()
            } else {
                match &first_error {
                    Some(McapError::BadMagic) => "not an MCAP file (bad magic bytes)".to_string(),
                    Some(e) if is_truncation(e) => {
                        format!("truncated: the file ends after {} bytes, inside the MCAP header", self.outcome.bytes_read)
                    }
                    Some(e) => format!("not an MCAP file ({e})"),
                    None if self.outcome.damage == Damage::Corrupt => {
                        format!("not an MCAP file ({})", self.outcome.stopped_by.as_deref().unwrap_or("bad record"))
                    }
                    None => "not an MCAP file (no header record)".to_string(),
                }
            };
            return Err(Error::BadLog { path: self.path.clone(), message });
        }
        if let Some(e) = first_error {
            if self.outcome.finished {
                // Damage after the footer (bad end magic, trailing bytes):
                // every record was read.
                self.outcome.stopped_by = Some(format!("after the footer: {e}"));
                self.outcome.damage = Damage::Corrupt;
            } else {
                self.outcome.damage = if is_truncation(&e) { Damage::Truncated } else { Damage::Corrupt };
                self.outcome.stopped_by = Some(match self.outcome.damage {
                    Damage::Truncated => "file ends before its footer (last chunk incomplete or missing)".to_string(),
                    _ => e.to_string(),
                });
            }
        }
        if !self.outcome.finished && self.outcome.stopped_by.is_none() {
            self.outcome.stopped_by = Some("file ends before its footer".into());
            self.outcome.damage = Damage::Truncated;
        }
        self.outcome.damaged = self.outcome.damage == Damage::Corrupt;
        Ok(None)
    }

    /// The next schema, channel, message, metadata or attachment record, in
    /// file order, or None at the end of the readable part of the file.
    /// Damage or truncation after the header ends the read and is reported
    /// in [`Self::outcome`]; a file that is not MCAP at all is an error.
    pub fn next_record(&mut self) -> Result<Option<LogRecord<'_>>> {
        let Some(what) = self.advance()? else { return Ok(None) };
        Ok(Some(match what {
            Read::Schema(id) => {
                let (name, encoding, data) = &self.schemas[&id];
                LogRecord::Schema { id, name, encoding, data }
            }
            Read::Channel(id) => {
                let c = &self.channels[&id];
                let (schema_id, metadata) = &self.channel_extra[&id];
                LogRecord::Channel { id, schema_id: *schema_id, topic: &c.topic, message_encoding: &c.message_encoding, metadata }
            }
            Read::Message => LogRecord::Message {
                channel: &self.channels[&self.msg_header.channel_id],
                header: &self.msg_header,
                data: &self.msg_data,
            },
            Read::Metadata(name) => {
                let (name, values) = self.metadata.get_key_value(&name).expect("just stored");
                LogRecord::Metadata { name, values }
            }
            Read::Attachment(i) => {
                let (name, media_type, data) = &self.attachments[i];
                let (log_time, create_time) = self.attachment_times[i];
                LogRecord::Attachment { name, media_type, log_time, create_time, data }
            }
        }))
    }

    /// The next message, or None at the end of the readable part of the file.
    /// Schemas, channels, metadata and attachments met on the way are stored
    /// in the reader's public fields. Its `log_time_ns` counts from
    /// simulated t = 0: a log written with `--start-time` has that origin
    /// (`start_time_ns` in its `run` metadata, which granlog writes before
    /// any message) subtracted. `next_record` gives the times as stored.
    pub fn next_message(&mut self) -> Result<Option<RawMessage<'_>>> {
        loop {
            match self.advance()? {
                None => return Ok(None),
                Some(Read::Message) => break,
                Some(_) => {}
            }
        }
        Ok(Some(RawMessage {
            channel: &self.channels[&self.msg_header.channel_id],
            log_time_ns: self.msg_header.log_time.saturating_sub(self.time_origin_ns),
            data: &self.msg_data,
        }))
    }

    /// Reads the whole file, calling `on_message` for each message. Damage
    /// or truncation after at least the header ends the read and is reported
    /// in the outcome; a file that is not MCAP at all is an error.
    pub fn read(&mut self, mut on_message: impl FnMut(RawMessage) -> Result<()>) -> Result<ReadOutcome> {
        while let Some(m) = self.next_message()? {
            on_message(m)?;
        }
        Ok(self.outcome.clone())
    }

    /// Like [`read`](Self::read), but for granlog logs only: a foreign MCAP,
    /// a log of another format version or a corrupt log is an error naming
    /// the file and the fault. A truncated log (killed run) is not an error:
    /// the outcome says it is unfinished.
    pub fn read_granlog(&mut self, on_message: impl FnMut(RawMessage) -> Result<()>) -> Result<ReadOutcome> {
        let outcome = self.read(on_message)?;
        self.check_granlog(&outcome)?;
        Ok(outcome)
    }

    /// Reads the whole file, calling `on_record` for each record in file order.
    pub fn read_records(&mut self, mut on_record: impl FnMut(LogRecord) -> Result<()>) -> Result<ReadOutcome> {
        while let Some(r) = self.next_record()? {
            on_record(r)?;
        }
        Ok(self.outcome.clone())
    }

    /// The checks of [`read_granlog`](Self::read_granlog) on a finished read.
    pub fn check_granlog(&self, outcome: &ReadOutcome) -> Result<()> {
        let bad = |message: String| Error::BadLog { path: self.path.clone(), message };
        for (name, _, _) in self.schemas.values() {
            if let Some(rest) = name.strip_prefix("granlog.") {
                let pkg = rest.split('.').next().unwrap_or("");
                if pkg != "v1" {
                    return Err(bad(format!(
                        "schema '{name}' is of log format {pkg}; this granlog reads format v1 (format_version {})",
                        crate::schema::FORMAT_VERSION
                    )));
                }
            }
        }
        if outcome.damage == Damage::Corrupt {
            let fault = outcome.stopped_by.as_deref().unwrap_or("unknown fault");
            return Err(bad(match outcome.messages {
                0 => format!("corrupt: {fault}; no message before the damage"),
                n => format!("corrupt: {fault}; the {n} messages before the damage are readable, `granlog recover` can salvage them"),
            }));
        }
        match self.metadata.get(crate::schema::RUN_METADATA) {
            Some(run) => match run.get("format_version") {
                Some(v) if v == crate::schema::FORMAT_VERSION => {}
                Some(v) => {
                    return Err(bad(format!(
                        "log format_version {v}; this granlog reads format_version {}",
                        crate::schema::FORMAT_VERSION
                    )));
                }
                None => return Err(bad("'run' metadata has no format_version: not a granlog log".into())),
            },
            None => {
                let mut names: Vec<&str> = self.schemas.values().map(|s| s.0.as_str()).collect();
                names.sort_unstable();
                names.dedup();
                let what = if names.is_empty() { "no schemas".to_string() } else { format!("schemas {}", names.join(", ")) };
                let cut = if outcome.finished { "" } else { " (and the file ends early)" };
                return Err(bad(format!("not a granlog log: no 'run' metadata record ({what}){cut}")));
            }
        }
        Ok(())
    }
}
