//! granlog-analysis: the analysis wing, which reads logs.
//!
//! [`replay`] reads logs (through `granlog-schema`'s types and reader),
//! [`analysis`] holds the analyzers, [`report`] the tables and figures,
//! [`stats`] the statistics they (and the reproduction's summary) share.
//! Does not depend on `granlog-sim`: a log is analysed from its own
//! contents, whatever the simulator has become since it was written.
#![forbid(unsafe_code)]

use granlog_schema::{self as schema, math};

pub mod analysis;
pub mod error;
pub mod replay;
pub mod report;
pub mod stats;

pub use error::{Error, Result};
