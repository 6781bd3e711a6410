//! Calibration of the EOS error of a quantity read off the fit
//! (`analysis::eos_spread`: posterior curves ⊕ covariance families ⊕ the
//! fit-range shift), the error the work model's prediction and the
//! breathing period's prediction carry. Known P(v), sampled as the
//! paper-amplitudes protocol samples its event-engine curves (its 21
//! densities φ 0.005–0.24, 3 seeds each, each row's noise as measured), fed
//! to `eos_spread` many times; the quantity is the liquid's
//! dP/dφ = −v² dP/dv at the truth's own liquid binodal, where both
//! predictions read the fit (c² = (dP/dφ)/ρ_s). Counted: its bias, and how
//! often the truth lies within 2 reported sigmas, for the statistical part
//! alone, stat ⊕ model (`*_fit_err` in the analyzers' JSON), and the total.
//!
//! Truths: natural cubic splines in ln v through the committed A = 2.1 and
//! 2.4 d event curves (reproduction/paper-amplitudes/collect/eos-eos-0.csv
//! and -1.csv, φ ≤ 0.24, kept below), shifted by δ in ln v so that the
//! sampled densities do not sit on the knots. The A = 2.1 d curve has the
//! dense rows whose seeds disagree (a truth with wiggles at the noise's
//! scale, the hard case).
//!
//! `GRANLOG_CALIBRATION_OUT=FILE` writes the counts as JSON
//! (docs/calibration/eos-spread.json holds the committed run);
//! `GRANLOG_CALIBRATION_REPEATS` sets the repeats per truth (default 40).

mod common;
use common::spline::Spline;
use granlog_analysis::analysis::eos_spread::eos_spread;
use granlog_analysis::analysis::maxwell::{SmoothEos, construct};
use granlog_schema::math::numeric::Normal;

/// φ, P [Pa], P_err [Pa] of the event engine's EOS at A = 2.1 d (3 seeds).
const A2P1: [(f64, f64, f64); 21] = [
    (0.005028, 7.7383, 0.1147),
    (0.007503, 10.4822, 0.0968),
    (0.009977, 12.9444, 0.0792),
    (0.015006, 16.3790, 0.0704),
    (0.020034, 18.3472, 0.0690),
    (0.024983, 19.3686, 0.1827),
    (0.030011, 18.9710, 0.0815),
    (0.039988, 16.3141, 0.0891),
    (0.049965, 13.5017, 0.0639),
    (0.064971, 12.5184, 0.0667),
    (0.079977, 12.4715, 0.0386),
    (0.100011, 12.7432, 0.0257),
    (0.119965, 13.2361, 0.0226),
    (0.149976, 14.0568, 0.0354),
    (0.170010, 14.8063, 0.0468),
    (0.189964, 15.8752, 0.1016),
    (0.200021, 16.7375, 0.1633),
    (0.209998, 17.8707, 0.2429),
    (0.219975, 18.5317, 0.2611),
    (0.230032, 19.2117, 0.2642),
    (0.240009, 19.5964, 0.1878),
];

/// The same at A = 2.4 d.
const A2P4: [(f64, f64, f64); 21] = [
    (0.005028, 8.3040, 0.1357),
    (0.007503, 11.8284, 0.1705),
    (0.009977, 14.6163, 0.0835),
    (0.015006, 19.0247, 0.0960),
    (0.020034, 22.2085, 0.0863),
    (0.024983, 23.9939, 0.0719),
    (0.030011, 24.9838, 0.0730),
    (0.039988, 24.7283, 0.0745),
    (0.049965, 21.2412, 0.2106),
    (0.064971, 16.8909, 0.0650),
    (0.079977, 15.8254, 0.0364),
    (0.100011, 15.8301, 0.0323),
    (0.119965, 16.3235, 0.0273),
    (0.149976, 17.5372, 0.0249),
    (0.170010, 18.6668, 0.0277),
    (0.189964, 19.9371, 0.0290),
    (0.200021, 20.6835, 0.0311),
    (0.209998, 21.4318, 0.0356),
    (0.219975, 22.2189, 0.0382),
    (0.230032, 23.1041, 0.0584),
    (0.240009, 24.0460, 0.0530),
];

const SEEDS: usize = 3;
/// Blocks behind one run's block error, as in maxwell_calibration.rs.
const BLOCK_DOF: usize = 8;
/// Posterior curves per fit, as the analyzers' default `--bootstrap`.
const SAMPLES: usize = 200;

/// A known P(v).
type Truth = Box<dyn Fn(f64) -> f64>;

