//! A run that goes numerically unstable stops with exit code 3 and leaves a
//! finished, readable log whose run_end says why.

mod common;
use granlog::config;
use granlog::record::{MemorySink, Recorder};
use granlog::observe::Observer;
use granlog::step::Simulation;
use granlog::run;
use granlog_sim::Error;
use common::reliability::*;
use std::time::Duration;

#[test]
fn excessive_overlap_exits_3_with_a_finished_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u.mcap").display().to_string();
    // Contacts 50× softer than the preset's: the head-on pair overlaps by
    // more than 0.2 d, after some windows have been recorded.
    let o = granlog(&["run", "--preset", "pair", "--set", "contact.contact_time_s=1e-3", "--output", &out, "--quiet"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("numerical instability") && err.contains("overlap"), "{err}");
    assert!(err.contains("finished and readable"), "{err}");

    let o = granlog(&["info", "--json", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["finished"], true);
    assert_eq!(info["status"], "unstable");
    let log = read_log(out.as_ref());
    assert!(log.outcome.finished);
    let end = &log.metadata["run_end"];
    assert!(end["error"].contains("overlap"), "{end:?}");
    let steps: u64 = end["steps"].parse().unwrap();
    let st = stats(&log);
    assert!(st.len() >= 3, "only {} /stats before the failure", st.len());
    assert!(st.last().unwrap().step <= steps);
}

/// An infinite y position handed in with the state: the run checks every
/// position and velocity before its first step.
#[test]
fn a_non_finite_position_is_caught() {
    let sets = ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.04", "run.duration_s=0.01"].map(String::from);
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    let mut sim = Simulation::new(cfg.clone()).unwrap();
    sim.state.particles.y[7] = f64::INFINITY;
    let rec = Recorder::new(MemorySink::default(), run::default_channels(&cfg), Duration::from_secs(2)).unwrap();
    let Err(e) = run::run_with(sim, rec, &mut |_, _, _| {}, &mut run::NoHooks) else { panic!("an infinite position must stop the run") };
    assert!(matches!(e, Error::Unstable { step: 0, .. }), "{e}");
    assert!(e.to_string().contains("non-finite"), "{e}");
}

/// During a run, the observations catch a state that went non-finite. A
/// step moves a position to a non-finite value only through a non-finite
/// velocity, which stays non-finite, so each observation tests the kinetic
/// energy and the sum of z only (`observe::kinetic_sums`).
#[test]
fn an_observation_catches_a_state_gone_non_finite() {
    let sets = ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.04", "run.duration_s=0.01"].map(String::from);
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    for (slot, value) in [(3, f64::INFINITY), (5, f64::NAN), (4, f64::NEG_INFINITY), (3, 1e300)] {
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        let mut obs = Observer::new(&sim);
        assert!(obs.observe(&sim), "the initial state is finite");
        let p = &mut sim.state.particles;
        [&mut p.vx, &mut p.vy, &mut p.vz][slot - 3][9] = value;
        sim.advance(cfg.observe_every_steps);
        let p = &sim.state.particles;
        let moved = [&p.x, &p.y, &p.z].iter().any(|c| c.iter().any(|v| !v.is_finite())) || value == 1e300;
        assert!(moved, "velocity {value} in slot {slot}: a position should have followed it");
        assert!(!obs.observe(&sim), "velocity {value} in slot {slot} not caught");
    }
}

#[test]
fn non_finite_state_is_caught_and_the_log_finished() {
    let sets = ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.04", "run.duration_s=0.01"].map(String::from);
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    let mut sim = Simulation::new(cfg.clone()).unwrap();
    // A NaN velocity far from any contact: only the non-finite check can see it.
    sim.state.particles.vx[7] = f64::NAN;
    let rec = Recorder::new(MemorySink::default(), run::default_channels(&cfg), Duration::from_secs(2)).unwrap();
    let mut sink_out = None;
    let err = match run::run_with(sim, rec, &mut |_, _, _| {}, &mut run::NoHooks) {
        Ok((_, s)) => {
            sink_out = Some(s);
            None
        }
        Err(e) => Some(e),
    };
    let e = err.expect("a NaN velocity must stop the run");
    assert!(matches!(e, Error::Unstable { .. }), "{e}");
    assert!(e.to_string().contains("non-finite"), "{e}");
    // The CLI's exit code for it.
    assert_eq!(granlog::Error::from(e).exit_code(), 3);
    assert!(sink_out.is_none());
}

#[test]
fn non_finite_run_leaves_finished_log_on_disk() {
    // Same, through an MCAP sink: the log must be finished with status unstable.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.mcap");
    let sets = ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.04", "run.duration_s=0.01"].map(String::from);
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    let mut sim = Simulation::new(cfg.clone()).unwrap();
    sim.state.particles.vz[3] = f64::INFINITY;
    let sink = granlog::record::McapSink::create(&path, false).unwrap();
    let rec = Recorder::new(sink, run::default_channels(&cfg), Duration::from_secs(2)).unwrap();
    let e = run::run(sim, rec, &mut |_, _, _| {}).err().expect("unstable");
    assert_eq!(granlog::Error::from(e).exit_code(), 3);
    let log = read_log(&path);
    assert!(log.outcome.finished);
    assert_eq!(log.metadata["run_end"]["status"], "unstable");
    granlog::replay::info::info(&path).expect("info reads the unstable log");
}

/// The overlap limit is a setting: the soft pair that stops at the default
/// 0.2 d runs to its end with `integration.abort_overlap_d = 0.5`, and
/// `run --json` counts the contact-steps it spent past 0.1 d and 0.2 d.
#[test]
fn the_overlap_limit_is_a_setting_and_deep_contacts_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("soft.mcap").display().to_string();
    let o = granlog(&[
        "run", "--preset", "pair", "--set", "contact.contact_time_s=1e-3", "--set", "integration.abort_overlap_d=0.5",
        "--output", &out, "--quiet", "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (a, b) = (r["contact_steps_past_0p1_d"].as_u64().unwrap(), r["contact_steps_past_0p2_d"].as_u64().unwrap());
    let max = r["max_overlap_d"].as_f64().unwrap();
    assert!(max > 0.2 && max < 0.5, "{r}");
    assert!(a > b && b > 0, "{r}");
    // The same counts, window by window, in /stats.
    let st = stats(&read_log(out.as_ref()));
    assert_eq!(st.iter().map(|s| s.contact_steps_past_0p1_d).sum::<u64>(), a);
    assert_eq!(st.iter().map(|s| s.contact_steps_past_0p2_d).sum::<u64>(), b);
    // Out of range: a named error, exit 2.
    let o = granlog(&["run", "--preset", "pair", "--set", "integration.abort_overlap_d=0.9", "--output", &out, "--force", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("integration.abort_overlap_d"), "{}", stderr(&o));
}
