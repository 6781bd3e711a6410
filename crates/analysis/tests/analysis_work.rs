//! The work model's non-circular prediction δN_g = [(g_l N_l* + g_g N_g*)/(v_g* − v_l*)] δ𝒫:
//! the slope error on autocorrelated pairs (coverage), and the measured
//! slope on a synthetic long-cell log whose gas particle number follows the
//! pressure with a known slope.

use granlog_analysis::analysis::long::{LongOptions, read_long};
use granlog_analysis::analysis::maxwell::SmoothEos;
use granlog_schema::math::numeric::Normal;
use granlog_analysis::stats::line_fit;
use granlog_analysis::analysis::work::{slope_with_error, slopes_over_blocks, work};
use std::path::Path;

mod common;
use common::synthetic::{D, Detail, P_STAR, PHI_L, Start, Synthetic, ar1, long_box, particle_volume, write_long};

const LENGTH_D: f64 = 200.0;

/// y = 2x + e with x and e independent AR(1) (a = 0.9): the OLS error
/// assumes independent pairs and under-covers; the blocked sandwich error must not.
#[test]
fn slope_error_covers_the_true_slope_of_autocorrelated_pairs() {
    let mut rng = Normal::new(77);
    let (reps, n) = (500, 500);
    let (mut c1, mut c2, mut naive) = (0, 0, 0);
    for _ in 0..reps {
        let x = ar1(n, 0.9, Start::Stationary, &mut rng);
        let e = ar1(n, 0.9, Start::Stationary, &mut rng);
        let y: Vec<f64> = x.iter().zip(&e).map(|(a, b)| 2.0 * a + b).collect();
        let f = slope_with_error(&x, &y).unwrap();
        let d = (f.slope - 2.0).abs();
        c1 += (d <= f.err) as usize;
        c2 += (d <= 2.0 * f.err) as usize;
        naive += (d <= line_fit(&x, &y).unwrap().slope_err) as usize;
    }
    eprintln!("{reps} AR(1) regressions: 1-sigma coverage {c1}, 2-sigma {c2}; OLS error covers {naive}");
    // Expected 341 and 477 (binomial s.d. 10 and 5); the estimator is a little low for τ ≈ 10 at n = 500.
    assert!((290..=385).contains(&c1), "1-sigma {c1}/{reps}");
    assert!((440..=495).contains(&c2), "2-sigma {c2}/{reps}");
    assert!(naive < c1 - 60, "OLS error should under-cover: {naive}");
}

/// A long cell of interface centres `x0_d` and pressures `p`; returns the
/// liquid particles gained per d of interface displacement (the profile
/// shifts as a whole: liquid at density φ_l enters at the wall end).
fn write_log(path: &Path, x0_d: &[f64], p: &[f64]) -> f64 {
    let (x0_d, p) = (x0_d.to_vec(), p.to_vec());
    let s = Synthetic {
        length_d: LENGTH_D,
        phi_mean: 0.11,
        windows: x0_d.len().min(p.len()),
        signal: Box::new(move |k| (x0_d[k], p[k])),
        profile: None,
        detail: Detail::Minimal,
    };
    write_long(path, &s);
    let box_m = long_box(LENGTH_D);
    PHI_L * box_m[1] * box_m[2] * D / particle_volume()
}

/// A reduced van der Waals isotherm (T_r = 0.9) whose equal-areas pressure
/// is 1.01 P_STAR, as (v, p, p_err) with relative errors `rel`.
fn loop_table(rel: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (pc, vc) = (P_STAR * 1.01 / 0.6470, 8.0);
    let (mut v, mut p, mut e) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..60 {
        let vr = (0.5f64.ln() + (6.0f64.ln() - 0.5f64.ln()) * i as f64 / 59.0).exp();
        let pi = pc * (8.0 * 0.9 / (3.0 * vr - 1.0) - 3.0 / (vr * vr));
        v.push(vr * vc);
        p.push(pi);
        e.push(rel * pi);
    }
    (v, p, e)
}

fn loop_eos() -> SmoothEos {
    let (v, p, e) = loop_table(0.005);
    SmoothEos::fit(&v, &p, Some(&e)).unwrap()
}

