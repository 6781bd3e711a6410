//! Typed, streaming access to granlog logs: the run metadata parsed, and the
//! messages of each topic decoded into the `schema::v1` types one at a time,
//! so memory stays bounded whatever the log's size.
//!
//! ```no_run
//! use granlog_analysis::replay::typed::{Log, Topic, Message};
//! let mut log = Log::open(std::path::Path::new("run.mcap"))?.topics(&[Topic::Pressure]);
//! println!("phi = {}", log.meta().volume_fraction);
//! while let Some(m) = log.next_message()? {
//!     if let Message::Pressure(p) = m.message { println!("{} {}", p.time_s, p.p_pa); }
//! }
//! # Ok::<(), granlog_analysis::Error>(())
//! ```

mod meta;

pub use crate::schema::meta::{RunEnd, RunStatus};
pub use meta::RunMeta;

use super::reader::{LogReader, ReadOutcome};
use crate::error::{Error, Result};
use crate::schema::{self, RUN_METADATA, v1};
use prost::Message as _;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The topics of a granlog log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    Particles,
    Wall,
    Pressure,
    Density,
    Interface,
    Stats,
}

impl Topic {
    pub const ALL: [Topic; 6] = [Topic::Particles, Topic::Wall, Topic::Pressure, Topic::Density, Topic::Interface, Topic::Stats];

    pub fn name(self) -> &'static str {
        use schema::topic::*;
        match self {
            Topic::Particles => PARTICLES,
            Topic::Wall => WALL,
            Topic::Pressure => PRESSURE,
            Topic::Density => DENSITY,
            Topic::Interface => INTERFACE,
            Topic::Stats => STATS,
        }
    }

    pub fn from_name(topic: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == topic)
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// A decoded message of one topic.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    Particles(v1::Particles),
    Wall(v1::Wall),
    Pressure(v1::Pressure),
    Density(v1::Density),
    Interface(v1::Interface),
    Stats(v1::Stats),
}

/// A decoded message with its log time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped {
    pub log_time_ns: u64,
    pub message: Message,
}

impl Stamped {
    pub fn time_s(&self) -> f64 {
        self.log_time_ns as f64 * 1e-9
    }
}

/// An open granlog log: metadata parsed, messages streamed on demand.
pub struct Log {
    path: PathBuf,
    reader: LogReader,
    meta: RunMeta,
    selected: u8,
    pending: Option<Stamped>,
    saw_granlog_channel: bool,
    warned: bool,
    /// Warn on stderr when the log turns out unfinished (default true).
    pub warn: bool,
}

fn decode(path: &Path, topic: Topic, data: &[u8]) -> Result<Message> {
    let bad = |e: prost::DecodeError| Error::BadLog {
        path: path.to_path_buf(),
        message: format!("undecodable {} message: {e}", topic.name()),
    };
    Ok(match topic {
        Topic::Particles => Message::Particles(v1::Particles::decode(data).map_err(bad)?),
        Topic::Wall => Message::Wall(v1::Wall::decode(data).map_err(bad)?),
        Topic::Pressure => Message::Pressure(v1::Pressure::decode(data).map_err(bad)?),
        Topic::Density => Message::Density(v1::Density::decode(data).map_err(bad)?),
        Topic::Interface => Message::Interface(v1::Interface::decode(data).map_err(bad)?),
        Topic::Stats => Message::Stats(v1::Stats::decode(data).map_err(bad)?),
    })
}

/// Why a channel cannot be read as the granlog topic it names, if it cannot.
fn check_channel(topic: Topic, schema_name: &str, encoding: &str) -> Option<String> {
    let want = schema::schema_name(topic.name()).expect("known topic");
    if encoding != "protobuf" {
        return Some(format!("topic {} has message encoding '{encoding}', expected protobuf", topic.name()));
    }
    if schema_name != want {
        if let Some(v) = schema_name.strip_prefix("granlog.v").and_then(|s| s.split('.').next()) {
            if v != "1" {
                return Some(format!("topic {} uses schema {schema_name}, a newer granlog schema version", topic.name()));
            }
        }
        return Some(format!("topic {} has schema '{schema_name}', expected {want}", topic.name()));
    }
    None
}

