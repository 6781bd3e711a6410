//! Reading granlog logs. Depends on the log format ([`crate::schema`]) only,
//! never on the simulator: a log written last year stays readable.

pub mod atomic;
pub mod info;
pub mod reader;
pub mod recover;
pub mod typed;

pub use reader::{ChannelInfo, Damage, LogReader, LogRecord, RawMessage, ReadOutcome};
pub use typed::{Log, Message, RunMeta, Stamped, Topic};