/// P(v) of the Gaussian-process fit of `table` (Matérn-5/2, its own
/// errors): a smooth truth as the data allow it.
fn gp_truth(table: &[(f64, f64, f64)]) -> Truth {
    let v: Vec<f64> = table.iter().map(|q| 1.0 / q.0).collect();
    let p: Vec<f64> = table.iter().map(|q| q.1).collect();
    let e: Vec<f64> = table.iter().map(|q| q.2).collect();
    let eos = SmoothEos::fit(&v, &p, Some(&e)).expect("the committed curve fits");
    Box::new(move |v| eos.p(v))
}

/// P(v) of a spline in ln v through `table`, shifted by `d` in ln v; linear
/// in ln v past the end knots. It passes through every row's mean, so it
/// keeps the rows' scatter as structure of the truth.
fn spline_truth(table: &[(f64, f64, f64)], d: f64) -> Truth {
    let x: Vec<f64> = table.iter().rev().map(|q| (1.0 / q.0).ln()).collect();
    let y: Vec<f64> = table.iter().rev().map(|q| q.1).collect();
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let s = Spline::new(x, y);
    Box::new(move |v: f64| {
        let t = v.ln() - d;
        let h = 1e-4;
        if t < lo {
            s.eval(lo) + (t - lo) * (s.eval(lo + h) - s.eval(lo)) / h
        } else if t > hi {
            s.eval(hi) + (t - hi) * (s.eval(hi) - s.eval(hi - h)) / h
        } else {
            s.eval(t)
        }
    })
}

/// −v² dP/dv, i.e. dP/dφ, at `v`, by central difference on the truth.
fn dp_dphi(p: &impl Fn(f64) -> f64, v: f64) -> f64 {
    let h = 1e-5 * v;
    -v * v * (p(v + h) - p(v - h)) / (2.0 * h)
}

/// The truth's liquid binodal v_l by equal areas on a fine grid.
fn liquid_v(p: &impl Fn(f64) -> f64, v_min: f64, v_max: f64) -> f64 {
    let n = 4001;
    let y: Vec<f64> = (0..n).map(|i| p((v_min.ln() + (v_max.ln() - v_min.ln()) * i as f64 / (n - 1) as f64).exp())).collect();
    construct(&SmoothEos::from_grid(v_min, v_max, y, None)).expect("the truth has a loop").v_liquid
}

/// One sampled EOS: each row the mean of SEEDS runs with the row's seed
/// noise (√SEEDS × its measured error), its error the analyzers' rule, the
/// larger of the seeds' standard error and the runs' block errors.
fn sample(v: &[f64], sd_seed: &[f64], p: &impl Fn(f64) -> f64, rng: &mut Normal) -> (Vec<f64>, Vec<f64>) {
    let (mut mean, mut err) = (Vec::new(), Vec::new());
    for (&vi, &sd) in v.iter().zip(sd_seed) {
        let runs: Vec<f64> = (0..SEEDS).map(|_| p(vi) + sd * rng.sample()).collect();
        let m = runs.iter().sum::<f64>() / SEEDS as f64;
        let se = (runs.iter().map(|r| (r - m).powi(2)).sum::<f64>() / (SEEDS - 1) as f64 / SEEDS as f64).sqrt();
        let block = (0..SEEDS).map(|_| sd * sd * (0..BLOCK_DOF).map(|_| rng.sample().powi(2)).sum::<f64>() / BLOCK_DOF as f64).sum::<f64>().sqrt() / SEEDS as f64;
        mean.push(m);
        err.push(se.max(block));
    }
    (mean, err)
}

#[derive(Default, Debug)]
struct Tally {
    n: usize,
    failed: usize,
    undetermined: usize,
    rel_bias: f64,
    rel_err: [f64; 3],
    within2: [usize; 3],
}

impl Tally {
    fn add(&mut self, t: &Tally) {
        self.n += t.n;
        self.failed += t.failed;
        self.undetermined += t.undetermined;
        self.rel_bias += t.rel_bias;
        for q in 0..3 {
            self.rel_err[q] += t.rel_err[q];
            self.within2[q] += t.within2[q];
        }
    }
}

