//! `granlog recover IN OUT`: turns an unfinished (killed) or damaged log into
//! a valid, finished MCAP. Everything the reader can validate is kept, in
//! file order: schemas and channels with their ids, messages with their
//! headers, metadata and attachments. The reader checks every chunk's CRC
//! before yielding its records, so only whole, intact chunks are copied.
//!
//! The output gets a `recovery` metadata record saying where it came from
//! and how the input ended, and, when the input has no `run_end` (a killed
//! run), a `run_end` with `status = recovered`. OUT is written to a
//! temporary file and renamed when complete.

use super::atomic::AtomicFile;
use super::reader::{Damage, LogReader, LogRecord};
use crate::error::{Error, Result};
use crate::schema::{topic, v1};
use prost::Message;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

/// What `recover` did.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RecoverReport {
    pub input: String,
    pub output: String,
    /// The input already had its footer.
    pub input_finished: bool,
    pub input_damage: Damage,
    pub input_stopped_by: Option<String>,
    pub input_bytes: u64,
    /// Messages copied.
    pub messages: u64,
    pub schemas: u64,
    pub channels: u64,
    pub metadata: u64,
    pub attachments: u64,
    /// Log time of the last copied message, s.
    pub last_time_s: Option<f64>,
    /// Step of the last copied /stats message.
    pub last_stats_step: Option<u64>,
    /// The input had a `run_end` record (it was finished, or killed after it).
    pub had_run_end: bool,
    pub output_bytes: u64,
}

/// Name of the metadata record that recover adds.
pub const RECOVERY_METADATA: &str = "recovery";

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// The MCAP writer of a log rewritten from records (recovered or joined):
/// zstd chunks of 4 MiB, as the recorder writes.
pub fn log_writer<W: std::io::Write + std::io::Seek>(
    file: W,
    library: &str,
) -> std::result::Result<mcap::Writer<BufWriter<W>>, mcap::McapError> {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(4 << 20))
        .profile("")
        .library(library)
        .create(BufWriter::with_capacity(1 << 20, file))
}

/// An attachment record read from a log, to be written again.
pub fn attachment<'a>(name: &str, media_type: &str, log_time: u64, create_time: u64, data: &'a [u8]) -> mcap::Attachment<'a> {
    mcap::Attachment {
        log_time,
        create_time,
        name: name.to_string(),
        media_type: media_type.to_string(),
        data: std::borrow::Cow::Borrowed(data),
    }
}

type LogWriter = mcap::Writer<BufWriter<std::fs::File>>;

fn mcap_error(path: &Path) -> impl Fn(mcap::McapError) -> Error + '_ {
    move |source| Error::Mcap { path: path.to_path_buf(), source }
}

/// Copies the records of a log into a writer, counting them into the report.
struct Copier<'a> {
    writer: &'a mut LogWriter,
    rep: &'a mut RecoverReport,
    output: &'a Path,
    seen_schemas: std::collections::HashSet<u16>,
    seen_channels: std::collections::HashSet<u16>,
}

impl Copier<'_> {
    fn copy(&mut self, r: LogRecord) -> Result<()> {
        let (writer, rep, werr) = (&mut *self.writer, &mut *self.rep, mcap_error(self.output));
        match r {
            LogRecord::Schema { id, name, encoding, data } => {
                // Id 0 means "no schema" in MCAP; a record with it is invalid.
                if id != 0 {
                    writer.add_schema_with_id(id, name, encoding, data).map_err(werr)?;
                    if self.seen_schemas.insert(id) {
                        rep.schemas += 1;
                    }
                }
            }
            LogRecord::Channel { id, schema_id, topic, message_encoding, metadata } => {
                writer.add_channel_with_id(id, schema_id, topic, message_encoding, metadata).map_err(werr)?;
                if self.seen_channels.insert(id) {
                    rep.channels += 1;
                }
            }
            LogRecord::Message { channel, header, data } => {
                writer.write_to_known_channel(header, data).map_err(werr)?;
                rep.messages += 1;
                let t = header.log_time as f64 * 1e-9;
                rep.last_time_s = Some(rep.last_time_s.map_or(t, |l: f64| l.max(t)));
                if channel.topic == topic::STATS {
                    if let Ok(s) = v1::Stats::decode(data) {
                        rep.last_stats_step = Some(s.step);
                    }
                }
            }
            LogRecord::Metadata { name, values } => {
                // A finished input repeats nothing here, so each record is copied once.
                writer
                    .write_metadata(&mcap::records::Metadata { name: name.to_string(), metadata: values.clone() })
                    .map_err(werr)?;
                rep.metadata += 1;
                if name == "run_end" {
                    rep.had_run_end = true;
                }
            }
            LogRecord::Attachment { name, media_type, log_time, create_time, data } => {
                writer.attach(&attachment(name, media_type, log_time, create_time, data)).map_err(werr)?;
                rep.attachments += 1;
            }
        }
        Ok(())
    }
}

