//! granlog-sim: the simulation wing, which writes logs.
//!
//! Data flow: [`config`] → [`state`] → [`step`] → [`observe`] → [`record`],
//! driven by [`run`]; [`checkpoint`] saves and restores a run. Reaches the
//! log format and the shared numerics through `granlog-schema` only.
//! Unsafe code is allowed in [`step`] alone (its SIMD kernels and the
//! chunked sharing of the particle arrays between threads).
#![deny(unsafe_code)]

use granlog_schema::{self as schema, math};

#[forbid(unsafe_code)]
pub mod checkpoint;
#[forbid(unsafe_code)]
pub mod config;
#[forbid(unsafe_code)]
pub mod error;
#[forbid(unsafe_code)]
pub mod event;
#[forbid(unsafe_code)]
pub mod observe;
#[forbid(unsafe_code)]
pub mod physics;
#[forbid(unsafe_code)]
pub mod provenance;
#[forbid(unsafe_code)]
pub mod record;
#[forbid(unsafe_code)]
pub mod run;
#[forbid(unsafe_code)]
pub mod state;
#[allow(unsafe_code)]
pub mod step;

pub use error::{Error, Result};
