//! The event engine never lets two spheres overlap or a sphere pass a
//! plate or wall (checked at every observation), and its cooling gas
//! collides as often as Enskog's collision frequency says. A missed
//! collision conserves energy, so only these checks can see one.

mod common;
use common::event_temperature as temperature;
use granlog_sim::config::RunConfig;
use granlog_sim::event::EventSim;
use granlog_sim::event::check::Violations;
use std::f64::consts::PI;

fn event_cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let mut all = vec!["engine.kind=event"];
    all.extend_from_slice(sets);
    common::cfg(preset, &all)
}

/// Runs `cfg` observation by observation, checking the invariants at each;
/// returns the sum of violations and the engine at the end.
fn checked_run(cfg: RunConfig) -> (Violations, u64, EventSim) {
    let steps = cfg.steps_total;
    let mut sim = EventSim::new(cfg).unwrap();
    let mut all = sim.violations();
    for k in 1..=steps {
        sim.advance_to_step(k);
        let v = sim.violations();
        all.overlaps += v.overlaps;
        all.outside += v.outside;
        all.worst_overlap_d = all.worst_overlap_d.max(v.worst_overlap_d);
        all.worst_outside_d = all.worst_outside_d.max(v.worst_outside_d);
    }
    (all, steps, sim)
}

fn assert_clean(label: &str, cfg: RunConfig) {
    let (v, steps, sim) = checked_run(cfg);
    eprintln!("{label}: {steps} observations, {} pair collisions, {v:?}", sim.counts.pair_collisions);
    assert!(sim.counts.pair_collisions > 1000, "{label}: too few collisions to test");
    assert!(v.is_clean(), "{label}: {v:?}");
}

#[test]
fn cooling_gas_never_overlaps() {
    assert_clean("cooling", event_cfg("cooling", &["run.duration_s=0.024"]));
}

#[test]
fn elastic_gas_never_overlaps() {
    assert_clean("elastic", event_cfg("elastic", &[]));
}

#[test]
fn vibrated_small_cell_never_overlaps_nor_leaves_the_plates() {
    assert_clean("small cell phi 0.2", event_cfg("small-cell", &["particles.volume_fraction=0.2", "run.duration_s=0.05"]));
}

fn g0(phi: f64) -> f64 {
    (1.0 - phi / 2.0) / (1.0 - phi).powi(3)
}


/// Collision count and dissipation of `cfg`'s run against Enskog, in
/// `parts` equal spans of time: per span, (collisions / Enskog's
/// ½ N ω_E dt summed at the measured T, energy lost / (1 − ε²) T per
/// collision), with ω_E = 4 √π n d² g0(φ) √(T/m) and (1 − ε²) T a
/// Maxwellian's mean of ½ μ (1 − ε²) v_n² over collisions.
fn enskog_census(cfg: RunConfig, parts: u64) -> Vec<(f64, f64, u64)> {
    let n = cfg.n_particles as f64;
    let phi = n * PI / 6.0 * cfg.diameter_m.powi(3) / cfg.box_m.iter().product::<f64>();
    let (eps, m, d) = (cfg.restitution, cfg.mass_kg, cfg.diameter_m);
    let number_density = 6.0 * phi / (PI * d.powi(3));
    let steps = cfg.steps_total;
    let mut sim = EventSim::new(cfg).unwrap();
    let (mut t_prev, mut c_prev, mut e_prev, mut time_prev) = (temperature(&sim), 0u64, 0.0, 0.0);
    let mut out = Vec::new();
    let (mut expected, mut collisions, mut lost, mut lost_expected) = (0.0, 0u64, 0.0, 0.0);
    for k in 1..=steps {
        sim.advance_to_step(k);
        let (tk, time) = (temperature(&sim), sim.time_s());
        let t_mid = 0.5 * (t_prev + tk);
        let dc = sim.counts.pair_collisions - c_prev;
        let omega_e = 4.0 * PI.sqrt() * number_density * d * d * g0(phi) * (t_mid / m).sqrt();
        expected += 0.5 * n * omega_e * (time - time_prev);
        collisions += dc;
        lost += sim.state.dissipated_j - e_prev;
        lost_expected += dc as f64 * (1.0 - eps * eps) * t_mid;
        (t_prev, c_prev, e_prev, time_prev) = (tk, sim.counts.pair_collisions, sim.state.dissipated_j, time);
        if k % (steps / parts) == 0 {
            out.push((collisions as f64 / expected, if eps < 1.0 { lost / lost_expected } else { 1.0 }, collisions));
            (expected, collisions, lost, lost_expected) = (0.0, 0, 0.0, 0.0);
        }
    }
    out
}

/// The elastic gas is in equilibrium, where Enskog's frequency with the
/// Carnahan–Starling contact value is exact to ≈ 0.2% at φ 0.1: a missed
/// or spurious collision shows here. Tolerance 2%: ≈ 7e4 collisions,
/// correlated, scatter by ≈ 0.5%.
#[test]
fn elastic_gas_collides_at_the_enskog_frequency() {
    let census = enskog_census(event_cfg("elastic", &["run.duration_s=0.05"]), 1);
    let (rate, _, collisions) = census[0];
    eprintln!("elastic: {collisions} collisions, {rate:.4} of Enskog's");
    assert!((rate - 1.0).abs() < 0.02, "collision frequency {rate} of Enskog's");
}

/// The cooling gas starts as the elastic one (Maxwellian, uncorrelated);
/// its loss per collision is (1 − ε²) T throughout, and in the first
/// quarter of 2 τ it collides within 2% of Enskog's frequency (measured
/// 1.3% low, later quarters 1-2% low). Not a flow field: at the thermal T
/// (cell means removed) the census is the same to 0.1%; short-range
/// velocity correlations of inelastic collisions are the likely reason
/// (docs/physics.md §10): Haff's law's assumption failing, not the engine.
#[test]
fn cooling_gas_collides_at_the_enskog_frequency_until_correlations_build() {
    // Four seeds, each in four quarters of 2 τ, summed per quarter.
    let mut sum = [(0.0, 0.0, 0u64); 4];
    for seed in 1..=4 {
        let seed = format!("run.seed={seed}");
        for (k, (rate, per, c)) in enskog_census(event_cfg("cooling", &["run.duration_s=0.024", &seed]), 4).into_iter().enumerate() {
            sum[k] = (sum[k].0 + rate * c as f64, sum[k].1 + per * c as f64, sum[k].2 + c);
        }
    }
    let census: Vec<(f64, f64)> = sum.iter().map(|&(r, p, c)| (r / c as f64, p / c as f64)).collect();
    for (k, ((rate, per), s)) in census.iter().zip(sum).enumerate() {
        eprintln!("quarter {k}: {} collisions, {rate:.4} of Enskog's; energy lost per collision {per:.4} of (1 - eps^2) T", s.2);
    }
    // Tolerances: ≈ 2.7e4 collisions in the first quarter give ≈ 0.7%.
    assert!((census[0].0 - 1.0).abs() < 0.02, "first quarter: frequency {} of Enskog's", census[0].0);
    assert!((census[0].1 - 1.0).abs() < 0.02, "first quarter: energy per collision {} of (1 - eps^2) T", census[0].1);
}
