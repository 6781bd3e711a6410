//! granlog-repro: the paper's reproduction on top of granlog-sweep.
//!
//! `reproduce` turns a protocol (reproduction/protocols/NAME.toml) into a
//! sweep spec; `collect` tabulates a sweep's logs and runs the analyzer
//! pipeline of each group's role through [`analyzers::Analyzers`];
//! `summary` builds the typed [`summary::Summary`] from the analyzers'
//! results, and `report`/`figures` render REPORT.md, REPRODUCTION.md and
//! the figures from it; `refine` chooses the EOS densities to add. The log
//! files and the analyzers' JSON are the only interface between the
//! stages. The simulator is reached only through [`Simulator`], which the
//! binary implements: this crate does not depend on granlog-sim
//! (.ci/steps/05-crate-graph.sh checks it).
#![forbid(unsafe_code)]

pub mod analyzers;
pub mod collect;
pub mod figures;
#[cfg(test)]
mod json_compare_tests;
pub mod refine;
pub mod report;
pub mod reproduce;
mod simulator;
pub mod summary;

pub mod error;
pub use simulator::{Presets, Simulator, TaskSettings};

use granlog_sweep::{check, manifest, slurm, status};