impl Log {
    /// Opens `path` and reads up to its first message, where the run
    /// metadata normally is (if it is not, the file is scanned for it once).
    /// Foreign, empty, corrupt or too-new files are errors naming the file.
    pub fn open(path: &Path) -> Result<Log> {
        let mut reader = LogReader::open(path)?;
        let mut first = reader.next_message()?.map(|m| (m.channel.clone(), m.log_time_ns, m.data.to_vec()));
        if first.is_some() && !reader.metadata.contains_key(RUN_METADATA) {
            // granlog writes "run" before any message, but a rewritten file
            // (a recovery tool, a merge) may carry it later: look ahead for
            // it, then start again from the top with a fresh reader.
            let mut scan = LogReader::open(path)?;
            while !scan.metadata.contains_key(RUN_METADATA) && scan.next_message()?.is_some() {}
            if let Some(run) = scan.metadata.get(RUN_METADATA).cloned() {
                reader = LogReader::open(path)?;
                first = reader.next_message()?.map(|m| (m.channel.clone(), m.log_time_ns, m.data.to_vec()));
                reader.metadata.entry(RUN_METADATA.to_string()).or_insert(run);
            }
        }
        let foreign = |why: &str| Error::BadLog {
            path: path.to_path_buf(),
            message: format!("not a granlog log: {why}"),
        };
        let Some(raw) = reader.metadata.get(RUN_METADATA) else {
            let outcome = reader.outcome();
            if first.is_none() && outcome.damaged {
                return Err(Error::BadLog {
                    path: path.to_path_buf(),
                    message: format!("corrupt MCAP: {}", outcome.stopped_by.as_deref().unwrap_or("?")),
                });
            }
            if first.is_none() && !outcome.finished {
                return Err(Error::BadLog {
                    path: path.to_path_buf(),
                    message: format!(
                        "truncated before any data: {}",
                        outcome.stopped_by.as_deref().unwrap_or("file ends before its footer")
                    ),
                });
            }
            return Err(foreign("no 'run' metadata record (not written by granlog run?)"));
        };
        let meta = RunMeta::from_map(path, raw)?;
        let mut log = Log { path: path.to_path_buf(), reader, meta, selected: 0xff, pending: None, saw_granlog_channel: false, warned: false, warn: true };
        if let Some((channel, t, data)) = first {
            if let Some(topic) = Topic::from_name(&channel.topic) {
                if let Some(why) = check_channel(topic, &channel.schema_name, &channel.message_encoding) {
                    return Err(Error::BadLog { path: path.to_path_buf(), message: why });
                }
                log.saw_granlog_channel = true;
                log.pending = Some(Stamped { log_time_ns: t, message: decode(path, topic, &data)? });
            }
        }
        Ok(log)
    }

