//! Long-cell analyzers on synthetic logs with known answers: tanh density
//! profiles (coexistence, lever rule) and a pressure signal that leads the
//! interface by a known lag (correlation).

use granlog::analysis::coexistence::{coexistence, lever, lever_runs};
use granlog::analysis::correlate::{correlate, correlate_series};
use granlog::analysis::long::{LongOptions, read_long};
use granlog::math::numeric::Normal;
use granlog::record::{McapSink, Sink};
use granlog::schema::v1;
use prost::Message;
use std::collections::BTreeMap;
use std::path::Path;

mod common;
use common::synthetic::{hashed_normal, D, Detail, P_STAR, PHI_G, PHI_L, Profile, Start, Synthetic, WIDTH_D, WINDOW, ar1, write_long};

fn opts() -> LongOptions {
    LongOptions { skip: Some(0.0), ..LongOptions::default() }
}

#[test]
fn coexistence_recovers_tanh_binodals_and_interface() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tanh.mcap");
    // Interface jittering ±2 d about 80 d in a 200 d cell, constant pressure.
    let s = Synthetic {
        length_d: 200.0,
        phi_mean: 0.09,
        windows: 60,
        signal: Box::new(|k| (80.0 + 2.0 * (k as f64 * 0.7).sin(), P_STAR)),
        profile: None,
        detail: Detail::Full,
    };
    write_long(&path, &s);
    let r = read_long(&path, &opts()).unwrap();
    let c = coexistence(&r, 5.0);
    eprintln!("{:#?}", serde_json::to_value(&c).unwrap());
    assert_eq!(c.windows, 60);
    assert!((c.phi_liquid_tanh.value - PHI_L).abs() < 1e-3 && (c.phi_gas_tanh.value - PHI_G).abs() < 1e-3);
    // Plateaus lie ≥ 10 d (2.5 w) from x0: within tanh's tail, 1 − tanh(2.5) ≈ 1.3% of the jump.
    assert!((c.phi_liquid_plateau.value - PHI_L).abs() < 0.01 * (PHI_L - PHI_G));
    assert!((c.phi_gas_plateau.value - PHI_G).abs() < 0.01 * (PHI_L - PHI_G));
    let truth: Vec<f64> = (0..60).map(|k| (80.0 + 2.0 * (k as f64 * 0.7).sin()) * D).collect();
    let x0_m = granlog::math::stats::mean(&truth);
    let sd = granlog::math::stats::std_dev(&truth);
    assert!((c.interface_mean_m - x0_m).abs() < 0.01 * D, "{} vs {x0_m}", c.interface_mean_m);
    assert!((c.interface_std_m - sd).abs() < 0.02 * sd, "std {} vs {sd}", c.interface_std_m);
    assert!((c.f_liquid.value - x0_m / (200.0 * D)).abs() < 1e-4);
    assert!((c.p_star.value - P_STAR).abs() < 1e-9);
    assert!(c.pxx_max_rel_dev < 1e-12);
}

#[test]
fn lever_rule_extrapolates_to_the_binodals() {
    let dir = tempfile::tempdir().unwrap();
    let length = 200.0;
    let mut pts = Vec::new();
    for (i, phi) in [0.05, 0.08, 0.11, 0.14].iter().enumerate() {
        let path = dir.path().join(format!("lever{i}.mcap"));
        let f = (phi - PHI_G) / (PHI_L - PHI_G);
        let x0 = f * length;
        let s = Synthetic {
            length_d: length,
            phi_mean: *phi,
            windows: 20,
            signal: Box::new(move |k| (x0 + 0.5 * (k as f64).cos(), P_STAR)),
            profile: None,
            detail: Detail::Full,
        };
        write_long(&path, &s);
        let r = read_long(&path, &opts()).unwrap();
        pts.push((r.meta.volume_fraction, coexistence(&r, 5.0).f_liquid));
    }
    let l = lever(&pts).unwrap();
    eprintln!("{:#?}", serde_json::to_value(&l).unwrap());
    assert!((l.phi_gas - PHI_G).abs() < 1e-3, "phi_g {}", l.phi_gas);
    assert!((l.phi_liquid - PHI_L).abs() < 1e-3, "phi_l {}", l.phi_liquid);
    assert!(l.fit.r_squared > 0.9999);
    assert!(l.points.iter().all(|p| p.residual.abs() < 2e-3));
}

