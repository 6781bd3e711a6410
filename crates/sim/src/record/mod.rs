//! The recorder: channels registered once, messages encoded into a reused
//! buffer and handed to a [`Sink`] — MCAP on disk, or memory in tests.

use crate::error::{Error, Result};
use crate::schema::{self, topic};
use prost::Message;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub mod viewer;

/// Where recorded messages go.
pub trait Sink {
    /// Registers a protobuf channel; returns its id.
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> Result<u16>;
    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()>;
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()>;
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()>;
    /// Makes everything written so far durable and readable (closes a chunk).
    fn flush(&mut self) -> Result<()>;
    /// Writes the summary and footer. Must be called; errors are reported.
    fn finish(&mut self) -> Result<()>;
}

/// MCAP file with zstd chunks and embedded protobuf descriptors.
///
/// If the sink is dropped without a successful [`Sink::finish`] (a write
/// failed, e.g. the disk is full, or the run errored), the file is cut back
/// to the end of the last successful flush and left without a footer: it
/// reads as an unfinished log, never as a complete one, and `granlog
/// recover` can finish it.
pub struct McapSink {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<TrackedFile>>>,
    schemas: BTreeMap<String, u16>,
    /// Bytes of the file known to hold only complete records (after the last flush).
    durable_len: u64,
    end: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

/// A file that remembers how far it has been written.
struct TrackedFile {
    file: File,
    pos: u64,
    end: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl std::io::Write for TrackedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.pos += n as u64;
        self.end.fetch_max(self.pos, std::sync::atomic::Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl std::io::Seek for TrackedFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.pos = self.file.seek(pos)?;
        Ok(self.pos)
    }
}

fn mcap_write_err(path: &Path, source: mcap::McapError) -> Error {
    Error::Mcap { path: path.to_path_buf(), source }
}

impl McapSink {
    /// Creates `path`, refusing to replace an existing file unless `force`.
    pub fn create(path: &Path, force: bool) -> Result<Self> {
        let file = if force {
            File::create(path)
        } else {
            File::options().write(true).create_new(true).open(path)
        }
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => Error::OutputExists(path.to_path_buf()),
            _ => Error::io(path, e),
        })?;
        let end = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let tracked = TrackedFile { file, pos: 0, end: end.clone() };
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4 << 20))
            // Chunks are assembled in memory and written whole: a seeking
            // writer would put a placeholder chunk header on disk first, and
            // a kill mid-chunk would then leave bytes that read as corrupt
            // rather than as a clean truncation.
            .disable_seeking(true)
            .profile("")
            .library(concat!("granlog ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 20, tracked))
            .map_err(|e| mcap_write_err(path, e))?;
        Ok(McapSink { path: path.to_path_buf(), writer: Some(writer), schemas: BTreeMap::new(), durable_len: 0, end })
    }

    /// Leaves the file unfinished: no footer, cut back to the last flush.
    fn abandon(&mut self) {
        let Some(w) = self.writer.take() else { return };
        // into_inner() skips the footer that the writer's Drop would write.
        let buf = w.into_inner();
        let (tracked, _) = buf.into_parts();
        let _ = tracked.file.set_len(self.durable_len);
        let _ = tracked.file.sync_all();
    }

    fn w(&mut self) -> Result<&mut mcap::Writer<BufWriter<TrackedFile>>> {
        let path = self.path.clone();
        self.writer.as_mut().ok_or_else(|| Error::Finished { path: path.to_path_buf() })
    }
}

impl Sink for McapSink {
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> Result<u16> {
        let path = self.path.clone();
        let schema_id = match self.schemas.get(schema_name) {
            Some(&id) => id,
            None => {
                let id = self
                    .w()?
                    .add_schema(schema_name, "protobuf", schema::descriptor_set(schema_name))
                    .map_err(|e| mcap_write_err(&path, e))?;
                self.schemas.insert(schema_name.to_string(), id);
                id
            }
        };
        let metadata = schema::channel_metadata(topic);
        self.w()?.add_channel(schema_id, topic, "protobuf", &metadata).map_err(|e| mcap_write_err(&path, e))
    }
    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let header = mcap::records::MessageHeader { channel_id: channel, sequence, log_time: log_time_ns, publish_time: log_time_ns };
        self.w()?.write_to_known_channel(&header, data).map_err(|e| mcap_write_err(&path, e))
    }
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        let path = self.path.clone();
        let md = mcap::records::Metadata { name: name.to_string(), metadata: values.clone() };
        self.w()?.write_metadata(&md).map_err(|e| mcap_write_err(&path, e))
    }
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let att = mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: std::borrow::Cow::Borrowed(data),
        };
        self.w()?.attach(&att).map_err(|e| mcap_write_err(&path, e))
    }
    fn flush(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.w()?.flush().map_err(|e| mcap_write_err(&path, e))?;
        self.durable_len = self.end.load(std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }
    fn finish(&mut self) -> Result<()> {
        let path = self.path.clone();
        let w = self.writer.as_mut().ok_or_else(|| Error::Finished { path: path.to_path_buf() })?;
        if let Err(e) = w.finish() {
            self.abandon();
            return Err(mcap_write_err(&path, e));
        }
        let w = self.writer.take().expect("checked above");
        let buf = w.into_inner();
        let tracked = buf.into_inner().map_err(|e| Error::io(&path, e.into_error()))?;
        tracked.file.sync_all().map_err(|e| Error::io(&path, e))
    }
}

