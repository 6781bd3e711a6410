//! `granlog bench` as scripts use it: the JSON rows, their keys, and the
//! speed-ups. Throughput is a benchmark figure, never asserted here (CI
//! machines vary); only what must hold on any machine is.

mod common;
use std::process::Command;

fn bench_json(args: &[&str]) -> Vec<serde_json::Value> {
    let out = Command::new(common::bin())
        .args(["bench", "--particle-steps", "2e6", "--warmup", "20", "--repeat", "2", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice::<Vec<serde_json::Value>>(&out.stdout).expect("stdout is one JSON array")
}

#[test]
fn thread_counts_give_one_row_each_with_paired_speedups() {
    let rows = bench_json(&["--case", "small-0.08", "--threads", "1", "--threads", "2"]);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["threads"], 1);
    assert_eq!(rows[1]["threads"], 2);
    for row in &rows {
        assert_eq!(row["case"], "small-0.08");
        assert_eq!(row["n_particles"], 1002);
        assert!(row["particle_steps_per_s"].as_f64().unwrap() > 0.0);
        assert_eq!(row["repeats"].as_array().unwrap().len(), 2);
        // Phase times are seconds, with the unit in each key.
        let timings = row["timings"].as_object().expect("timings is an object");
        for phase in ["kick_drift_s", "drive_walls_s", "neighbours_s", "forces_and_kick_s", "observe_s", "record_s"] {
            assert!(timings[phase].as_f64().unwrap() >= 0.0, "{phase} in {timings:?}");
        }
        assert!(timings["forces_and_kick_s"].as_f64().unwrap() > 0.0);
        assert!(timings["forces_and_kick_s"].as_f64().unwrap() <= row["wall_s"].as_f64().unwrap());
    }
    // One back-to-back pair per repeat, and their median.
    assert_eq!(rows[1]["paired_speedups"].as_array().unwrap().len(), 2);
    assert!(rows[1]["speedup"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_ensemble_measures_one_cell_and_n_cells_running_together() {
    let rows = bench_json(&["--case", "small-0.08", "--ensemble", "2"]);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["threads"], 1);
    assert_eq!(rows[1]["threads"], 2);
    assert_eq!(rows[1]["record"], "off, ensemble of 2");
    let (one, two) = (rows[0]["particle_steps_per_s"].as_f64().unwrap(), rows[1]["particle_steps_per_s"].as_f64().unwrap());
    assert!(one > 0.0 && two > 0.0);
    assert!(rows[1]["wall_s"].as_f64().unwrap() > 0.0);
    assert!(rows[1]["speedup"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_empty_ensemble_is_refused_without_a_panic() {
    let out = Command::new(common::bin()).args(["bench", "--case", "small-0.08", "--ensemble", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--ensemble") && !err.contains("panicked"), "{err}");
}

#[test]
fn an_unknown_case_is_refused_by_name() {
    let out = Command::new(common::bin()).args(["bench", "--case", "huge"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("huge"), "{err}");
}
