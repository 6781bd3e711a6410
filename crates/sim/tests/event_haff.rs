//! Homogeneous cooling of inelastic hard spheres against Haff's law, with
//! the event engine (docs/physics.md §10).
//!
//! Haff (J. Fluid Mech. 134, 401 (1983)): T(t) = T0/(1 + t/τ)², with the
//! Enskog cooling rate (Brilliantov & Pöschel, Kinetic Theory of Granular
//! Gases, ch. 6–7) 1/τ = (4/√π)(1 − ε²) φ g0(φ) √(T0/m)/d · (1 + 3a2/16),
//! g0 Carnahan–Starling's contact value and a2 the first Sonine coefficient
//! of the homogeneous cooling state (van Noije & Ernst, Granular Matter 1,
//! 57 (1998)). The collision frequency is Enskog's ω_E = 4√π n d² g0 √(T/m)
//! times (1 − a2/16).
//!
//! Conditions under which that law holds, and which the test asserts:
//! - the box is below the critical length of the shear mode, the first to
//!   go unstable in the homogeneous cooling state (Goldhirsch & Zanetti,
//!   PRL 70, 1619 (1993); Brey, Ruiz-Montero & Cubero, PRE 54, 3664
//!   (1996)): a transverse flow of wavenumber k grows relative to the
//!   thermal speed where ν k² < ζ/2, so L_c = 2π √(2ν/ζ), with ν = η/ρ
//!   (Enskog's shear viscosity) and ζ = 2/τ the cooling rate: L_c ∝
//!   l_mfp/√(1 − ε²);
//! - ε close to 1: inelastic collisions build short-range velocity
//!   correlations that slow the cooling beyond what a2 explains (Kawahara &
//!   Nakanishi, J. Phys. Soc. Jpn. 73, 68 (2004); Soto & Mareschal, PRE 63,
//!   041303 (2001)); they grow with 1 − ε (measured with `haff_scan`:
//!   collisions 0.3 % below Enskog's and T(2τ) 0.6 % above the law at
//!   ε 0.9, 0.07 % and 0.09 % at 0.99; docs/physics.md §10);
//! - the positions start from an equilibrated elastic gas, whose contact
//!   value is Carnahan–Starling's, not from the placement's random
//!   insertion (its pair structure is not the equilibrium one, and the first
//!   collisions come at another rate).
//!
//! The tolerance is statistical: the mean over seeds of each ratio minus 1
//! must be within 3 standard errors of the seeds (which must themselves be
//! small enough for the test to mean something). The runs are deterministic,
//! so the test gives the same answer every time.

mod common;
use common::event_temperature as temperature;
use granlog_sim::config::{Boundary, RunConfig};
use granlog_sim::event::EventSim;
use std::f64::consts::PI;

const EPS: f64 = 0.99;
const SEEDS: u64 = 8;
/// Elastic run before the cooling starts, s (some 25 collisions per sphere).
const EQUILIBRATE_S: f64 = 0.02;

fn g0(phi: f64) -> f64 {
    (1.0 - phi / 2.0) / (1.0 - phi).powi(3)
}

/// First Sonine coefficient of the homogeneous cooling state in 3D (van Noije & Ernst 1998).
fn sonine_a2(eps: f64) -> f64 {
    16.0 * (1.0 - eps) * (1.0 - 2.0 * eps * eps) / (81.0 - 17.0 * eps + 30.0 * eps * eps * (1.0 - eps))
}

/// Critical box length of the shear mode, in d: 2π √(2ν/ζ) with Enskog's
/// η = η0 [1/g0 + 0.8 (4φ) + 0.761 (4φ)² g0], η0 = 1.016 · (5/16) √(mT/π)/d²
/// (Chapman & Cowling), and ζ = (1 − ε²) ω_E/3. T and m cancel.
fn shear_critical_length_d(phi: f64, eps: f64) -> f64 {
    let (g, nd3) = (g0(phi), 6.0 * phi / PI);
    let eta_over_eta0 = 1.0 / g + 0.8 * 4.0 * phi + 0.761 * (4.0 * phi).powi(2) * g;
    // k_c² d² = ζ ρ/(2η) d² = (1 − ε²) (64π/30) (n d³)² g0 / (1.016 η/η0).
    let kc2 = (1.0 - eps * eps) * 64.0 * PI / 30.0 * nd3 * nd3 * g / (1.016 * eta_over_eta0);
    2.0 * PI / kc2.sqrt()
}


