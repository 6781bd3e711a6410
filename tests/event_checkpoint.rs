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
            assert_eq!(a.counts, b.counts, "{preset}: counts differ at observation {k}");
        }
        assert!(a.counts.pair_collisions > 1000);
        eprintln!("{preset}: {} snapshot bytes, {} events after the restore, identical", bytes.len(), a.counts.events);
    }
}