#[test]
fn lever_rule_needs_two_densities() {
    let e = granlog::analysis::coexistence::Estimate { value: 0.5, err: 0.01 };
    assert!(lever(&[(0.08, e), (0.08, e)]).is_err());
}

#[test]
fn correlation_finds_a_known_lag() {
    let x = ar1(3000, 0.8, Start::Zero, &mut Normal::new(7));
    let mut rng = Normal::new(8);
    // y(t) = −x(t − 5) + noise: anticorrelated, displacement 5 samples after pressure.
    let y: Vec<f64> = (0..x.len()).map(|t| if t >= 5 { -x[t - 5] } else { 0.0 } + 0.3 * rng.sample()).collect();
    let c = correlate_series(&x, &y, 0.01, 40).unwrap();
    assert!((c.peak_lag_s - 0.05).abs() < 1e-12, "lag {}", c.peak_lag_s);
    assert!(c.peak < -0.9, "peak {}", c.peak);
    // AR(1) with a = 0.8: τ_int = ½ + a/(1 − a) = 4.5 samples.
    assert!((c.tau_pressure_s / 0.01 - 4.5).abs() < 1.0, "tau {}", c.tau_pressure_s);
}

#[test]
fn correlation_on_a_log_with_the_interface_lagging_pressure() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("corr.mcap");
    let s = ar1(400, 0.8, Start::Zero, &mut Normal::new(11));
    let s2 = s.clone();
    let syn = Synthetic {
        length_d: 200.0,
        phi_mean: 0.09,
        windows: 400,
        // Liquid grows (interface moves to higher x) 3 windows after a pressure rise.
        signal: Box::new(move |k| (80.0 + 1.5 * if k >= 3 { s2[k - 3] } else { 0.0 }, P_STAR + 0.5 * s[k])),
        profile: None,
        detail: Detail::Full,
    };
    write_long(&path, &syn);
    let r = read_long(&path, &opts()).unwrap();
    let c = correlate(&r, Some(20.0 * WINDOW)).unwrap();
    assert!((c.peak_lag_s - 3.0 * WINDOW).abs() < 1e-9, "lag {} s", c.peak_lag_s);
    assert!(c.peak > 0.95, "peak {}", c.peak);
}

#[test]
fn run_metadata_after_the_messages_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late_meta.mcap");
    let mut sink = McapSink::create(&path, true).unwrap();
    let cp = sink.add_channel("/pressure", "granlog.v1.Pressure").unwrap();
    let mut buf = Vec::new();
    for k in 1..=3u64 {
        buf.clear();
        v1::Pressure { time_s: k as f64 * WINDOW, window_s: WINDOW, p_pa: k as f64, ..Default::default() }.encode(&mut buf).unwrap();
        sink.write(cp, 0, k * 16_666_667, &buf).unwrap();
    }
    let mut meta = BTreeMap::new();
    for (k, v) in [
        ("format_version", "1"),
        ("n_particles", "10"),
        ("diameter_m", "0.00061"),
        ("mass_kg", "2.97e-7"),
        ("box_m", "0.01,0.01,0.01"),
        ("boundaries", "periodic,periodic,plates"),
        ("volume_fraction", "0.01"),
        ("window_s", "0.016666666666666666"),
    ] {
        meta.insert(k.to_string(), v.to_string());
    }
    sink.metadata("run", &meta).unwrap();
    sink.finish().unwrap();
    let log = granlog::replay::Log::open(&path).unwrap();
    assert_eq!(log.meta().n_particles, 10);
    let p: Vec<f64> = log.stream::<v1::Pressure>().map(|r| r.unwrap().1.p_pa).collect();
    assert_eq!(p, vec![1.0, 2.0, 3.0]);
}

