//! The analyzers' JSON that collect keeps in DIR/collect reads into the
//! analyzers' own result types, for every committed reproduction (written
//! by several granlog versions), and the newest files write back to the
//! same bytes.

use granlog_analysis::analysis::breathing::Fig4;
use granlog_analysis::analysis::coexistence::{CoexistenceJson, CoexistenceReport, LeverJson};
use granlog_analysis::analysis::compare::Comparison;
use granlog_analysis::analysis::correlate::Correlation;
use granlog_analysis::analysis::maxwell::MaxwellJson;
use granlog_analysis::analysis::sizes::SizePoint;
use granlog_analysis::analysis::work::Work;
use granlog_repro::collect::{Collected, KEPT_WHOLE};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

#[path = "../src/json_compare_tests.rs"]
mod json_compare_tests;

fn reproductions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reproduction")
}

/// Reads `path` as `T`, and returns it written back as its analyzer writes
/// it: pretty, with the keys sorted where `sorted` (`analyze sizes`), else
/// in field order.
fn read_as<T: DeserializeOwned + Serialize>(path: &Path, sorted: bool) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let t: T = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if sorted { granlog_analysis::analysis::json::to_string_pretty_sorted(&t) } else { serde_json::to_string_pretty(&t) }.unwrap()
}

/// Each analyzer JSON file of collect/ read as its type; the written-back
/// text, by file.
fn read_all(name: &str) -> Vec<(PathBuf, String)> {
    let dir = reproductions().join(name).join("collect");
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let Some(stem) = file.strip_suffix(".json") else { continue };
        let kind = stem.split('-').next().unwrap();
        let back = match kind {
            "maxwell" => read_as::<MaxwellJson>(&path, false),
            "coexistence" => read_as::<CoexistenceReport>(&path, false),
            "lever" => read_as::<LeverJson>(&path, false),
            "compare" => read_as::<Comparison>(&path, false),
            "corr" => read_as::<Correlation>(&path, false),
            "work" => read_as::<Work>(&path, false),
            "sizes" => read_as::<Vec<SizePoint>>(&path, true),
            "phases" => read_as::<Fig4>(&path, true),
            // collect's own tables, not an analyzer's.
            "analysis" | "collected" | "runs" => continue,
            other => panic!("{}: no analyzer type for {other}", path.display()),
        };
        out.push((path, back));
    }
    assert!(!out.is_empty(), "no analyzer JSON in {}", dir.display());
    out
}

#[test]
fn every_committed_analyzer_file_reads_into_its_type() {
    for name in ["quick", "standard", "paper-amplitudes"] {
        read_all(name);
    }
}

/// The collect/ files a step kept whole from an earlier collect because
/// all its logs are gone (collected.json's message says so): written by an
/// older granlog, they may lack keys added since.
fn kept_whole(name: &str) -> Vec<PathBuf> {
    let dir = reproductions().join(name);
    let c: Collected = serde_json::from_str(&std::fs::read_to_string(dir.join("collect/collected.json")).unwrap()).unwrap();
    c.steps
        .into_iter()
        .filter(|s| s.message.as_deref().is_some_and(|m| m.starts_with(KEPT_WHOLE)))
        .filter_map(|s| s.stdout_file.map(|f| dir.join(f)))
        .collect()
}

#[test]
fn files_of_this_granlog_write_back_to_the_same_bytes() {
    // paper-amplitudes was collected by this granlog's analyzers (phases
    // JSON aside: it carries the blocks, which the summary does not read),
    // but for the files kept whole from an earlier collect: those read back
    // to the same values, less keys added since (null in the type).
    let kept = kept_whole("paper-amplitudes");
    for (path, back) in read_all("paper-amplitudes") {
        if path.file_name().unwrap().to_string_lossy().starts_with("phases-") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if kept.iter().any(|k| k.canonicalize().ok() == path.canonicalize().ok()) {
            let (a, mut b): (serde_json::Value, serde_json::Value) = (serde_json::from_str(&text).unwrap(), serde_json::from_str(&back).unwrap());
            json_compare_tests::drop_added_nulls(&a, &mut b);
            assert!(a == b, "{}: kept from an earlier collect, and does not read back to its values", path.display());
            continue;
        }
        let first = back.lines().zip(text.lines()).position(|(a, b)| a != b);
        let line = |s: &str, i: Option<usize>| i.and_then(|i| s.lines().nth(i)).unwrap_or("").to_string();
        assert!(back.trim_end() == text.trim_end(), "{}: line {first:?}: {:?} written back, {:?} in the file", path.display(), line(&back, first), line(&text, first));
    }
}

#[test]
fn older_keys_and_missing_numbers_read_as_the_glossarys() {
    let r: CoexistenceJson = serde_json::from_str(r#"{"path": "a.mcap", "separated": true, "p_star": 17.2, "p_star_err": 0.1, "phi_mean": null}"#).unwrap();
    assert_eq!((r.p_star_pa.get(), r.p_star_err_pa.get(), r.phi_mean.get()), (Some(17.2), Some(0.1), None));
    assert_eq!(r.p_xx_pa.get(), None, "a key an older granlog did not write is absent");
    let s: SizePoint = serde_json::from_str(r#"{"l_d": 40.0, "point": {"v": 10.0, "phi": 0.1, "p": 12.0, "p_err": 0.2, "n_runs": 2}, "rel_to_largest": 0.0, "rel_to_largest_err": null}"#).unwrap();
    assert_eq!((s.point.p, s.point.p_err), (12.0, 0.2));
    assert!(s.rel_to_largest_err.is_nan());
    let m: MaxwellJson = serde_json::from_str(r#"{"p_ea_pa": 17.0, "p_ea_err_pa": 0.03, "linear_p_coex_err": 0.02, "suggest": [{"phi": 0.02, "v": 50.0, "expected_p_coex_err": 0.01}]}"#).unwrap();
    assert_eq!(m.linear_p_ea_err_pa, Some(Some(0.02)));
    assert_eq!(m.suggest.unwrap()[0].expected_p_coex_err, 0.01);
    assert_eq!(m.phi_gas.get(), None);
}
