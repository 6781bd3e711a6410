//! granlog: soft-sphere DEM of vibrated granular gases, recorded into MCAP,
//! analysed from the logs alone.
//!
//! Data flow, simulation wing: [`config`] → [`state`] → [`step`] →
//! [`observe`] → [`record`], driven by [`run`]. Analysis wing: [`replay`]
//! (reads logs through [`schema`] only), [`analysis`] and [`report`]. [`math`] is shared numerics.

pub mod analysis;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod live;
pub mod math;
pub mod observe;
pub mod physics;
pub mod record;
pub mod replay;
pub mod report;
pub mod run;
pub mod schema;
pub mod state;
pub mod step;
pub mod sweep;

pub use error::{Error, Result};