#[test]
fn eos_spread_calibration() {
    let repeats: usize = std::env::var("GRANLOG_CALIBRATION_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(40);
    let mut rng = Normal::new(2412);
    let mut rows = Vec::new();
    let (mut by_kind, mut checks) = (std::collections::BTreeMap::<&str, Tally>::new(), Vec::new());
    for (name, table) in [("a2p1", &A2P1), ("a2p4", &A2P4)] {
        let truths: Vec<(String, &str, Truth)> = vec![
            (format!("{name}-gp"), "gp", gp_truth(table)),
            (format!("{name}-spline-0.03"), "spline", spline_truth(table, -0.03)),
            (format!("{name}-spline+0.03"), "spline", spline_truth(table, 0.03)),
        ];
        for (label, kind, p) in truths {
            let v: Vec<f64> = table.iter().map(|q| 1.0 / q.0).collect();
            let sd: Vec<f64> = table.iter().map(|q| (SEEDS as f64).sqrt() * q.2).collect();
            let (v_min, v_max) = (v.iter().cloned().fold(f64::INFINITY, f64::min), v.iter().cloned().fold(0.0, f64::max));
            let vl = liquid_v(&p, v_min, v_max);
            let exact = dp_dphi(&p, vl);
            let mut t = Tally::default();
            for k in 0..repeats {
                let (pm, pe) = sample(&v, &sd, &p, &mut rng);
                t.n += 1;
                let Ok(s) = eos_spread(&v, &pm, Some(&pe), SAMPLES, 7 + k as u64, |e| Ok(-vl * vl * e.dp_dv(vl))) else {
                    t.failed += 1;
                    continue;
                };
                if !s.range.is_finite() {
                    t.undetermined += 1;
                    continue;
                }
                t.rel_bias += (s.value - exact) / exact;
                for (q, sig) in [s.stat, s.stat.hypot(s.model), s.total()].into_iter().enumerate() {
                    t.rel_err[q] += sig / exact;
                    t.within2[q] += usize::from((s.value - exact).abs() <= 2.0 * sig);
                }
            }
            let ok = (t.n - t.failed - t.undetermined).max(1) as f64;
            let row = serde_json::json!({
                "truth": label, "phi_liquid_true": 1.0 / vl, "dp_dphi_true_pa": exact,
                "repeats": t.n, "failed": t.failed, "undetermined": t.undetermined,
                "rel_bias": t.rel_bias / ok,
                "stat_mean_rel_err": t.rel_err[0] / ok, "stat_within_2sigma": t.within2[0] as f64 / ok,
                "fit_mean_rel_err": t.rel_err[1] / ok, "fit_within_2sigma": t.within2[1] as f64 / ok,
                "total_mean_rel_err": t.rel_err[2] / ok, "total_within_2sigma": t.within2[2] as f64 / ok,
            });
            println!("{row}");
            checks.push((label.clone(), kind, t.within2[2] as f64 / ok, t.rel_bias / ok, t.failed + t.undetermined));
            rows.push(row);
            by_kind.entry(kind).or_default().add(&t);
        }
    }
    let summary: Vec<serde_json::Value> = by_kind
        .iter()
        .map(|(kind, all)| {
            let ok = (all.n - all.failed - all.undetermined).max(1) as f64;
            serde_json::json!({
                "truths": kind, "repeats": all.n, "failed": all.failed, "undetermined": all.undetermined, "rel_bias": all.rel_bias / ok,
                "stat_within_2sigma": all.within2[0] as f64 / ok, "fit_within_2sigma": all.within2[1] as f64 / ok,
                "total_within_2sigma": all.within2[2] as f64 / ok,
                "stat_mean_rel_err": all.rel_err[0] / ok, "fit_mean_rel_err": all.rel_err[1] / ok, "total_mean_rel_err": all.rel_err[2] / ok,
            })
        })
        .collect();
    for s in &summary {
        println!("overall {s}");
    }
    if let Ok(path) = std::env::var("GRANLOG_CALIBRATION_OUT") {
        let doc = serde_json::json!({
            "what": "EOS error of dP/dphi at the liquid binodal (eos_spread): known P(v), paper-amplitudes event sampling (21 densities, 3 seeds, block errors from 8 blocks)",
            "repeats_per_truth": repeats, "posterior_samples": SAMPLES, "summary": summary, "cases": rows,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    }
    // On the smooth truths, and on the A 2.4 d curve as a spline, the total
    // error covers the truth near its nominal 95 % (40 repeats: a binomial
    // spread of ±3.5 %) and the bias is a few percent. On the A 2.1 d
    // spline it does not (docs/analysis.md, "eos_spread"): that case is
    // reported, not asserted.
    for (label, kind, cov, bias, lost) in &checks {
        if *kind == "gp" || label.starts_with("a2p4") {
            assert_eq!(*lost, 0, "{label}: fits failed or undetermined");
            assert!(*cov >= 0.85, "{label}: 2σ coverage of the total error {cov}");
            assert!(bias.abs() < 0.06, "{label}: bias {bias}");
        }
    }
}
