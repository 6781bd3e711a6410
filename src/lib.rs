//! granlog: soft-sphere DEM of vibrated granular gases, recorded into MCAP,
//! analysed from the logs alone.
//!
//! The workspace's crates (see ARCHITECTURE.md): `granlog-schema` (the log
//! format, shared numerics), `granlog-sim` (the simulation wing:
//! [`config`] → [`state`] → [`step`] → [`observe`] → [`record`], driven by
//! [`run`]), `granlog-analysis` (the analysis wing: [`replay`], [`analysis`],
//! [`report`]), and this crate, which joins them: the CLI, [`sweep`] and
//! [`bench`]. The member crates' modules are re-exported here under their
//! old paths (`granlog::config`, `granlog::analysis`, ...).
#![deny(unsafe_code)]

pub use granlog_analysis::{analysis, replay, report, stats};
pub use granlog_schema as schema;

/// The numerics under their old path: the schema's fits and numerics beside
/// the analysis wing's statistics (`granlog::math::stats` is [`stats`]).
pub mod math {
    pub use granlog_analysis::stats;
    pub use granlog_schema::math::{fit, numeric};
}
pub use granlog_sim::{checkpoint, config, event, observe, physics, record, run, state, step};

#[forbid(unsafe_code)]
pub mod bench;
#[forbid(unsafe_code)]
pub mod error;
#[doc(hidden)]
#[forbid(unsafe_code)]
pub mod fuzzing;
#[forbid(unsafe_code)]
pub mod live;
#[allow(unsafe_code)]
pub mod os;
#[forbid(unsafe_code)]
pub mod sweep;

pub use error::{Error, Result};