fn long_log(dir: &Path, name: &str, phi_mean: f64, windows: usize, x0: f64, profile: Option<Profile>) -> std::path::PathBuf {
    let path = dir.join(name);
    let s = Synthetic { length_d: 200.0, phi_mean, windows, signal: Box::new(move |k| (x0 + 0.5 * (k as f64).cos(), P_STAR)), profile, detail: Detail::Full };
    write_long(&path, &s);
    path
}

/// A weak density step: one clean interface, but liquid and gas only 20% apart.
fn weak_step() -> Option<Profile> {
    Some(Box::new(|_, x| 0.12 * (1.0 - 0.1 * ((x - 100.0) / WIDTH_D).tanh())))
}

/// Every other window has a liquid layer at each end wall (two interfaces).
fn two_layers_half_the_time() -> Option<Profile> {
    Some(Box::new(|k, x| {
        let tanh = |c: f64, s: f64| 0.5 * (PHI_L + PHI_G) - 0.5 * (PHI_L - PHI_G) * (s * (x - c) / WIDTH_D).tanh();
        if k % 2 == 0 { tanh(60.0, 1.0) } else { tanh(30.0, 1.0).max(tanh(170.0, -1.0)) }
    }))
}

#[test]
fn runs_are_classified_separated_or_homogeneous() {
    let dir = tempfile::tempdir().unwrap();
    let sep = long_log(dir.path(), "sep.mcap", 0.09, 40, 80.0, None);
    let weak = long_log(dir.path(), "weak.mcap", 0.12, 40, 100.0, weak_step());
    let broken = long_log(dir.path(), "broken.mcap", 0.07, 40, 60.0, two_layers_half_the_time());
    let c = |p: &Path| coexistence(&read_long(p, &opts()).unwrap(), 5.0);
    let (cs, cw, cb) = (c(&sep), c(&weak), c(&broken));
    eprintln!("sep: {}\nweak: {}\nbroken: {}", cs.classification_reason, cw.classification_reason, cb.classification_reason);
    assert!(cs.separated && cs.single_interface_fraction == 1.0, "{}", cs.classification_reason);
    // Plateaus ≥ 10 d from x0: φ_l/φ_g within 2% of 0.2/0.02.
    assert!((cs.plateau_contrast / (PHI_L / PHI_G) - 1.0).abs() < 0.02, "{}", cs.plateau_contrast);
    assert!(!cw.separated && cw.single_interface_fraction == 1.0);
    assert!(cw.plateau_contrast > 1.1 && cw.plateau_contrast < 1.3, "{}", cw.plateau_contrast);
    assert!(cw.classification_reason.starts_with("homogeneous: plateau contrast"), "{}", cw.classification_reason);
    assert!(!cb.separated && (cb.single_interface_fraction - 0.5).abs() < 1e-12, "{}", cb.single_interface_fraction);
    // Half the windows have two interfaces: neither layout is steady.
    assert!(cb.classification_reason.contains("windows with 2 interfaces (L-G-L) (< 0.70)"), "{}", cb.classification_reason);
    let j = serde_json::to_value(&cw).unwrap();
    for k in ["separated", "classification_reason", "single_interface_fraction", "plateau_contrast"] {
        assert!(j.get(k).is_some(), "{k}");
    }

    // The CLI pools only the separated run, lists the others, and takes the thresholds as options.
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["analyze", "coexistence", "--skip", "0", "--json"];
        let paths = [sep.to_str().unwrap(), weak.to_str().unwrap(), broken.to_str().unwrap()];
        args.extend(paths);
        args.extend(extra);
        let o = std::process::Command::new(common::bin()).args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let v = run(&[]);
    assert_eq!(v["pooled"]["runs"], 1);
    let ex = v["pooled"]["excluded_runs"].as_array().unwrap();
    assert_eq!(ex.len(), 2);
    assert!(ex[0]["path"].as_str().unwrap().ends_with("weak.mcap") && ex[0]["reason"].as_str().unwrap().contains("contrast"));
    assert!((ex[1]["phi_mean"].as_f64().unwrap() - 0.07).abs() < 1e-12);
    assert!((v["pooled"]["phi_liquid_tanh"].as_f64().unwrap() - cs.phi_liquid_tanh.value).abs() < 1e-12);
    let v = run(&["--min-contrast", "1.1", "--min-interface-fraction", "0.4"]);
    assert_eq!(v["pooled"]["runs"], 3);
    assert_eq!(v["runs"][1]["separated"], true);
}

