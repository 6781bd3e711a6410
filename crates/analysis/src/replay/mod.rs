//! Reading granlog logs. Depends on the log format ([`crate::schema`]) only,
//! never on the simulator: a log written last year stays readable.

pub mod columns;
pub mod embedded;
pub mod info;
pub mod join;
pub mod recover;
pub mod typed;

/// The raw record reader and atomic writes live with the log format in
/// `granlog-schema`, where the simulator's restart-from-log may use them too.
pub use granlog_schema::{atomic, reader};

pub use reader::{ChannelInfo, Damage, LogReader, LogRecord, RawMessage, ReadOutcome};
pub use typed::{Log, Message, RunMeta, Stamped, Topic};
