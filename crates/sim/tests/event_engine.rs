//! The event-driven hard-sphere engine against exact results and
//! independent references (docs/physics.md §10): the pair's restitution,
//! Carnahan–Starling, energy conservation, determinism, and the TC model in
//! a bed that would otherwise collapse (Haff's law: crates/sim/tests/event_haff.rs).

mod common;
use granlog_sim::config::RunConfig;
use granlog_sim::event::{EventSim, run::run_config};
use granlog_sim::record::MemorySink;
use granlog_schema::v1;

fn event_cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let mut all = vec!["engine.kind=event"];
    all.extend_from_slice(sets);
    common::cfg(preset, &all)
}

fn run_event(cfg: RunConfig) -> MemorySink {
    run_config(cfg, MemorySink::default()).expect("event run").1
}

#[test]
fn pair_restitution_is_exact() {
    for eps in ["0.8", "0.65", "0.95"] {
        let set = format!("contact.restitution={eps}");
        let cfg = event_cfg("pair", &[&set]);
        let eps: f64 = eps.parse().unwrap();
        let steps = cfg.steps_total;
        let mut sim = EventSim::new(cfg).unwrap();
        let p = &sim.state.particles;
        let before = p.vx[0] - p.vx[1];
        sim.advance_to_step(steps);
        let p = &sim.state.particles;
        let after = p.vx[0] - p.vx[1];
        assert_eq!(sim.counts.pair_collisions, 1);
        assert!((after / before + eps).abs() < 1e-14, "eps {eps}: v'/v = {}", after / before);
        // Momentum exactly shared: the centre of mass keeps its velocity.
        assert!((p.vx[0] + p.vx[1]).abs() < 1e-15);
    }
}

fn carnahan_starling(phi: f64) -> f64 {
    (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3)
}

/// Z = P/(n T) from /pressure and /stats, after the first 30% of the run.
fn compressibility(sink: &MemorySink, cfg: &RunConfig) -> f64 {
    let n_density = cfg.n_particles as f64 / cfg.box_m.iter().product::<f64>();
    let stats = common::stats(sink);
    let pressure: Vec<v1::Pressure> = common::decode(sink, "/pressure");
    let skip = pressure.len() * 3 / 10;
    let zs: Vec<f64> = pressure[skip..]
        .iter()
        .map(|p| {
            let s = stats.iter().find(|s| s.step > 0 && (s.time_s - p.time_s).abs() < 1e-12).unwrap();
            let w = p.whole_cell.unwrap();
            (w.xx_pa + w.yy_pa + w.zz_pa) / 3.0 / (n_density * s.temperature_j)
        })
        .collect();
    zs.iter().sum::<f64>() / zs.len() as f64
}

#[test]
fn elastic_gas_follows_carnahan_starling_and_keeps_its_energy() {
    // Tolerance 2.5%: hard spheres carry no soft-contact bias; ≈ 3e4
    // collisions give about 0.5% statistical scatter in Z.
    for (sets, label) in [
        (vec!["run.duration_s=0.02"], "phi = 0.1"),
        (vec!["particles.volume_fraction=0.3", "cell.size_d=[12.0,12.0,12.0]", "run.duration_s=0.004", "sampling.window_s=2e-4"], "phi = 0.3"),
    ] {
        let cfg = event_cfg("elastic", &sets);
        let sink = run_event(cfg.clone());
        let z = compressibility(&sink, &cfg);
        let cs = carnahan_starling(cfg.volume_fraction);
        eprintln!("{label}: Z = {z:.4}, Carnahan–Starling {cs:.4}, deviation {:+.2}%", (z / cs - 1.0) * 100.0);
        assert!((z / cs - 1.0).abs() < 0.025, "{label}: Z = {z}, CS = {cs}");
        let stats = common::stats(&sink);
        let (e0, e1) = (stats[0].kinetic_energy_j, stats.last().unwrap().kinetic_energy_j);
        assert!(stats.last().unwrap().pair_collisions.unwrap() > 5000);
        assert!((e1 / e0 - 1.0).abs() < 1e-10, "{label}: energy drifted by {:e}", e1 / e0 - 1.0);
        assert_eq!(stats.last().unwrap().dissipated_energy_j, 0.0);
    }
}

#[test]
fn same_config_and_seed_give_the_same_log() {
    let cfg = event_cfg("small-cell", &["run.duration_s=0.05", "particles.volume_fraction=0.2"]);
    let a = run_event(cfg.clone());
    let b = run_event(cfg);
    assert_eq!(common::physical_bytes(&a), common::physical_bytes(&b));
    let c = run_event(event_cfg("small-cell", &["run.duration_s=0.05", "particles.volume_fraction=0.2", "run.seed=2"]));
    assert_ne!(common::physical_bytes(&a), common::physical_bytes(&c));
}