/// How a cooling run starts and what it runs with.
#[derive(Clone, Copy)]
struct Setup {
    eps: f64,
    /// Elastic run before the restitution is switched on, s (0: the placement's random insertion).
    equilibrate_s: f64,
    /// `engine.tc_time_s`; 0 turns the TC model off.
    tc_time_s: f64,
}

/// The test's setup: the TC model off (a dilute gas cooling to T0/9 never
/// nears collapse, and Haff's law has no such model).
const TEST: Setup = Setup { eps: EPS, equilibrate_s: EQUILIBRATE_S, tc_time_s: 0.0 };

fn cooling_cfg(seed: u64, eps: f64, tc_time_s: f64) -> RunConfig {
    let (seed, eps, tc) = (format!("run.seed={seed}"), format!("contact.restitution={eps}"), format!("engine.tc_time_s={tc_time_s}"));
    // Long enough for the scan's slowest case (ε 0.99: 2 τ ≈ 0.21 s); the loop stops at 2 τ.
    common::cfg("cooling", &["engine.kind=event", &seed, &eps, &tc, "run.duration_s=0.3"])
}

/// One seed: T(2τ)/T_Haff(2τ), collisions over [0, 2τ] against Enskog's
/// (at the measured T, with the Sonine factor), energy lost per collision
/// against the Sonine-corrected mean, and T(2τ)/T0.
struct Cooled {
    t_ratio: f64,
    rate: f64,
    loss: f64,
    cooled: f64,
}

fn cool(seed: u64, setup: Setup) -> Cooled {
    let eps = setup.eps;
    let mut warm = EventSim::new(cooling_cfg(seed, 1.0, setup.tc_time_s)).unwrap();
    let dt = warm.cfg.dt_s;
    let k0 = (setup.equilibrate_s / dt).round() as u64;
    warm.advance_to_step(k0);
    let cfg = cooling_cfg(seed, eps, setup.tc_time_s);
    let (phi, m, d, n) = (cfg.volume_fraction, cfg.mass_kg, cfg.diameter_m, cfg.n_particles as f64);
    let mut sim = EventSim::from_state(cfg, warm.state.clone()).unwrap();
    let a2 = sonine_a2(eps);
    let t0 = temperature(&sim);
    let tau = 1.0 / ((4.0 / PI.sqrt()) * (1.0 - eps * eps) * phi * g0(phi) * (t0 / m).sqrt() / d * (1.0 + 3.0 * a2 / 16.0));
    let nd = 6.0 * phi / (PI * d.powi(3));
    let (start, c0, e0) = (sim.time_s(), sim.counts.pair_collisions, sim.state.dissipated_j);
    let (mut expected, mut loss_expected, mut t_prev, mut time_prev, mut c_prev) = (0.0, 0.0, t0, start, c0);
    let every = ((tau / dt) as u64 / 100).max(1);
    let mut k = k0;
    while sim.time_s() - start < 2.0 * tau - 0.5 * every as f64 * dt {
        k += every;
        sim.advance_to_step(k);
        let tk = temperature(&sim);
        let t_mid = 0.5 * (t_prev + tk);
        let omega = 4.0 * PI.sqrt() * nd * d * d * g0(phi) * (t_mid / m).sqrt() * (1.0 - a2 / 16.0);
        expected += 0.5 * n * omega * (sim.time_s() - time_prev);
        let dc = sim.counts.pair_collisions - c_prev;
        loss_expected += dc as f64 * (1.0 - eps * eps) * t_mid * (1.0 + 3.0 * a2 / 16.0) / (1.0 - a2 / 16.0);
        (t_prev, time_prev, c_prev) = (tk, sim.time_s(), sim.counts.pair_collisions);
    }
    let t = sim.time_s() - start;
    let haff = t0 / (1.0 + t / tau).powi(2);
    Cooled {
        t_ratio: t_prev / haff,
        rate: (c_prev - c0) as f64 / expected,
        loss: (sim.state.dissipated_j - e0) / loss_expected,
        cooled: t_prev / t0,
    }
}