#[test]
fn lever_pools_only_separated_runs_and_needs_three() {
    let dir = tempfile::tempdir().unwrap();
    let mut cs = Vec::new();
    for (i, phi) in [0.05, 0.08, 0.11].iter().enumerate() {
        let x0 = (phi - PHI_G) / (PHI_L - PHI_G) * 200.0;
        let p = long_log(dir.path(), &format!("l{i}.mcap"), *phi, 20, x0, None);
        cs.push(coexistence(&read_long(&p, &opts()).unwrap(), 5.0));
    }
    let w = long_log(dir.path(), "weak.mcap", 0.12, 20, 100.0, weak_step());
    cs.push(coexistence(&read_long(&w, &opts()).unwrap(), 5.0));
    let l = lever_runs(&cs).unwrap();
    let j = serde_json::to_value(&l).unwrap();
    common::assert_sorted_keys(&l);
    let report = granlog::analysis::coexistence::CoexistenceReport::new(&cs);
    common::assert_sorted_keys(&report);
    // Pooled again from the runs' JSON (a report merged from two collects):
    // the same report, excluded run and all.
    let again = granlog::analysis::coexistence::CoexistenceReport::merged(report.runs.clone());
    assert_eq!(serde_json::to_string(&again).unwrap(), serde_json::to_string(&report).unwrap());
    assert_eq!(report.pooled.excluded_runs.len(), 1);
    eprintln!("{j:#}");
    assert_eq!(j["n_runs"], 3);
    assert!(l.weighted && l.chi2_per_dof.is_finite());
    assert!((l.phi_gas - PHI_G).abs() < 1e-3 && (l.phi_liquid - PHI_L).abs() < 1e-3, "{} {}", l.phi_gas, l.phi_liquid);
    assert!(l.phi_gas_err.is_finite() && l.phi_liquid_err.is_finite());
    assert_eq!(j["excluded_runs"].as_array().unwrap().len(), 1);
    assert!(j["excluded_runs"][0]["reason"].as_str().unwrap().contains("homogeneous"));
    for k in ["r_squared", "chi2_per_dof", "phi_gas_err", "phi_liquid_err", "points"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    // Two separated and one homogeneous: refused, saying how many were separated.
    let e = lever_runs(&cs[1..]).unwrap_err().to_string();
    assert!(e.contains("at least 3 separated runs, got 2 separated of 3") && e.contains("weak.mcap"), "{e}");
    let mut args = vec!["analyze".to_string(), "lever".into(), "--skip".into(), "0".into()];
    args.extend(cs[1..].iter().map(|c| c.path.clone()));
    let o = std::process::Command::new(common::bin()).args(&args).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("got 2 separated of 3"));
}