/// The long run of [`measured_gas_number_slope_matches_a_known_slope`].
fn known_slope_run(path: &Path) -> granlog_analysis::analysis::long::LongRun {
    let n = 800;
    let mut rng = Normal::new(31);
    let dp: Vec<f64> = ar1(n, 0.8, Start::Stationary, &mut rng).iter().map(|x| 0.5 * x).collect();
    let jitter: Vec<f64> = ar1(n, 0.8, Start::Stationary, &mut rng).iter().map(|x| 0.2 * x).collect();
    let per_d = write_log(path, &[100.0; 4], &[P_STAR; 4]);
    // N_g = const + s δP with s = 30: the interface moves by −s δP / per_d (liquid at low x).
    let x0: Vec<f64> = (0..n).map(|k| 100.0 - 30.0 * dp[k] / per_d + jitter[k]).collect();
    let p: Vec<f64> = dp.iter().map(|d| P_STAR + d).collect();
    write_log(path, &x0, &p);
    read_long(path, &LongOptions { skip: Some(0.0), ..LongOptions::default() }).unwrap()
}

/// The prediction's EOS error: made on the fit `work` uses (the same
/// prediction), and larger where the EOS points are noisier.
#[test]
fn the_predictions_eos_error_grows_with_the_eos_noise() {
    let dir = tempfile::tempdir().unwrap();
    let r = known_slope_run(&dir.path().join("work.mcap"));
    let w = work(&r, &loop_eos(), 15).unwrap();
    let err = |rel: f64| {
        let (v, p, e) = loop_table(rel);
        granlog_analysis::analysis::work::prediction_error(&r, &v, &p, Some(&e), 100, 1).unwrap()
    };
    let (small, large) = (err(0.005), err(0.02));
    assert!((small.value - w.work_slope_predicted).abs() < 1e-9 * w.work_slope_predicted.abs(), "{small:?} vs {}", w.work_slope_predicted);
    assert!(small.stat.is_finite() && small.stat > 0.0 && small.failures < 10, "{small:?}");
    assert!(large.stat > 2.0 * small.stat, "0.5 %: {small:?}; 2 %: {large:?}");
    let with = w.clone().with_eos_error(&small);
    assert!((with.work_ratio_eos_err - (w.work_ratio * small.total() / w.work_slope_predicted).abs()).abs() < 1e-12);
}

/// The fit range's part of the prediction's error: small where rows lie
/// densely past the liquid's density, large where the densest row pulls
/// the fit, undetermined where the liquid's density lies past the
/// second-densest row.
#[test]
fn the_fit_range_part_is_the_shift_without_the_densest_row() {
    let dir = tempfile::tempdir().unwrap();
    let r = known_slope_run(&dir.path().join("work.mcap"));
    let (v, p, e) = loop_table(0.005);
    let err = |v: &[f64], p: &[f64], e: &[f64]| granlog_analysis::analysis::work::prediction_error(&r, v, p, Some(e), 20, 1).unwrap();
    let dense = err(&v, &p, &e);
    assert!(dense.range.is_finite() && dense.range < 0.05 * dense.value.abs(), "{dense:?}");
    assert!((dense.total() - dense.stat.hypot(dense.model).hypot(dense.range)).abs() < 1e-12);
    // Rows up to two past the liquid's density at P*: the fit's edge lies near the liquid.
    let w = work(&r, &loop_eos(), 15).unwrap();
    let mut past: Vec<usize> = (0..v.len()).filter(|&i| v[i] < w.v_liquid_star).collect();
    past.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
    let upto = |k: usize| -> Vec<usize> { (0..v.len()).filter(|&i| v[i] >= v[past[k]]).collect() };
    let pick = |keep: &[usize], x: &[f64]| keep.iter().map(|&i| x[i]).collect::<Vec<f64>>();
    let two = upto(1);
    let near = err(&pick(&two, &v), &pick(&two, &p), &pick(&two, &e));
    // The densest of them 30 % high: leaving it out moves the prediction.
    let mut p_off = p.clone();
    p_off[past[1]] *= 1.3;
    let off = err(&pick(&two, &v), &pick(&two, &p_off), &pick(&two, &e));
    assert!(dense.range < near.range && off.range > 2.0 * near.range, "all rows: {dense:?}; two rows past the liquid: {near:?}; the densest 30 % high: {off:?}");
    // One row past the liquid: without it, the liquid lies outside the fit.
    let one = upto(0);
    let edge = err(&pick(&one, &v), &pick(&one, &p), &pick(&one, &e));
    assert!(edge.value.is_finite() && edge.range.is_nan() && edge.total().is_nan(), "{edge:?}");
    let with = w.with_eos_error(&edge);
    assert!(with.work_slope_predicted_err.is_nan() && with.work_ratio_eos_err.is_nan() && with.work_slope_predicted_fit_err.is_finite());
}

