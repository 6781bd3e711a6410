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
//!
//! `records.rs` walks the file record by record (checking each record's
//! fields before mcap parses it) and classifies how it ended.

mod records;

use crate::error::{Error, Result};
use mcap::McapError;
use mcap::records::MessageHeader;
use mcap::sans_io::linear_reader::{LinearReader, LinearReaderOptions};
use records::Read;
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

/// The bytes every MCAP file starts with (`mcap::MAGIC`), for naming the
/// wrong kind of input (a log where a table belongs).
pub const MCAP_MAGIC: &[u8] = mcap::MAGIC;

/// What a file that is not MCAP looks like, for the error naming it: a text
/// table, TOML, or nothing recognisable (`None`).
pub fn sniff_text_kind(path: &Path) -> Option<&'static str> {
    let mut head = [0u8; 512];
    let n = std::fs::File::open(path).and_then(|mut f| f.read(&mut head)).ok()?;
    // A (cut) MCAP header is not text, however short.
    if n == 0 || MCAP_MAGIC.starts_with(&head[..n.min(MCAP_MAGIC.len())]) {
        return None;
    }
    let text = std::str::from_utf8(&head[..n]).ok()?;
    let first = text.lines().find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))?;
    if first.contains(',') {
        Some("a CSV table")
    } else if first.contains('=') || first.trim_start().starts_with('[') {
        Some("a TOML file")
    } else {
        Some("a text file")
    }
}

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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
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
    pub fn read_records<E: From<Error>>(&mut self, mut on_record: impl FnMut(LogRecord) -> Result<(), E>) -> Result<ReadOutcome, E> {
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