#[test]
fn lever_fit_is_weighted_by_the_f_l_errors() {
    use granlog::analysis::coexistence::Estimate;
    let f = |phi: f64| (phi - PHI_G) / (PHI_L - PHI_G);
    // Three precise points on the line and one far off it with a large error.
    let mut pts: Vec<(f64, Estimate)> = [0.05, 0.08, 0.11].iter().map(|&p| (p, Estimate { value: f(p), err: 1e-3 })).collect();
    pts.push((0.14, Estimate { value: f(0.14) + 0.1, err: 1.0 }));
    let l = lever(&pts).unwrap();
    assert!(l.weighted);
    assert!((l.phi_gas - PHI_G).abs() < 1e-4 && (l.phi_liquid - PHI_L).abs() < 1e-3, "{} {}", l.phi_gas, l.phi_liquid);
    // χ² = (0.1/1)² over 2 dof.
    assert!((l.chi2_per_dof - 0.005).abs() < 5e-4, "{}", l.chi2_per_dof);
    // Unweighted (one error missing), the outlier pulls the fit off.
    pts[0].1.err = f64::NAN;
    let u = lever(&pts).unwrap();
    assert!(!u.weighted && u.chi2_per_dof.is_nan());
    assert!((u.phi_gas - PHI_G).abs() > 2e-3, "{}", u.phi_gas);
}

/// A homogeneous cell: uniform φ = 0.12 with 10% bin-to-bin noise, so no
/// window has a single interface.
fn uniform_noise() -> Option<Profile> {
    Some(Box::new(|k, x| {
        let h = ((k as f64 * 12.9898 + x.floor() * 78.233).sin() * 43758.5453).fract();
        0.12 * (1.0 + 0.2 * (h - 0.5))
    }))
}

#[test]
fn a_run_without_any_interface_is_listed_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let sep = long_log(dir.path(), "sep.mcap", 0.09, 30, 80.0, None);
    let flat = long_log(dir.path(), "flat.mcap", 0.12, 30, 100.0, uniform_noise());
    // Alone, through the single-run reader, it is still an error.
    assert!(read_long(&flat, &opts()).is_err());
    let plot = dir.path().join("profile.svg");
    let o = std::process::Command::new(common::bin())
        .args(["analyze", "coexistence", "--skip", "0", "--json", "--plot"])
        .arg(&plot)
        .arg(&sep)
        .arg(&flat)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["pooled"]["runs"], 1);
    let r = &v["runs"][1];
    assert_eq!(r["separated"], false);
    assert_eq!(r["single_interface_fraction"], 0.0);
    assert!(r["classification_reason"].as_str().unwrap().contains("none of the 30 windows"), "{r}");
    assert!(v["pooled"]["excluded_runs"][0]["path"].as_str().unwrap().ends_with("flat.mcap"));
    assert!(plot.exists());
}


