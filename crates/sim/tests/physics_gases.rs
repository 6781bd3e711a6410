//! Many-particle physics against independent references (docs/physics.md §4):
//! Haff's law for homogeneous cooling and the Carnahan–Starling equation of
//! state for elastic spheres.

mod common;
use granlog_schema::v1;
use std::f64::consts::PI;

fn g0(phi: f64) -> f64 {
    (1.0 - phi / 2.0) / (1.0 - phi).powi(3)
}

/// Haff's law T0/(1 + t/τ)² averaged over [t1, t2].
fn haff_window_mean(t0: f64, tau: f64, t1: f64, t2: f64) -> f64 {
    t0 * tau * (1.0 / (1.0 + t1 / tau) - 1.0 / (1.0 + t2 / tau)) / (t2 - t1)
}

#[test]
fn cooling_follows_haffs_law_to_two_haff_times() {
    // Tolerance 5%: Haff's law with the Enskog g0 neglects the
    // non-Gaussian a2 correction (< 1% at ε = 0.9); soft spheres cool slower
    // by O(t_c / t_free) (+5% at 2τ with t_c = 5 µs, so the preset uses 2.5 µs);
    // N ≈ 1000 gives ≈ 1% noise between seeds.
    let cfg = common::cfg("cooling", &["run.duration_s=0.024"]);
    let (phi, eps, m, d) = (cfg.volume_fraction, cfg.raw.contact.restitution, cfg.mass_kg, cfg.diameter_m);
    let sink = common::run_memory(cfg);
    let stats = common::stats(&sink);
    let t0 = stats[0].temperature_j;
    let tau = 1.0 / ((4.0 / PI.sqrt()) * (1.0 - eps * eps) * phi * g0(phi) * (t0 / m).sqrt() / d);
    eprintln!("T0 = {t0:.4e} J, tau = {:.3} ms, {} samples", tau * 1e3, stats.len());
    assert!(stats.len() >= 20, "too few /stats samples");
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for w in stats.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if b.time_s > 2.0 * tau {
            break;
        }
        let expect = haff_window_mean(t0, tau, a.time_s, b.time_s);
        let rel = b.temperature_j / expect - 1.0;
        worst = worst.max(rel.abs());
        checked += 1;
        eprintln!("t/tau = {:.2}: T/T_Haff - 1 = {rel:+.4}", b.time_s / tau);
    }
    assert!(checked >= 15, "only {checked} windows before 2 tau");
    // The gas must really have cooled, or the comparison says nothing.
    let last = stats.iter().rev().find(|s| s.time_s <= 2.0 * tau).unwrap();
    assert!(last.temperature_j < 0.2 * t0, "T fell only to {:.3} T0", last.temperature_j / t0);
    assert!(worst < 0.05, "Haff's law violated by {:.1}%", worst * 100.0);
}

/// Z = P/(n T) of the elastic gas, averaged after the first 30% of the run.
fn compressibility(sets: &[&str]) -> (f64, f64) {
    let cfg = common::cfg("elastic", sets);
    let n_density = cfg.n_particles as f64 / (cfg.box_m.iter().product::<f64>());
    let phi = cfg.volume_fraction;
    let sink = common::run_memory(cfg);
    let stats = common::stats(&sink);
    let pressure: Vec<v1::Pressure> = common::decode(&sink, "/pressure");
    let skip = pressure.len() * 3 / 10;
    let mut zs = Vec::new();
    for p in &pressure[skip..] {
        let s = stats.iter().find(|s| s.step > 0 && (s.time_s - p.time_s).abs() < 1e-12).unwrap();
        let w = p.whole_cell.unwrap();
        let p_iso = (w.xx_pa + w.yy_pa + w.zz_pa) / 3.0;
        zs.push(p_iso / (n_density * s.temperature_j));
    }
    let z = zs.iter().sum::<f64>() / zs.len() as f64;
    (phi, z)
}

fn carnahan_starling(phi: f64) -> f64 {
    (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3)
}

#[test]
fn elastic_spheres_follow_carnahan_starling() {
    // Tolerance 4%. Expected deviations: statistical ≈ 0.5% (about
    // 1e4 collisions), soft-sphere bias O(t_c / t_free) ≈ 1% (t_c ≪ t_free).
    for (sets, label) in [
        (vec![], "phi = 0.1"),
        (vec!["particles.volume_fraction=0.3", "cell.size_d=[12.0,12.0,12.0]", "contact.contact_time_s=1e-6", "run.duration_s=0.004", "sampling.window_s=2e-4"], "phi = 0.3"),
    ] {
        let (phi, z) = compressibility(&sets);
        let cs = carnahan_starling(phi);
        eprintln!("{label}: Z = {z:.4}, Carnahan–Starling {cs:.4}, deviation {:+.2}%", (z / cs - 1.0) * 100.0);
        assert!((z / cs - 1.0).abs() < 0.04, "{label}: Z = {z}, CS = {cs}");
    }
}
