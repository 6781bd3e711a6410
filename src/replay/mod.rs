//! Reading granlog logs. Depends on the log format ([`crate::schema`]) only,
//! never on the simulator: a log written last year stays readable.

pub mod info;
pub mod reader;
pub mod typed;

pub use reader::{ChannelInfo, LogReader, RawMessage, ReadOutcome};
pub use typed::{Log, Message, RunMeta, Stamped, Topic};