    /// Restricts decoding to `topics`: other messages are skipped undecoded
    /// (the cheap way to read a log with large /particles snapshots).
    pub fn topics(mut self, topics: &[Topic]) -> Log {
        self.selected = topics.iter().fold(0, |m, t| m | t.bit());
        if let Some(p) = &self.pending {
            if self.selected & topic_of(&p.message).bit() == 0 {
                self.pending = None;
            }
        }
        self
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
    pub fn meta(&self) -> &RunMeta {
        &self.meta
    }
    /// How far reading got; final once `next_message` has returned None.
    pub fn outcome(&self) -> &ReadOutcome {
        self.reader.outcome()
    }
    /// All metadata records seen so far ("run_end" is at the end of the file).
    pub fn metadata(&self) -> &BTreeMap<String, BTreeMap<String, String>> {
        &self.reader.metadata
    }
    /// The "run_end" record, once read (after the last message).
    /// A record that does not parse reads as none: the messages before it
    /// are what a reader wants, and the warning at the end names the status.
    pub fn run_end(&self) -> Option<RunEnd> {
        RunEnd::from_map(self.reader.metadata.get(schema::RUN_END_METADATA)?).ok()
    }

    /// The next message of a selected topic, or None at the end. Damage in
    /// the middle of the file is an error; a file that merely ends early (a
    /// killed run) is read to its last complete chunk with a warning.
    pub fn next_message(&mut self) -> Result<Option<Stamped>> {
        if let Some(p) = self.pending.take() {
            return Ok(Some(p));
        }
        loop {
            let selected = self.selected;
            let Some(m) = self.reader.next_message()? else { break };
            let Some(topic) = Topic::from_name(&m.channel.topic) else { continue };
            if let Some(why) = check_channel(topic, &m.channel.schema_name, &m.channel.message_encoding) {
                return Err(Error::BadLog { path: self.path.clone(), message: why });
            }
            self.saw_granlog_channel = true;
            if selected & topic.bit() == 0 {
                continue;
            }
            let (t, data) = (m.log_time_ns, m.data);
            let message = decode(&self.path, topic, data)?;
            return Ok(Some(Stamped { log_time_ns: t, message }));
        }
        self.finish_checks()?;
        Ok(None)
    }

    fn finish_checks(&mut self) -> Result<()> {
        let path = self.path.clone();
        let outcome = self.reader.outcome().clone();
        if outcome.damaged {
            return Err(Error::BadLog {
                path,
                message: format!(
                    "corrupt MCAP after {} messages ({} bytes read): {}",
                    outcome.messages,
                    outcome.bytes_read,
                    outcome.stopped_by.as_deref().unwrap_or("?")
                ),
            });
        }
        if !self.saw_granlog_channel {
            return Err(if outcome.finished {
                Error::BadLog { path, message: "not a granlog log: no granlog topics".into() }
            } else {
                Error::BadLog { path, message: "truncated before any granlog message".into() }
            });
        }
        if !outcome.finished && self.warn && !self.warned {
            self.warned = true;
            eprintln!(
                "granlog: warning: {}: unfinished log ({}); read up to its last complete chunk ({} messages)",
                path.display(),
                outcome.stopped_by.as_deref().unwrap_or("no footer"),
                outcome.messages
            );
        }
        if let Some(end) = self.run_end() {
            if end.status != RunStatus::Complete && self.warn && !self.warned {
                self.warned = true;
                eprintln!("granlog: warning: {}: run ended with status '{}'", path.display(), end.status.name());
            }
        }
        Ok(())
    }

    /// Calls `f` for each selected message, to the end of the log.
    pub fn each(&mut self, mut f: impl FnMut(Stamped) -> Result<()>) -> Result<()> {
        while let Some(m) = self.next_message()? {
            f(m)?;
        }
        Ok(())
    }

    /// Iterator over the messages of one topic, decoded as `T`.
    pub fn stream<T: TopicMessage>(self) -> TopicStream<T> {
        TopicStream { log: self.topics(&[T::TOPIC]), done: false, _t: std::marker::PhantomData }
    }
}

fn topic_of(m: &Message) -> Topic {
    match m {
        Message::Particles(_) => Topic::Particles,
        Message::Wall(_) => Topic::Wall,
        Message::Pressure(_) => Topic::Pressure,
        Message::Density(_) => Topic::Density,
        Message::Interface(_) => Topic::Interface,
        Message::Stats(_) => Topic::Stats,
    }
}

impl Iterator for Log {
    type Item = Result<Stamped>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_message().transpose()
    }
}

/// A schema type with its topic, for [`Log::stream`].
pub trait TopicMessage: Sized {
    const TOPIC: Topic;
    fn from_message(m: Message) -> Option<Self>;
}

macro_rules! topic_message {
    ($t:ident, $v:ident) => {
        impl TopicMessage for v1::$t {
            const TOPIC: Topic = Topic::$v;
            fn from_message(m: Message) -> Option<Self> {
                if let Message::$v(x) = m { Some(x) } else { None }
            }
        }
    };
}
topic_message!(Particles, Particles);
topic_message!(Wall, Wall);
topic_message!(Pressure, Pressure);
topic_message!(Density, Density);
topic_message!(Interface, Interface);
topic_message!(Stats, Stats);

/// The messages of one topic, in log order.
pub struct TopicStream<T> {
    log: Log,
    done: bool,
    _t: std::marker::PhantomData<T>,
}

impl<T> TopicStream<T> {
    pub fn log(&self) -> &Log {
        &self.log
    }
}

impl<T: TopicMessage> Iterator for TopicStream<T> {
    type Item = Result<(u64, T)>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        loop {
            match self.log.next_message() {
                Ok(Some(s)) => {
                    if let Some(x) = T::from_message(s.message) {
                        return Some(Ok((s.log_time_ns, x)));
                    }
                }
                Ok(None) => {
                    self.done = true;
                    return None;
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

/// Path list helper: opens every log, failing on the first bad one.
pub fn open_all(paths: &[PathBuf]) -> Result<Vec<Log>> {
    paths.iter().map(|p| Log::open(p)).collect()
}
