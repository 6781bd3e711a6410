//! Helpers shared by the integration tests, in one module: each test file
//! declares `mod common;` and uses what it needs.
//!
//! - here: the granlog binary (`bin`, `granlog`), and in-memory runs of the
//!   library (`cfg`, `run_memory`, `decode`, `stats`), which are
//!   crates/sim/tests/common's;
//! - `reliability`: real runs of the binary read back from their logs (the
//!   kill, checkpoint, bad-input and fuzz tests);
//! - `sweeps`: sweep specs and directories (the tests/sweep_*.rs files);
//! - `synthetic`: synthetic logs with known answers (the tests/analysis_*.rs
//!   files), crates/analysis/tests/common's, as is `assert_sorted_keys`.
#![allow(dead_code)]

pub mod reliability;
pub mod sweeps;

// The in-memory runs and the event engine's temperature are granlog-sim's
// test helpers, written once there.
#[path = "../../crates/sim/tests/common/mod.rs"]
mod sim;
#[allow(unused_imports)]
pub use sim::*;

// The synthetic logs and the key-order check are granlog-analysis's test
// helpers, written once there.
#[path = "../../crates/analysis/tests/common/mod.rs"]
mod analysis;
#[allow(unused_imports)]
pub use analysis::{assert_sorted_keys, synthetic};

/// The granlog binary built for these tests (the only place that names it).
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_granlog")
}

/// Runs the granlog binary with `args` and waits for it.
pub fn granlog(args: &[&str]) -> std::process::Output {
    std::process::Command::new(bin()).args(args).output().expect("run granlog")
}