/// Mean and standard error over seeds.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

/// Mean ± standard error over `seeds` of each ratio minus 1, printed.
fn report(label: &str, runs: &[Cooled]) -> [(f64, f64); 3] {
    type Pick = fn(&Cooled) -> f64;
    let picks: [(&str, Pick); 3] =
        [("T(2 tau)/T_Haff", |c| c.t_ratio), ("collisions/Enskog's", |c| c.rate), ("loss per collision/(1 - eps^2) T", |c| c.loss)];
    picks.map(|(name, pick)| {
        let (m, se) = mean_se(&runs.iter().map(pick).collect::<Vec<_>>());
        eprintln!("{label}, {} seeds: {name} - 1 = {:+.4} +- {se:.4}", runs.len(), m - 1.0);
        (m - 1.0, se)
    })
}

/// The scan behind docs/physics.md §10's table (not run by default):
/// `HAFF_EPS=0.9 HAFF_SEEDS=24 HAFF_EQUILIBRATE_S=0.05 HAFF_TC_S=0 cargo test
/// --release --test event_haff -- --ignored --nocapture`.
#[test]
#[ignore = "a scan for the docs, minutes of CPU"]
fn haff_scan() {
    let var = |k: &str, d: f64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let setup = Setup { eps: var("HAFF_EPS", EPS), equilibrate_s: var("HAFF_EQUILIBRATE_S", EQUILIBRATE_S), tc_time_s: var("HAFF_TC_S", 0.0) };
    let seeds = var("HAFF_SEEDS", SEEDS as f64) as u64;
    let runs: Vec<Cooled> = (1..=seeds).map(|s| cool(s, setup)).collect();
    let cfg = cooling_cfg(1, setup.eps, 0.0);
    let l = cfg.box_m[0] / cfg.diameter_m / shear_critical_length_d(cfg.volume_fraction, setup.eps);
    report(&format!("eps {}, equilibrated {} s, tc {} s, L/L_c {l:.2}", setup.eps, setup.equilibrate_s, setup.tc_time_s), &runs);
}

#[test]
fn homogeneous_cooling_follows_haffs_law() {
    let cfg = cooling_cfg(1, EPS, 0.0);
    // A free cooling gas: a periodic box, no gravity, no plates.
    assert!(cfg.boundaries.iter().all(|b| *b == Boundary::Periodic) && cfg.gravity_m_per_s2 == 0.0, "{:?}", cfg.boundaries);
    let l_d = cfg.box_m[0] / cfg.diameter_m;
    let l_c = shear_critical_length_d(cfg.volume_fraction, EPS);
    assert!(l_d < 0.5 * l_c, "box {l_d:.1} d against the shear mode's critical length {l_c:.1} d");
    let runs: Vec<Cooled> = (1..=SEEDS).map(|s| cool(s, TEST)).collect();
    for (k, (dev, se)) in report(&format!("eps {EPS}, box {l_d:.1} d (L_c {l_c:.1} d)"), &runs).into_iter().enumerate() {
        assert!(se < 0.005, "ratio {k}: the seeds scatter too much ({se}) for a test");
        assert!(dev.abs() <= 3.0 * se, "ratio {k}: {dev:+.4} +- {se:.4} from 1");
    }
    // It did cool: Haff's law gives T0/9 at 2 τ.
    assert!(runs.iter().all(|c| c.cooled < 0.12), "{:?}", runs.iter().map(|c| c.cooled).collect::<Vec<_>>());
}
