//! `sweep status`: complete vs missing, broken, stale and running outputs,
//! the `--array=` list of what to run again, and resubmission commands that
//! map sweep indices back to (chunk OFFSET, array id).

mod common;
use common::sweeps::*;

#[test]
fn status_lists_missing_and_broken_in_array_syntax() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "st", "volume_fraction = [0.01, 0.015, 0.02]\nseeds = 2");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &["--max-array-size", "4"]);
    let d = dir.to_str().unwrap();
    let m = manifest(&dir);
    let out = |i: usize| dir.join(m["tasks"][i]["output"].as_str().unwrap());

    // Nothing ran yet: all 6 missing.
    let o = granlog(&["sweep", "status", d]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).0.contains("--array=0-5"), "{:?}", text(&o));

    for i in [0, 1, 2, 4] {
        ok(granlog(&["sweep", "task", d, "--index", &i.to_string(), "--quiet"]));
    }
    // 1: truncated (a copy cut short), 2: a complete log of another task
    // (seed and density differ), 3 and 5: never ran.
    let full = std::fs::read(out(1)).unwrap();
    std::fs::write(out(1), &full[..full.len() * 2 / 3]).unwrap();
    std::fs::copy(out(4), out(2)).unwrap();

    let o = granlog(&["sweep", "status", d]);
    assert_eq!(o.status.code(), Some(1), "incomplete sweep exits non-zero");
    let (stdout, stderr) = text(&o);
    assert!(stdout.contains("--array=1-3,5"), "{stdout}");
    assert!(stderr.contains("--array=1-3,5"), "{stderr}");
    assert!(stdout.contains("broken"), "{stdout}");
    assert!(stdout.contains("stale"), "{stdout}");

    let o = granlog(&["sweep", "status", d, "--json"]);
    let st: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(st["complete"], 2);
    assert_eq!(st["rerun"], serde_json::json!([1, 2, 3, 5]));
    assert_eq!(st["counts"]["broken"], 1);
    assert_eq!(st["counts"]["stale"], 1);
    assert_eq!(st["counts"]["missing"], 2);
    let states: Vec<&str> = st["per_task"].as_array().unwrap().iter().map(|t| t["state"].as_str().unwrap()).collect();
    assert_eq!(states, ["complete", "broken", "stale", "missing", "complete", "missing"]);
    assert!(st["per_task"][2]["reason"].as_str().unwrap().contains("run.seed") || st["per_task"][2]["reason"].as_str().unwrap().contains("particles.volume_fraction"));
    // Chunks of 4: indices 1-3 are ids 1-3 of OFFSET 0; index 5 is id 1 of OFFSET 4.
    let resub: Vec<&str> = st["resubmit"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!(resub.len(), 2, "{resub:?}");
    assert!(resub[0].contains("--array=1-3 ") && resub[0].contains("OFFSET=0 "), "{}", resub[0]);
    assert!(resub[1].contains("--array=1 ") && resub[1].contains("OFFSET=4 "), "{}", resub[1]);

    // The local pool reruns exactly those, then status is clean.
    let o = ok(granlog(&["sweep", "run", d, "--jobs", "2", "--quiet", "--json"]));
    let r: serde_json::Value = serde_json::from_str(&o).unwrap();
    assert_eq!(r["ran"], serde_json::json!([1, 2, 3, 5]));
    assert_eq!(r["already_complete"], serde_json::json!([0, 4]));
    ok(granlog(&["sweep", "status", d]));
}

#[test]
fn live_temporary_files_count_as_running_dead_ones_as_missing() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "lv", "volume_fraction = [0.01, 0.02, 0.03]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let m = manifest(&dir);
    let name = |i: usize| std::path::Path::new(m["tasks"][i]["output"].as_str().unwrap()).file_name().unwrap().to_string_lossy().into_owned();
    let host = granlog::sweep::check::host_tag();
    // Task 0: written by this (live) test process; task 1: by a pid that does
    // not exist on this host; task 2: a Slurm job, fresh.
    std::fs::write(dir.join("runs").join(format!(".{}.{host}-{}.tmp", name(0), std::process::id())), b"x").unwrap();
    std::fs::write(dir.join("runs").join(format!(".{}.{host}-{}.tmp", name(1), u32::MAX)), b"x").unwrap();
    std::fs::write(dir.join("runs").join(format!(".{}.slurm42-7.tmp", name(2))), b"x").unwrap();
    let o = granlog(&["sweep", "status", d, "--json"]);
    let st: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(st["running"], serde_json::json!([0, 2]));
    assert_eq!(st["array"], "1");
    // With a zero staleness window every temporary file is dead.
    let o = granlog(&["sweep", "status", d, "--json", "--stale-after", "0"]);
    let st: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(st["array"], "0-2", "{st}");
}