/// Calibration of the bulk-gas estimate: a gas that is colder and denser
/// over ~30 d next to the interface and ~20 d next to the far wall (as in a
/// real 460 d cell), at constant pressure (the synthetic kinetic pressure
/// is flat, so T ∝ 1/φ), with a per-window fluctuation of the whole gas and
/// per-bin noise (8 % per bin and window over 150 windows: the time-averaged
/// T_x of a 5 d bin scatters by ~0.6 %, a little more than the 0.3–0.5 % of
/// the 460 d runs). The thermal plateau recovers the true bulk density within
/// its stated errors (statistical and region choice) in most seeds; the
/// fixed margin of max(2w, 10 d) reads the cold layer and is biased high.
#[test]
fn thermal_plateau_recovers_the_bulk_gas_under_cold_boundary_layers() {
    let dir = tempfile::tempdir().unwrap();
    let (length, x0) = (400.0, 60.0);
    let (a, lambda, b, lambda_w) = (0.5, 30.0, 0.3, 20.0);
    let seeds: u64 = 30;
    let (mut covered, mut thermal_bias, mut margin_bias) = (0u64, Vec::new(), Vec::new());
    for seed in 0..seeds {
        let path = dir.path().join(format!("cold{seed}.mcap"));
        let profile = move |k: usize, x: f64| {
            let s = x - x0;
            let gas = PHI_G * (1.0 + a * (-s.abs() / lambda).exp() + b * (-(length - x) / lambda_w).exp());
            let mean = 0.5 * (PHI_L + gas) - 0.5 * (PHI_L - gas) * (s / WIDTH_D).tanh();
            let common = 1.0 + 0.01 * hashed_normal(seed, k, -1.0);
            mean * common * (1.0 + 0.08 * hashed_normal(seed, k, x))
        };
        let syn = Synthetic {
            length_d: length,
            phi_mean: 0.09,
            windows: 150,
            signal: Box::new(move |_| (x0, P_STAR)),
            profile: Some(Box::new(profile)),
            detail: Detail::Full,
        };
        write_long(&path, &syn);
        let c = coexistence(&read_long(&path, &opts()).unwrap(), 5.0);
        assert_eq!(c.bulk.rule, "thermal");
        assert!(c.gas_thermal_plateau, "seed {seed}: {:?}", c.bulk);
        let g = c.phi_gas_plateau;
        let err = (g.err.powi(2) + c.phi_gas_plateau_sys.powi(2)).sqrt();
        covered += ((g.value - PHI_G).abs() <= 2.0 * err) as u64;
        thermal_bias.push(g.value / PHI_G - 1.0);
        let fixed = LongOptions { margin_d: Some(10.0), ..opts() };
        margin_bias.push(coexistence(&read_long(&path, &fixed).unwrap(), 5.0).phi_gas_plateau.value / PHI_G - 1.0);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "thermal: {covered}/{seeds} within 2 sigma, mean bias {:+.4}; fixed 10 d margin: mean bias {:+.4}",
        mean(&thermal_bias),
        mean(&margin_bias)
    );
    assert!(covered * 100 >= 85 * seeds, "coverage {covered}/{seeds}");
    assert!(mean(&thermal_bias).abs() < 0.01, "thermal bias {}", mean(&thermal_bias));
    assert!(mean(&margin_bias) > 0.03, "the fixed margin should read the cold layer: {}", mean(&margin_bias));
}

/// A gas too short for a bulk: cold layers from the interface and the far
/// wall meet, so T_x has a smooth top but no plateau. The gas is then not
/// called reached, falls back to the fixed margin, and is left out of the
/// pooled gas binodal.
#[test]
fn a_gas_between_two_cold_layers_has_no_thermal_plateau() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.mcap");
    let (length, x0) = (160.0, 80.0);
    let profile = move |_k: usize, x: f64| {
        let s = x - x0;
        let gas = PHI_G * (1.0 + 0.5 * (-s.abs() / 30.0).exp() + 0.3 * (-(length - x) / 20.0).exp());
        0.5 * (PHI_L + gas) - 0.5 * (PHI_L - gas) * (s / WIDTH_D).tanh()
    };
    let syn = Synthetic {
        length_d: length,
        phi_mean: 0.09,
        windows: 20,
        signal: Box::new(move |_| (x0, P_STAR)),
        profile: Some(Box::new(profile)),
        detail: Detail::Full,
    };
    write_long(&path, &syn);
    let c = coexistence(&read_long(&path, &opts()).unwrap(), 5.0);
    let gas = c.bulk.gas.expect("a gas side");
    assert!(!gas.reached && !c.gas_thermal_plateau, "{gas:?}");
    assert!(gas.length_m < granlog::analysis::long::THERMAL_MIN_LENGTH_D * D);
    // The liquid (80 d, flat) has its plateau.
    assert!(c.liquid_thermal_plateau, "{:?}", c.bulk.liquid);
    let mut c2 = c.clone();
    c2.separated = true;
    let pooled = granlog::analysis::coexistence::PooledCoexistence::of(&[c2]);
    assert_eq!(pooled.phi_gas_plateau_runs, 0);
    assert_eq!(pooled.phi_liquid_plateau_runs, 1);
}