impl Drop for McapSink {
    fn drop(&mut self) {
        self.abandon();
    }
}

/// One recorded message kept in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryMessage {
    pub topic: String,
    pub log_time_ns: u64,
    pub data: Vec<u8>,
}

/// Records into memory, for tests.
#[derive(Debug, Default)]
pub struct MemorySink {
    pub topics: Vec<(String, String)>,
    pub messages: Vec<MemoryMessage>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub attachments: Vec<(String, Vec<u8>)>,
    pub finished: bool,
}

impl Sink for MemorySink {
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> Result<u16> {
        self.topics.push((topic.to_string(), schema_name.to_string()));
        Ok((self.topics.len() - 1) as u16)
    }
    fn write(&mut self, channel: u16, _sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        let topic = self.topics[channel as usize].0.clone();
        self.messages.push(MemoryMessage { topic, log_time_ns, data: data.to_vec() });
        Ok(())
    }
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        self.metadata.push((name.to_string(), values.clone()));
        Ok(())
    }
    fn attachment(&mut self, name: &str, _media_type: &str, data: &[u8]) -> Result<()> {
        self.attachments.push((name.to_string(), data.to_vec()));
        Ok(())
    }
    fn flush(&mut self) -> Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> Result<()> {
        self.finished = true;
        Ok(())
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> Result<u16> {
        (**self).add_channel(topic, schema_name)
    }
    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        (**self).write(channel, sequence, log_time_ns, data)
    }
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        (**self).metadata(name, values)
    }
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        (**self).attachment(name, media_type, data)
    }
    fn flush(&mut self) -> Result<()> {
        (**self).flush()
    }
    fn finish(&mut self) -> Result<()> {
        (**self).finish()
    }
}

/// Which channels a run records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channels {
    pub particles: bool,
    pub wall: bool,
    pub profiles: bool,
    pub interface: bool,
    /// The viewer channels of `viewer.level` (record/viewer/); false
    /// records none of them whatever the level.
    pub viewer: bool,
}

#[derive(Debug, Clone, Copy)]
struct ChannelIds {
    particles: Option<u16>,
    wall: Option<u16>,
    pressure: Option<u16>,
    density: Option<u16>,
    interface: Option<u16>,
    stats: u16,
}

/// Encodes messages and writes them, closing a chunk at least every
/// `flush_interval` of wall time so that a killed run loses at most that.
pub struct Recorder<S: Sink> {
    sink: S,
    ids: ChannelIds,
    sequence: u32,
    /// Messages written, every channel: the run's count, from the one
    /// place that writes them.
    written: u64,
    buf: Vec<u8>,
    particles_msg: schema::v1::Particles,
    last_flush: Instant,
    flush_interval: Duration,
    viewer: Option<viewer::Viewer>,
    viewer_allowed: bool,
    /// Log time of simulated t = 0, ns since 1970 (`--start-time`; 0
    /// without one, so that logs are bit-identical run to run).
    time_origin_ns: u64,
}

/// What a recorder remembers across messages that a continued run
/// (checkpoint and resume) must carry over to write the same messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecorderState {
    /// Largest overlap already warned about on the viewer's /log.
    pub viewer_worst_overlap: f64,
}

impl<S: Sink> Recorder<S> {
    pub fn state(&self) -> RecorderState {
        RecorderState { viewer_worst_overlap: self.viewer.as_ref().map_or(0.0, |v| v.worst_overlap_reported) }
    }
    /// Restores [`Self::state`] of the run being continued (after `start_viewer`).
    pub fn restore(&mut self, s: RecorderState) {
        if let Some(v) = self.viewer.as_mut() {
            v.worst_overlap_reported = s.viewer_worst_overlap;
        }
    }
}

/// Log time (ns) of a simulated time (s).
pub fn log_time_ns(time_s: f64) -> u64 {
    (time_s * 1e9).round().max(0.0) as u64
}

