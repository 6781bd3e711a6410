//! The record-level walk of [`LogReader`]: the next record from mcap's
//! linear reader, checked before it is parsed, stored, and at the end of
//! the readable part of the file, how the file ended.

use super::{ChannelInfo, Damage, LogReader, READ_BLOCK, START_TIME_NS};
use crate::error::{Error, Result};
use mcap::McapError;
use mcap::records::{Record, op};
use mcap::sans_io::linear_reader::LinearReadEvent;

/// What [`LogReader::advance`] stored.
pub(super) enum Read {
    Schema(u16),
    Channel(u16),
    Message,
    Metadata(String),
    Attachment(usize),
}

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
    fn corrupt(&mut self, why: String) {
        self.outcome.stopped_by = Some(why);
        self.outcome.damage = Damage::Corrupt;
        self.outcome.damaged = true;
        self.done = true;
    }

    /// Reads up to the next schema, channel, message, metadata or attachment
    /// record, stores it, and says which it was. None at the end of the
    /// readable part of the file.
    pub(super) fn advance(&mut self) -> Result<Option<Read>> {
        if self.done {
            return Ok(None);
        }
        loop {
            let (opcode, data) = match self.reader.next_event() {
                None => break,
                Some(Err(e)) => {
                    self.first_error = Some(e);
                    break;
                }
                Some(Ok(LinearReadEvent::ReadRequest(n))) => {
                    self.read_more(n)?;
                    continue;
                }
                Some(Ok(LinearReadEvent::Record { data, opcode })) => (opcode, data),
            };
            // Index and summary records are not needed to read a log
            // linearly; not parsing them keeps hostile bytes away.
            if !WANTED.contains(&opcode) {
                continue;
            }
            let parsed = precheck(opcode, data).and_then(|()| mcap::parse_record(opcode, data).map_err(|e| e.to_string()));
            let record = match parsed {
                Ok(r) => r,
                Err(e) => {
                    self.corrupt(format!("bad record (opcode {opcode:#04x}): {e}"));
                    return self.finish_read();
                }
            };
            match record {
                Record::Header(_) => self.saw_header = true,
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
                Record::Footer(_) => self.outcome.finished = true,
                // Schemas, channels, metadata and attachments are kept
                // owned: copied out of the read buffer once, here.
                other => {
                    let owned = other.into_owned();
                    if let Some(read) = self.store(owned) {
                        return Ok(Some(read));
                    }
                }
            }
        }
        self.finish_read()
    }

    /// Hands the linear reader the next `n` bytes (at most a block) of the file.
    fn read_more(&mut self, n: usize) -> Result<()> {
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
        Ok(())
    }

    /// Keeps a schema, channel, metadata or attachment record; None for the others.
    fn store(&mut self, record: Record<'static>) -> Option<Read> {
        match record {
            Record::Schema { header, data } => {
                let id = header.id;
                self.schemas.insert(id, (header.name, header.encoding, data.into_owned()));
                Some(Read::Schema(id))
            }
            Record::Channel(c) => {
                let schema_name = self.schemas.get(&c.schema_id).map(|s| s.0.clone()).unwrap_or_default();
                let id = c.id;
                self.channel_extra.insert(id, (c.schema_id, c.metadata));
                self.channels.insert(id, ChannelInfo { topic: c.topic, schema_name, message_encoding: c.message_encoding });
                Some(Read::Channel(id))
            }
            Record::Metadata(m) => {
                let name = m.name.clone();
                if name == crate::schema::RUN_METADATA {
                    self.time_origin_ns = m.metadata.get(START_TIME_NS).and_then(|v| v.parse().ok()).unwrap_or(0);
                }
                self.metadata.insert(m.name, m.metadata);
                Some(Read::Metadata(name))
            }
            Record::Attachment { header, data, .. } => {
                self.attachments.push((header.name, header.media_type, data.into_owned()));
                self.attachment_times.push((header.log_time, header.create_time));
                Some(Read::Attachment(self.attachments.len() - 1))
            }
            _ => None,
        }
    }

    /// Ends the read: classifies how the file ended. Not MCAP at all is an error.
    fn finish_read(&mut self) -> Result<Option<Read>> {
        self.done = true;
        let first_error = self.first_error.take();
        if !self.saw_header {
            let message = if self.outcome.bytes_read == 0 {
                "empty file (0 bytes): not an MCAP log".to_string()
            } else if let Some(kind) = super::sniff_text_kind(&self.path) {
                format!("not an MCAP file (bad magic bytes): this is {kind}, not a log; give a RUN.mcap that `granlog run` wrote")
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
}
