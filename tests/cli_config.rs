//! `granlog presets`, `granlog config` and `granlog run` as a user types them.

mod common;
use common::granlog;

#[test]
fn presets_lists_every_preset() {
    let out = granlog(&["presets"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for p in ["small-cell", "long-cell", "cooling", "elastic", "pair"] {
        assert!(text.contains(p), "{p} missing");
    }
}

#[test]
fn config_output_is_accepted_back_unchanged_for_every_preset() {
    let dir = tempfile::tempdir().unwrap();
    for p in granlog::config::PRESETS {
        let out = granlog(&["config", "--preset", p.name, "--set", "run.seed=7"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let file = dir.path().join(format!("{}.toml", p.name));
        std::fs::write(&file, &out.stdout).unwrap();
        let again = granlog(&["config", "--config", file.to_str().unwrap()]);
        assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
        assert_eq!(again.stdout, out.stdout, "{}: config did not round-trip", p.name);
    }
}

#[test]
fn set_works_on_nested_and_exclusive_keys() {
    let out = granlog(&[
        "config", "--preset", "small-cell", "--json",
        "--set", "particles.count=500",
        "--set", "cell.size_d=[30.0, 20.0, 16.4]",
        "--set", "init.placement=slab",
        "--set", "contact.max_overlap_fraction=0.01",
        "--set", "contact.reference_speed_m_per_s=1.0",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["config"]["particles"]["count"], 500);
    assert!(v["config"]["particles"].get("volume_fraction").is_none());
    assert_eq!(v["config"]["cell"]["size_d"][0], 30.0);
    assert_eq!(v["config"]["init"]["placement"], "slab");
    assert!(v["config"]["contact"].get("contact_time_s").is_none());
    assert_eq!(v["derived"]["n_particles"], 500.0);
}

#[test]
fn a_short_file_of_differences_merges_onto_its_preset() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(&file, "preset = \"long-cell\"\n[particles]\ncount = 1000\n[drive]\namplitude_d = 2.5\n").unwrap();
    let out = granlog(&["config", "--json", "--config", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["config"]["cell"]["size_d"][0], 460.0);
    assert_eq!(v["config"]["drive"]["amplitude_d"], 2.5);
    assert_eq!(v["derived"]["n_particles"], 1000.0);
}

#[test]
fn invalid_values_exit_2_naming_the_key_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.mcap");
    let out_s = out_path.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "contact.restitution=1.2"], "contact.restitution"),
        (&["--set", "contact.restitution=0"], "contact.restitution"),
        (&["--set", "particles.volume_fraction=0.7"], "particles.volume_fraction"),
        (&["--set", "cell.size_d=[0.5, 20.0, 16.4]"], "cell.size_d[0]"),
        (&["--set", "integration.steps_per_contact=3"], "integration.steps_per_contact"),
        (&["--set", "particles.colour=3"], "colour"),
        (&["--set", "run.threads=0"], "run.threads"),
    ];
    for (sets, key) in cases {
        let mut args = vec!["run", "--preset", "small-cell", "--quiet", "--output", out_s];
        args.extend_from_slice(sets);
        let out = granlog(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
        assert!(err.contains(key), "{sets:?}: message does not name {key}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out_path.exists(), "{sets:?} wrote a file");
    }
    let out = granlog(&["run", "--preset", "no-such", "--output", out_s]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown preset 'no-such'"));
}

#[test]
fn an_existing_log_is_never_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.mcap");
    std::fs::write(&path, b"precious").unwrap();
    let args = ["run", "--preset", "pair", "--quiet", "--output", path.to_str().unwrap()];
    let out = granlog(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(std::fs::read(&path).unwrap(), b"precious");
    let mut forced = args.to_vec();
    forced.push("--force");
    let out = granlog(&forced);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_ne!(std::fs::read(&path).unwrap(), b"precious");
}

#[test]
fn run_json_summary_has_the_promised_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pair.mcap");
    let out = granlog(&["run", "--preset", "pair", "--quiet", "--json", "--output", path.to_str().unwrap()]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["n_particles", "steps", "sim_time_s", "wall_time_s", "particle_steps_per_s", "output"] {
        assert!(v.get(key).is_some(), "{key} missing from {v}");
    }
    assert_eq!(v["n_particles"], 2);
    let info = granlog(&["info", "--json", path.to_str().unwrap()]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["status"], "complete");
    assert_eq!(info["metadata"]["run"]["preset"], "pair");
}

#[test]
fn an_unstable_run_exits_3_and_leaves_a_finished_log() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("boom.mcap");
    let out = granlog(&[
        "run", "--preset", "pair", "--quiet", "--output", path.to_str().unwrap(),
        "--set", "init.pair_speed_m_per_s=200", "--set", "contact.contact_time_s=1e-4",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("overlap") && err.contains("instability"), "{err}");
    let info = granlog(&["info", "--json", path.to_str().unwrap()]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["finished"], true);
    assert_eq!(info["status"], "unstable");
}