impl<S: Sink> Recorder<S> {
    pub fn new(mut sink: S, channels: Channels, flush_interval: Duration) -> Result<Self> {
        let mut reg = |on: bool, t: &str| -> Result<Option<u16>> {
            if on { sink.add_channel(t, schema::schema_name(t).expect("known topic")).map(Some) } else { Ok(None) }
        };
        let ids = ChannelIds {
            particles: reg(channels.particles, topic::PARTICLES)?,
            wall: reg(channels.wall, topic::WALL)?,
            pressure: reg(channels.profiles, topic::PRESSURE)?,
            density: reg(channels.profiles, topic::DENSITY)?,
            interface: reg(channels.interface, topic::INTERFACE)?,
            stats: reg(true, topic::STATS)?.expect("stats always on"),
        };
        Ok(Recorder {
            sink,
            ids,
            sequence: 0,
            written: 0,
            buf: Vec::with_capacity(1 << 16),
            particles_msg: Default::default(),
            last_flush: Instant::now(),
            flush_interval,
            viewer: None,
            viewer_allowed: channels.viewer,
            time_origin_ns: 0,
        })
    }

    pub fn sink(&mut self) -> &mut S {
        &mut self.sink
    }

    /// Counts log times and header timestamps from `ns` since 1970 instead
    /// of from 0: viewers then show the run's wall-clock times. Set it
    /// before the first message; the run's `start_time_ns` metadata says
    /// it, and readers subtract it again (`LogReader::next_message`).
    pub fn set_time_origin_ns(&mut self, ns: u64) {
        self.time_origin_ns = ns;
    }

    pub fn time_origin_ns(&self) -> u64 {
        self.time_origin_ns
    }

    fn put(&mut self, channel: u16, time_s: f64, msg: &impl Message) -> Result<()> {
        self.buf.clear();
        msg.encode(&mut self.buf).expect("Vec grows as needed");
        self.sequence = self.sequence.wrapping_add(1);
        self.sink.write(channel, self.sequence, log_time_ns(time_s).saturating_add(self.time_origin_ns), &self.buf)?;
        self.written += 1;
        self.poll_flush()
    }

    /// Closes a chunk if the flush interval has passed since the last one.
    /// The run loop calls this between messages too, so the wall time a
    /// kill can cost is bounded however rarely messages come.
    #[inline]
    pub fn poll_flush(&mut self) -> Result<()> {
        if self.last_flush.elapsed() >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Closes the current chunk and hands everything to the OS now.
    pub fn flush(&mut self) -> Result<()> {
        self.sink.flush()?;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Messages written so far, on every channel (viewer channels included).
    pub fn messages_written(&self) -> u64 {
        self.written
    }
    pub fn wants_particles(&self) -> bool {
        self.ids.particles.is_some()
    }
    pub fn wants_profiles(&self) -> bool {
        self.ids.pressure.is_some()
    }
    pub fn wants_wall(&self) -> bool {
        self.ids.wall.is_some()
    }

    pub fn particles(&mut self, step: u64, time_s: f64, p: &crate::state::Particles) -> Result<()> {
        let Some(ch) = self.ids.particles else { return Ok(()) };
        let mut m = std::mem::take(&mut self.particles_msg);
        m.step = step;
        m.time_s = time_s;
        // Storage is in cell order; the log is in particle-id order.
        for (dst, src) in [
            (&mut m.x_m, &p.x),
            (&mut m.y_m, &p.y),
            (&mut m.z_m, &p.z),
            (&mut m.vx_m_per_s, &p.vx),
            (&mut m.vy_m_per_s, &p.vy),
            (&mut m.vz_m_per_s, &p.vz),
        ] {
            dst.clear();
            dst.resize(src.len(), 0.0);
            for (k, &id) in p.id.iter().enumerate() {
                dst[id as usize] = src[k];
            }
        }
        let r = self.put(ch, time_s, &m);
        self.particles_msg = m;
        r?;
        self.viewer_points(time_s, p)
    }

    pub fn wall(&mut self, msg: &schema::v1::Wall) -> Result<()> {
        if let Some(ch) = self.ids.wall {
            self.put(ch, msg.time_s, msg)?;
        }
        self.viewer_wall(msg)
    }
    pub fn pressure(&mut self, msg: &schema::v1::Pressure) -> Result<()> {
        match self.ids.pressure {
            Some(ch) => self.put(ch, msg.time_s, msg),
            None => Ok(()),
        }
    }
    pub fn density(&mut self, msg: &schema::v1::Density) -> Result<()> {
        match self.ids.density {
            Some(ch) => self.put(ch, msg.time_s, msg),
            None => Ok(()),
        }
    }
    pub fn interface(&mut self, msg: &schema::v1::Interface) -> Result<()> {
        match self.ids.interface {
            Some(ch) => self.put(ch, msg.time_s, msg),
            None => Ok(()),
        }
    }
    pub fn stats(&mut self, msg: &schema::v1::Stats) -> Result<()> {
        let ch = self.ids.stats;
        self.put(ch, msg.time_s, msg)?;
        self.viewer_stats(msg)
    }
    pub fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        self.sink.metadata(name, values)
    }
    pub fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        self.sink.attachment(name, media_type, data)
    }
    /// Writes the summary; the caller must handle the error.
    pub fn finish(mut self) -> Result<S> {
        self.sink.finish()?;
        Ok(self.sink)
    }
}
