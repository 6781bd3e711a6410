//! Streaming reader for any MCAP file: bounded memory whatever the file's
//! size, records yielded as they are decompressed. A file cut short (a killed
//! run) is read up to its last complete chunk and reported as unfinished.

use crate::error::{Error, Result};
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest record the reader accepts (guards against hostile lengths).
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// Bytes asked of the file per read: large reads keep syscalls out of the
/// profile (the reader is CPU-bound on decompression otherwise).
const READ_BYTES: usize = 1 << 20;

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

/// How far a read got.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ReadOutcome {
    /// The footer was reached: the file was finished by its writer.
    pub finished: bool,
    /// Why reading stopped early, for an unfinished or damaged file.
    pub stopped_by: Option<String>,
    /// Reading stopped on damage (bad CRC, malformed record), not merely on
    /// the end of a file that was cut short.
    #[serde(default)]
    pub damaged: bool,
    pub bytes_read: u64,
    pub messages: u64,
}

pub struct LogReader {
    path: PathBuf,
    file: std::fs::File,
    reader: LinearReader,
    pub channels: HashMap<u16, ChannelInfo>,
    /// Protobuf FileDescriptorSet of each schema name.
    pub schemas: HashMap<u16, (String, String, Vec<u8>)>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<(String, String, Vec<u8>)>,
    outcome: ReadOutcome,
    saw_header: bool,
    done: bool,
    // The current message, copied out of the decompressed chunk so that it
    // can be lent to the caller while the reader keeps its own buffers.
    msg_channel: u16,
    msg_time: u64,
    msg_data: Vec<u8>,
}

impl LogReader {
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let opts = LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD_BYTES);
        Ok(LogReader {
            path: path.to_path_buf(),
            file,
            reader: LinearReader::new_with_options(opts),
            channels: HashMap::new(),
            schemas: HashMap::new(),
            metadata: BTreeMap::new(),
            attachments: Vec::new(),
            outcome: ReadOutcome::default(),
            saw_header: false,
            done: false,
            msg_channel: 0,
            msg_time: 0,
            msg_data: Vec::new(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How far reading has got so far (complete once `next_message` returned None).
    pub fn outcome(&self) -> &ReadOutcome {
        &self.outcome
    }

    fn stop(&mut self, why: String, damaged: bool) {
        self.outcome.stopped_by = Some(why);
        self.outcome.damaged = damaged;
        self.done = true;
    }

    /// The next message, or None at the end of the readable part of the file.
    /// Schemas, channels, metadata and attachments met on the way are stored
    /// in the reader's public fields. Damage or truncation after the header
    /// ends the read and is reported in [`Self::outcome`]; a file that is not
    /// MCAP at all is an error.
    pub fn next_message(&mut self) -> Result<Option<RawMessage<'_>>> {
        if self.done {
            return Ok(None);
        }
        let got_message = loop {
            let event = match self.reader.next_event() {
                None => break false,
                Some(Ok(ev)) => ev,
                Some(Err(e)) => {
                    if !self.saw_header {
                        let message = if self.outcome.bytes_read == 0 {
                            "empty file (0 bytes), not an MCAP log".to_string()
                        } else {
                            format!("not an MCAP file ({e})")
                        };
                        return Err(Error::BadLog { path: self.path.clone(), message });
                    }
                    let eof = matches!(e, mcap::McapError::UnexpectedEof);
                    self.stop(e.to_string(), !eof);
                    break false;
                }
            };
            match event {
                LinearReadEvent::ReadRequest(n) => {
                    let buf = self.reader.insert(n.max(READ_BYTES));
                    let got = self.file.read(buf).map_err(|e| Error::io(&self.path, e))?;
                    self.reader.notify_read(got);
                    self.outcome.bytes_read += got as u64;
                }
                LinearReadEvent::Record { data, opcode } => {
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(r) => r,
                        Err(e) => {
                            self.stop(format!("bad record: {e}"), true);
                            break false;
                        }
                    };
                    match record {
                        Record::Header(_) => self.saw_header = true,
                        Record::Schema { header, data } => {
                            self.schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
                        }
                        Record::Channel(c) => {
                            let schema_name = self.schemas.get(&c.schema_id).map(|s| s.0.clone()).unwrap_or_default();
                            self.channels.insert(
                                c.id,
                                ChannelInfo { topic: c.topic, schema_name, message_encoding: c.message_encoding },
                            );
                        }
                        Record::Message { header, data } => {
                            if !self.channels.contains_key(&header.channel_id) {
                                let why = format!("message on unknown channel {}", header.channel_id);
                                self.stop(why, true);
                                break false;
                            }
                            self.msg_channel = header.channel_id;
                            self.msg_time = header.log_time;
                            self.msg_data.clear();
                            self.msg_data.extend_from_slice(&data);
                            break true;
                        }
                        Record::Metadata(m) => {
                            self.metadata.insert(m.name, m.metadata);
                        }
                        Record::Attachment { header, data, .. } => {
                            self.attachments.push((header.name, header.media_type, data.into_owned()));
                        }
                        Record::Footer(_) => self.outcome.finished = true,
                        _ => {}
                    }
                }
            }
        };
        if got_message {
            self.outcome.messages += 1;
            let channel = &self.channels[&self.msg_channel];
            return Ok(Some(RawMessage { channel, log_time_ns: self.msg_time, data: &self.msg_data }));
        }
        self.done = true;
        if !self.saw_header {
            return Err(Error::BadLog { path: self.path.clone(), message: "empty or not an MCAP file".into() });
        }
        if !self.outcome.finished && self.outcome.stopped_by.is_none() {
            self.outcome.stopped_by = Some("file ends before its footer".into());
        }
        Ok(None)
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
}
