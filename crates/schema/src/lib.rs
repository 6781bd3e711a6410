//! granlog-schema: what both wings share, and nothing of either.
//!
//! The log format (prost types generated from schemas/*.proto, the embedded
//! FileDescriptorSets, topic names, [`reader`] for raw MCAP records and
//! [`atomic`] writes), its [`error`] type, and the
//! numerics ([`math`]) used by both the observers and the analyzers.
//! Depends on neither `granlog-sim` nor `granlog-analysis`.
#![forbid(unsafe_code)]

pub mod atomic;
pub mod error;
pub mod math;
pub mod meta;
pub mod reader;
mod schema;

pub use error::{Error, Result};
pub use meta::{RunEnd, RunMetadata};
pub use schema::*;
