//! The significance of the pressure–interface correlation: p-values from
//! phase-randomised surrogates are uniform for independent autocorrelated
//! series, and tiny for a genuinely coupled pair.

use granlog_analysis::analysis::correlate::{correlate_series, correlate_series_with, surrogate_p_value};
use granlog_schema::math::numeric::Normal;

mod common;
use common::synthetic::{Start, ar1};

/// Independent AR(1) pairs (a = 0.9, τ_int = 9.5 samples): the peak |C| over
/// ±20 lags is large by chance, yet p < 0.05 must come out about 5% of the time.
#[test]
fn independent_autocorrelated_series_give_uniform_p_values() {
    let mut rng = Normal::new(99);
    let (reps, n, lag) = (400, 400, 20);
    let (mut below_05, mut below_50, mut naive) = (0, 0, 0);
    for r in 0..reps {
        let x = ar1(n, 0.9, Start::Stationary, &mut rng);
        let y = ar1(n, 0.9, Start::Stationary, &mut rng);
        let p = surrogate_p_value(&x, &y, lag, 199, r as u64);
        below_05 += (p < 0.05) as usize;
        below_50 += (p < 0.5) as usize;
        // What a white-noise test would call significant: |C(0)| > 1.96/√n.
        let c = correlate_series_with(&x, &y, 1.0, lag, 0).unwrap();
        naive += (c.c_zero.abs() > 1.96 / (n as f64).sqrt()) as usize;
    }
    eprintln!("{reps} independent pairs: p < 0.05 in {below_05}, p < 0.5 in {below_50}; naive |C(0)| test 'significant' in {naive}");
    // Binomial at 5% of 400: mean 20, s.d. 4.4; at 50%: mean 200, s.d. 10.
    assert!((8..=34).contains(&below_05), "p < 0.05 in {below_05}/{reps}");
    assert!((160..=240).contains(&below_50), "p < 0.5 in {below_50}/{reps}");
    assert!(naive > 2 * below_05, "the white-noise test over-rejects: {naive}");
}

#[test]
fn a_coupled_pair_is_significant_and_the_p_value_is_reproducible() {
    let mut rng = Normal::new(4);
    let x = ar1(600, 0.9, Start::Stationary, &mut rng);
    // y follows x by 3 samples, buried in noise of twice x's own step size.
    let y: Vec<f64> = (0..600).map(|t| 0.4 * if t >= 3 { x[t - 3] } else { 0.0 } + 2.0 * rng.sample()).collect();
    let c = correlate_series(&x, &y, 0.01, 30).unwrap();
    eprintln!("coupled pair: peak {:.3} at {:.2} s, p = {}", c.peak, c.peak_lag_s, c.p_value);
    assert_eq!(c.surrogates, 999);
    assert!(c.p_value < 0.01, "p {}", c.p_value);
    assert!(c.p_value >= 1.0 / 1000.0);
    let again = correlate_series(&x, &y, 0.01, 30).unwrap();
    assert_eq!(c.p_value, again.p_value, "seeded");
    let j = serde_json::to_value(&c).unwrap();
    common::assert_sorted_keys(&c);
    assert!(j.get("acf_pressure").is_none());
    let none = correlate_series_with(&x, &y, 0.01, 30, 0).unwrap();
    assert!(serde_json::to_value(&none).unwrap()["p_value"].is_null(), "no surrogates: p is NaN, written null");
    assert!(j["p_value"].as_f64().is_some() && j["surrogates"] == 999 && j["surrogate_method"].as_str().unwrap().contains("phase"));
}
