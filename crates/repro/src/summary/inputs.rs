//! The analyzers' JSON in DIR/collect, read into the analyzers' own result
//! types (granlog-analysis), under the names the summary gives them. A file
//! that is absent or not of its analyzer's shape reads as None; a number the
//! analyzer wrote as null (not finite) reads as NaN, which the summary takes
//! as absent ([`Finite::get`], [`finite_value`]).

use serde::de::DeserializeOwned;
use std::path::Path;

pub(crate) use granlog_analysis::analysis::json::{Finite, finite_value};

/// `analyze maxwell --json`.
pub(crate) type Maxwell = granlog_analysis::analysis::maxwell::MaxwellJson;
/// `analyze lever --json`.
pub(crate) type Lever = granlog_analysis::analysis::coexistence::LeverJson;
/// `analyze coexistence --json`: the pooled values and every run.
pub(crate) type Coexistence = granlog_analysis::analysis::coexistence::CoexistenceReport;
/// One long-cell run of `analyze coexistence --json`.
pub(crate) type CoexistenceRun = granlog_analysis::analysis::coexistence::CoexistenceJson;
/// `analyze phases --json` of one long run as the summary reads it: the
/// breathing mode, the pressure balance and P* with long blocks (Fig. 4).
pub(crate) type Phases = granlog_analysis::analysis::breathing::Fig4;
/// One entry of `analyze sizes --json`.
pub(crate) type SizesEntry = granlog_analysis::analysis::sizes::SizePoint;
/// `analyze correlate --json`.
pub(crate) type Correlation = granlog_analysis::analysis::correlate::Correlation;
/// `analyze work --json`.
pub(crate) type Work = granlog_analysis::analysis::work::Work;

/// DIR/collect/NAME as `T`, or None when absent or not of that shape.
pub(crate) fn read<T: DeserializeOwned>(dir: &Path, name: &str) -> Option<T> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("collect").join(name)).ok()?).ok()
}

/// The binodal `phi_gas`/`phi_liquid` (by name) of an equal-areas result, with its error.
pub(crate) fn binodal(m: &Maxwell, phase: &str) -> Option<(f64, f64)> {
    match phase {
        "phi_gas" => Some((m.phi_gas.get()?, m.phi_gas_err.get()?)),
        "phi_liquid" => Some((m.phi_liquid.get()?, m.phi_liquid_err.get()?)),
        _ => None,
    }
}