#[test]
fn a_bed_that_would_collapse_completes_with_the_tc_model() {
    // 40 spheres falling onto a plate at rest with ε = 0.5 settle into a
    // bed: without the TC model the bouncing spheres collide infinitely
    // often in finite time. With it, the run ends, and the count says the
    // model acted.
    let cfg = event_cfg(
        "small-cell",
        &["cell.size_d=[4.0,4.0,16.4]", "particles.count=40", "drive.amplitude_d=0.0", "contact.restitution=0.5", "engine.tc_time_s=1e-5", "run.duration_s=0.1"],
    );
    let sink = run_event(cfg);
    let last = common::stats(&sink).pop().unwrap();
    assert!((last.time_s - 0.1).abs() < 1e-9);
    let tc = last.tc_elastic_collisions.unwrap();
    eprintln!("TC made {tc} of {} events elastic", last.events.unwrap());
    assert!(tc > 100, "TC acted only {tc} times");
    // The bed has settled: little kinetic energy is left.
    let first = common::stats(&sink)[0].kinetic_energy_j;
    eprintln!("kinetic energy {:.3e} J at the start, {:.3e} J at the end", first, last.kinetic_energy_j);
    assert!(last.kinetic_energy_j < 0.01 * first);
}

#[test]
fn driven_cell_pressure_bins_sum_to_the_whole_cell() {
    let cfg = event_cfg("small-cell", &["run.duration_s=0.1"]);
    let sink = run_event(cfg);
    let pressure: Vec<v1::Pressure> = common::decode(&sink, "/pressure");
    assert!(pressure.len() >= 5);
    for p in &pressure {
        let whole = p.whole_cell.unwrap();
        let contact = p.whole_cell_contact.unwrap();
        assert!(contact.xx_pa > 0.0, "collisions give a positive xx flux");
        let mean_bins = p.pxx_pa.iter().sum::<f64>() / p.pxx_pa.len() as f64;
        assert!((mean_bins / whole.xx_pa - 1.0).abs() < 1e-9, "bins {mean_bins} vs cell {}", whole.xx_pa);
    }
}

/// A sphere dropped on a plate at rest (no gravity): its rebound speed
/// over its approach speed, for the soft or the event engine.
fn plate_rebound(engine: &str, wall_eps: f64) -> f64 {
    let sets = [
        format!("engine.kind={engine}"),
        "contact.restitution=0.8".to_string(),
        format!("contact.wall_restitution={wall_eps}"),
        "particles.count=1".into(),
        "init.placement=drop".into(),
        "drive.amplitude_d=0".into(),
        "gravity.g_m_per_s2=0".into(),
        "run.duration_s=1e-3".into(),
    ];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let cfg = common::cfg("small-cell", &sets);
    if engine == "event" {
        let steps = cfg.steps_total;
        let mut sim = EventSim::new(cfg).unwrap();
        let before = sim.state.particles.vz[0];
        sim.advance_to_step(steps);
        assert_eq!(sim.counts.plate_collisions, 1);
        -sim.state.particles.vz[0] / before
    } else {
        let steps = cfg.steps_total;
        let mut sim = granlog_sim::step::Simulation::new(cfg).unwrap();
        let before = sim.state.particles.vz[0];
        sim.advance(steps);
        -sim.state.particles.vz[0] / before
    }
}

#[test]
fn wall_restitution_applies_to_plates_in_both_engines() {
    for wall_eps in [0.65, 0.9] {
        let soft = plate_rebound("soft", wall_eps);
        let event = plate_rebound("event", wall_eps);
        eprintln!("wall eps {wall_eps}: soft {soft:.6}, event {event:.15}");
        assert!((soft - wall_eps).abs() < 1e-3, "soft: {soft}");
        assert!((event - wall_eps).abs() < 1e-14, "event: {event}");
    }
}

#[test]
fn cooling_gas_loses_to_dissipation_exactly_what_it_loses_in_kinetic_energy() {
    let sink = run_event(event_cfg("cooling", &["run.duration_s=0.012"]));
    let stats = common::stats(&sink);
    let e0 = stats[0].kinetic_energy_j;
    for s in &stats {
        let balance = s.kinetic_energy_j + s.dissipated_energy_j - e0;
        assert!(balance.abs() < 1e-9 * e0, "t = {}: KE + dissipated - KE0 = {balance:e} J", s.time_s);
    }
    let last = stats.last().unwrap();
    eprintln!("KE fell to {:.4} of KE0 by {} s, {} TC-elastic collisions", last.kinetic_energy_j / e0, last.time_s, last.tc_elastic_collisions.unwrap());
    assert!(last.kinetic_energy_j < 0.6 * e0);
}