#[test]
fn measured_gas_number_slope_matches_a_known_slope() {
    let dir = tempfile::tempdir().unwrap();
    let s_true = 30.0;
    let r = known_slope_run(&dir.path().join("work.mcap"));
    assert_eq!(r.windows.len(), 800);
    let eos = loop_eos();
    let w = work(&r, &eos, 15).unwrap();
    let j = serde_json::to_value(&w).unwrap();
    common::assert_sorted_keys(&w);
    eprintln!(
        "slope: true {s_true}, measured {:.3} ± {:.3}, predicted {:.4e} (z {:.2})",
        w.work_slope_measured, w.work_slope_err, w.work_slope_predicted, w.work_slope_z
    );
    let z_true = (w.work_slope_measured - s_true) / w.work_slope_err;
    assert!(z_true.abs() < 3.0, "measured {} ± {} vs {s_true}", w.work_slope_measured, w.work_slope_err);
    assert!(w.work_slope_err > 0.0 && w.work_slope_err < 0.2 * s_true, "err {}", w.work_slope_err);
    // The prediction is the formula of the reported quantities.
    let pred = (w.g_liquid_per_pa * w.n_liquid_star + w.g_gas_per_pa * w.n_gas_star) / (w.v_gas_star - w.v_liquid_star);
    assert!((w.work_slope_predicted - pred).abs() < 1e-12 * pred.abs() && pred > 0.0);
    assert!((w.work_slope_z - (w.work_slope_measured - pred) / w.work_slope_err).abs() < 1e-9);
    for k in ["work_slope_predicted", "work_slope_measured", "work_slope_err", "work_slope_z", "effective_temperature_j", "chi2_per_bin"] {
        assert!(j[k].as_f64().is_some(), "{k}: {j}");
    }
}

/// Errors in the regressor: a slow pressure fluctuation (AR(1), τ ≈ 100
/// windows) that N_g follows with slope 500, seen through independent
/// sampling noise twice its size in every window. The single-window slope
/// is biased towards zero by var(P)/(var(P) + var(noise)) ≈ 0.2; block means
/// average the noise away and recover the slope within their errors, as
/// the measured slope of `work` (20-window means) assumes.
#[test]
fn block_means_undo_the_attenuation_by_noise_in_the_pressure() {
    let mut rng = Normal::new(5);
    let n = 6000;
    let slow = ar1(n, 0.99, Start::Stationary, &mut rng);
    let sd = granlog_analysis::stats::std_dev(&slow);
    let p_obs: Vec<f64> = slow.iter().map(|s| s + 2.0 * sd * rng.sample()).collect();
    let n_gas: Vec<f64> = slow.iter().map(|s| 500.0 * s + 5.0 * sd * rng.sample()).collect();
    let b = slopes_over_blocks(&p_obs, &n_gas, &[1, 20, 60]);
    eprintln!("{b:?}");
    assert_eq!(b.iter().map(|x| x.windows).collect::<Vec<_>>(), [1, 20, 60]);
    assert!(b[0].slope < 0.4 * 500.0, "single windows: {:?}", b[0]);
    assert!(b[1].slope > 2.0 * b[0].slope && b[2].slope > b[1].slope - 2.0 * b[1].err, "{b:?}");
    assert!((b[2].slope - 500.0).abs() < 0.12 * 500.0 + 3.0 * b[2].err, "60-window means: {:?}", b[2]);
}
