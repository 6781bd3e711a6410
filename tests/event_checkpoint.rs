//! The event engine restored from a snapshot of its state (what an event
//! checkpoint holds) continues bit-identically to the uninterrupted engine.

mod common;
use granlog::event::EventSim;
use granlog::event::snapshot::EngineState;

fn state_bits(sim: &EventSim) -> Vec<u64> {
    let p = &sim.state.particles;
    [&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz].iter().flat_map(|a| a.iter().map(|v| v.to_bits())).chain([sim.state.dissipated_j.to_bits(), sim.state.injected_j.to_bits()]).collect()
}

#[test]
fn a_restored_engine_continues_bit_identically() {
    for (preset, sets) in [("small-cell", vec!["particles.volume_fraction=0.2", "run.duration_s=0.04"]), ("cooling", vec!["run.duration_s=0.006"])] {
        let mut all = vec!["engine.kind=event"];
        all.extend_from_slice(&sets);
        let cfg = common::cfg(preset, &all);
        let (steps, at) = (cfg.steps_total, cfg.steps_total / 2);
        let mut a = EventSim::new(cfg.clone()).unwrap();
        a.advance_to_step(at);
        let bytes = a.snapshot().to_bytes().unwrap();
        let mut b = EventSim::from_snapshot(cfg, EngineState::from_bytes(&bytes).unwrap()).unwrap();
        assert_eq!(state_bits(&a), state_bits(&b));
        for k in at + 1..=steps {
            a.advance_to_step(k);
            b.advance_to_step(k);
            assert_eq!(state_bits(&a), state_bits(&b), "{preset}: differs at observation {k}");
            // Every count of the dynamics; `stale` (superseded predictions
            // popped) is queue bookkeeping, which a restore may change.
            let dynamics = |c: granlog::event::Counts| granlog::event::Counts { stale: 0, ..c };
            assert_eq!(dynamics(a.counts), dynamics(b.counts), "{preset}: counts differ at observation {k}");
        }
        assert!(a.counts.pair_collisions > 1000);
        eprintln!("{preset}: {} snapshot bytes, {} events after the restore, identical", bytes.len(), a.counts.events);
    }
}

use common::reliability::*;
use granlog::record::log_time_ns;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const EVENT: &[&str] = &["--preset", "small-cell", "--engine", "event", "--set", "sampling.flush_interval_s=0.1", "--quiet"];

fn event_run(extra: &[&str]) -> Vec<String> {
    ["run"].iter().chain(EVENT).chain(extra).map(|s| s.to_string()).collect()
}

/// A real event run killed (SIGKILL) after its first checkpoints: its log
/// recovers to a prefix of the uninterrupted run, and the run resumed from
/// its checkpoint continues with the uninterrupted run's messages exactly
/// (/stats.steps_per_wall_s masked, as for the soft engine).
#[test]
fn killed_event_run_recovers_and_resumes_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (full, killed, ckpt, recovered, rest) = (p("full.mcap"), p("killed.mcap"), p("killed.ckpt"), p("recovered.mcap"), p("rest.mcap"));
    let o = Command::new(bin()).args(event_run(&["--duration", "2", "--output", &full])).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));

    let mut child = Command::new(bin())
        .args(event_run(&["--duration", "2", "--output", &killed, "--checkpoint-every", "0.1", "--checkpoint", &ckpt]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !std::path::Path::new(&ckpt).exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no checkpoint written");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run finished before the kill; make it longer");

    let o = granlog(&["recover", "--json", &killed, &recovered]);
    assert!(o.status.success(), "recover: {}", stderr(&o));
    let full_log = read_log(full.as_ref());
    let full_msgs: Vec<Msg> = full_log.messages.iter().map(canonical).collect();
    let rec = read_log(recovered.as_ref());
    assert!(rec.outcome.finished);
    assert_eq!(rec.metadata["run"]["engine"], "event");
    let got: Vec<Msg> = rec.messages.iter().map(canonical).collect();
    assert!(got.len() > 10, "only {} messages recovered", got.len());
    assert_eq!(&full_msgs[..got.len()], &got[..], "recovered messages are not a prefix of the full run");

    let o = granlog(&["run", "--resume", &ckpt, "--duration", "2", "--output", &rest, "--quiet"]);
    assert!(o.status.success(), "resume: {}", stderr(&o));
    let rest = read_log(rest.as_ref());
    let meta = &rest.metadata["run"];
    let step: u64 = meta["resumed_at_step"].parse().unwrap();
    let dt: f64 = meta["dt_s"].parse().unwrap();
    let t_ck = log_time_ns(step as f64 * dt);
    let after: Vec<&Msg> = full_msgs.iter().filter(|m| m.log_time_ns > t_ck).collect();
    let resumed: Vec<Msg> = rest.messages.iter().filter(|m| m.log_time_ns > t_ck).map(canonical).collect();
    eprintln!("killed after {:.3} s, resumed at t = {:.3} s, {} messages after it", t0.elapsed().as_secs_f64(), step as f64 * dt, resumed.len());
    assert!(resumed.len() > 40);
    assert_eq!(after.len(), resumed.len(), "message counts after the checkpoint differ");
    for (k, (a, b)) in after.iter().zip(&resumed).enumerate() {
        assert_eq!(*a, b, "message {k} after the checkpoint differs ({} at {} ns)", a.topic, a.log_time_ns);
    }
}