/// The `recovery` record, and a `run_end` with `status = recovered` where
/// the input has none (a killed run).
fn write_recovery(writer: &mut LogWriter, rep: &RecoverReport, outcome: &super::reader::ReadOutcome, input: &Path, output: &Path) -> Result<()> {
    let werr = mcap_error(output);
    let mut rec = BTreeMap::new();
    rec.insert("recovered_from".to_string(), input.display().to_string());
    rec.insert("granlog_version".to_string(), env!("CARGO_PKG_VERSION").to_string());
    rec.insert("input_bytes".to_string(), rep.input_bytes.to_string());
    rec.insert("input_finished".to_string(), outcome.finished.to_string());
    rec.insert("input_damage".to_string(), format!("{:?}", outcome.damage).to_lowercase());
    rec.insert("input_stopped_by".to_string(), outcome.stopped_by.clone().unwrap_or_default());
    rec.insert("messages".to_string(), rep.messages.to_string());
    writer.write_metadata(&mcap::records::Metadata { name: RECOVERY_METADATA.into(), metadata: rec }).map_err(&werr)?;
    if !rep.had_run_end {
        let mut end = BTreeMap::new();
        end.insert("status".to_string(), "recovered".to_string());
        end.insert("steps".to_string(), rep.last_stats_step.unwrap_or(0).to_string());
        end.insert("sim_time_s".to_string(), format!("{}", rep.last_time_s.unwrap_or(0.0)));
        let stopped_by = outcome.stopped_by.clone().unwrap_or_default();
        end.insert("error".to_string(), format!("run did not finish; recovered up to the last complete chunk ({stopped_by})"));
        writer.write_metadata(&mcap::records::Metadata { name: "run_end".into(), metadata: end }).map_err(&werr)?;
    }
    Ok(())
}

pub fn recover(input: &Path, output: &Path, force: bool) -> Result<RecoverReport> {
    if same_file(input, output) {
        return Err(Error::OutputIsInput(output.to_path_buf()));
    }
    let mut reader = LogReader::open(input)?;
    let (guard, file) = AtomicFile::create(output, force)?;
    let werr = mcap_error(output);
    let mut writer = log_writer(file, concat!("granlog ", env!("CARGO_PKG_VERSION"), " recover")).map_err(&werr)?;

    let mut rep = RecoverReport {
        input: input.display().to_string(),
        output: output.display().to_string(),
        input_finished: false,
        input_damage: Damage::None,
        input_stopped_by: None,
        input_bytes: reader.file_len(),
        messages: 0,
        schemas: 0,
        channels: 0,
        metadata: 0,
        attachments: 0,
        last_time_s: None,
        last_stats_step: None,
        had_run_end: false,
        output_bytes: 0,
    };
    let mut copier = Copier { writer: &mut writer, rep: &mut rep, output, seen_schemas: Default::default(), seen_channels: Default::default() };
    let outcome = reader.read_records(|r| copier.copy(r))?;
    // Salvaging a corrupt granlog log is the point; a foreign MCAP or another
    // format version is refused like everywhere else.
    let check = super::reader::ReadOutcome { damage: Damage::None, damaged: false, ..outcome.clone() };
    reader.check_granlog(&check)?;
    rep.input_finished = outcome.finished;
    rep.input_damage = outcome.damage;
    rep.input_stopped_by = outcome.stopped_by.clone();
    write_recovery(&mut writer, &rep, &outcome, input, output)?;
    writer.finish().map_err(&werr)?;
    let file = writer
        .into_inner()
        .into_inner()
        .map_err(|e| Error::io(output, e.into_error()))?;
    rep.output_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
    guard.commit(file)?;
    Ok(rep)
}
