//! Restitution of single contacts against the configured ε (docs/physics.md §2):
//! the Schwager–Pöschel inversion must hold for pair and plate contacts.
//! Tolerance 1e-3; the residual is the O(dt) error of detecting
//! the end of a contact on a grid of t_c/50.

mod common;
use granlog_sim::step::Simulation;

fn run_until(sim: &mut Simulation, t_end: f64) {
    while sim.time_s() < t_end {
        sim.step();
    }
}

fn pair_restitution(eps: f64) -> f64 {
    let e = format!("contact.restitution={eps}");
    let cfg = common::cfg("pair", &[&e]);
    let dur = cfg.steps_total as f64 * cfg.dt_s;
    let mut sim = Simulation::new(cfg).unwrap();
    let p = sim.state.particles.in_id_order();
    let before = p.vx[0] - p.vx[1];
    run_until(&mut sim, dur);
    let p = sim.state.particles.in_id_order();
    assert_eq!(sim.totals.pair_contacts_directed, 0, "still in contact at the end");
    -(p.vx[0] - p.vx[1]) / before
}

fn plate_restitution(eps: f64) -> f64 {
    let e = format!("contact.restitution={eps}");
    let cfg = common::cfg(
        "small-cell",
        &[&e, "particles.count=1", "init.placement=drop", "drive.amplitude_d=0", "gravity.g_m_per_s2=0", "run.duration_s=1e-3"],
    );
    let mut sim = Simulation::new(cfg).unwrap();
    let before = sim.state.particles.vz[0];
    assert!(before < 0.0);
    run_until(&mut sim, 1e-3);
    -sim.state.particles.vz[0] / before
}

#[test]
fn pair_contacts_have_the_configured_restitution() {
    for eps in [0.65, 0.8, 0.95] {
        let got = pair_restitution(eps);
        eprintln!("pair  eps = {eps}: measured {got:.6} (error {:+.2e})", got - eps);
        assert!((got - eps).abs() < 1e-3, "pair eps {eps}: measured {got}");
    }
}

#[test]
fn plate_contacts_have_the_configured_restitution() {
    for eps in [0.65, 0.8, 0.95] {
        let got = plate_restitution(eps);
        eprintln!("plate eps = {eps}: measured {got:.6} (error {:+.2e})", got - eps);
        assert!((got - eps).abs() < 1e-3, "plate eps {eps}: measured {got}");
    }
}

#[test]
fn the_pair_preset_collides_exactly_once_with_stats_before_and_after() {
    let sink = common::run_memory(common::cfg("pair", &[]));
    let stats = common::stats(&sink);
    assert!(stats.len() >= 10);
    // Kinetic energy drops once, by the factor ε², and is constant elsewhere.
    let ke: Vec<f64> = stats.iter().map(|s| s.kinetic_energy_j + s.elastic_energy_j).collect();
    let drops = ke.windows(2).filter(|w| w[1] < w[0] * (1.0 - 1e-6)).count();
    assert!((1..=2).contains(&drops), "energy dropped in {drops} windows: {ke:?}");
    let ratio = ke.last().unwrap() / ke[0];
    assert!((ratio - 0.64).abs() < 2e-3, "KE ratio {ratio}");
    assert!(stats.iter().filter(|s| s.kinetic_energy_j > 0.99 * ke[0]).count() >= 3, "samples before");
    assert!(stats.iter().filter(|s| s.kinetic_energy_j < 0.65 * ke[0]).count() >= 3, "samples after");
}
