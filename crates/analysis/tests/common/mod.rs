//! Helpers shared by granlog-analysis's integration tests (the root
//! harness's tests/common/mod.rs includes this file too, so each helper is
//! written once): `synthetic`, logs with known answers; `spline`, the
//! calibrations' known curves.
#![allow(dead_code)]

pub mod spline;
pub mod synthetic;

/// `v` serialised directly and through a `serde_json::Value` (whose map
/// sorts its keys) give the same text: its fields are declared in the sorted
/// order of their keys at every level, as `granlog_analysis::analysis::json`
/// asks, so its `--json` output has the key order the analyzers' files always had.
pub fn assert_sorted_keys<T: serde::Serialize>(v: &T) {
    let direct = serde_json::to_string_pretty(v).unwrap();
    let via_map = serde_json::to_string_pretty(&serde_json::to_value(v).unwrap()).unwrap();
    assert_eq!(direct, via_map);
}
