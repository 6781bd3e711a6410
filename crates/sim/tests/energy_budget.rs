//! Energy budget of a driven run, from /stats alone: the energy the plates
//! injected minus the energy dissipated in contacts equals the change of the
//! particles' energy, kinetic + gravitational + elastic (overlaps).
//!
//! The simulator integrates the powers with one rectangle per step, using
//! the predicted velocities its dashpots see, while the energies are exact
//! functions of the state; the two differ by the integrator's local error,
//! O(dt²) per contact relative to its energy, so the budget residual relative
//! to the energy throughput (injected + dissipated) shrinks with dt. The test
//! checks the residual is small at the default 50 steps per contact and that
//! halving dt shrinks it about 4× (measured: 5.6e-4 → 1.4e-4; a missing or
//! double-counted power term would not shrink at all, a first-order error
//! only 2×). Tolerance: 1e-3 at 50 steps per contact, and < 0.4× on halving.

use granlog_sim::config;
use granlog_sim::record::MemorySink;
use granlog_schema::v1;
use prost::Message;

fn residuals(steps_per_contact: f64) -> (f64, f64) {
    let sets: Vec<String> = [
        "contact.contact_time_s=1e-4",
        "particles.volume_fraction=0.04",
        "run.duration_s=0.1",
        "sampling.snapshot_interval_s=0",
        "sampling.wall_interval_s=0",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("integration.steps_per_contact={steps_per_contact}")])
    .collect();
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    let (_, sink) = granlog_sim::run::run_config(cfg, MemorySink::default()).unwrap();
    let stats: Vec<v1::Stats> =
        sink.messages.iter().filter(|m| m.topic == "/stats").map(|m| v1::Stats::decode(&m.data[..]).unwrap()).collect();
    assert!(stats.len() >= 6);
    let e = |s: &v1::Stats| s.kinetic_energy_j + s.potential_energy_j + s.elastic_energy_j;
    let e0 = e(&stats[0]);
    let mut worst = 0.0f64;
    let mut throughput = 0.0f64;
    for s in &stats[1..] {
        let residual = (e(s) - e0) - (s.injected_energy_j - s.dissipated_energy_j);
        let scale = s.injected_energy_j + s.dissipated_energy_j;
        assert!(scale > 0.0);
        worst = worst.max(residual.abs() / scale);
        throughput = scale;
    }
    eprintln!("steps_per_contact {steps_per_contact}: worst |residual| / (injected + dissipated) = {worst:.3e} (throughput {throughput:.3e} J)");
    (worst, throughput)
}

#[test]
fn injected_minus_dissipated_is_the_energy_change() {
    let (coarse, _) = residuals(50.0);
    let (fine, _) = residuals(100.0);
    assert!(coarse < 1e-3, "energy budget residual {coarse:.3e} of the throughput at 50 steps per contact");
    assert!(fine < 0.4 * coarse, "residual does not shrink with dt: {coarse:.3e} -> {fine:.3e}");
}
