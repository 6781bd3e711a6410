//! Calibration of the equal-areas analyzer: known loop-shaped P(v), sampled
//! as the quick protocol samples them (its densities or 20 log-spaced ones,
//! 3 seeds per density, each seed's noise and block error as measured), fed
//! to `maxwell` many times; the bias of P_EA and the binodals, and how often
//! the truth lies within 2 reported sigmas, are counted for the default
//! Gaussian-process fit and for the older Chebyshev fit.
//!
//! Truths:
//! - `quick-shift±δ`: a natural cubic spline in ln v through the quick
//!   protocol's 14 grid means (kept below as QUICK, from its first run), shifted
//!   by δ in ln v so that the sampled densities never sit on its knots;
//! - `logistic`, `logistic-sharp`: P = K φ Z_CS(φ) T(φ), with T a
//!   generalised logistic in ln φ (a hot dilute branch crossing over to a
//!   cold dense one), fitted to the same data; the sharp one narrows the
//!   crossover by a third.
//!
//! `GRANLOG_CALIBRATION_OUT=FILE` writes the counts as JSON
//! (docs/calibration/maxwell.json holds the committed run).

mod common;
use common::spline::Spline;
use granlog_analysis::analysis::maxwell::{EosMethod, MaxwellOptions, SmoothEos, construct, maxwell_with};
use granlog_schema::math::numeric::Normal;

/// φ, P [Pa], P_err [Pa] of the quick protocol's EOS (3 seeds x 0.8 s).
const QUICK: [(f64, f64, f64); 14] = [
    (0.005028, 7.6267, 0.1361),
    (0.009977, 12.8699, 0.1286),
    (0.015006, 16.7410, 0.1399),
    (0.020034, 18.9629, 0.1025),
    (0.030011, 19.9721, 0.1997),
    (0.039988, 16.9683, 0.0984),
    (0.054994, 13.2958, 0.0424),
    (0.069999, 12.6381, 0.0647),
    (0.090033, 12.7795, 0.0105),
    (0.109988, 13.1590, 0.0180),
    (0.139999, 13.9052, 0.0130),
    (0.170010, 15.1258, 0.0247),
    (0.209998, 18.6827, 0.0400),
    (0.259964, 22.4475, 0.0398),
];

fn logistic(phi: f64, sharp: f64) -> f64 {
    let (kg, kl, pc, s, nu): (f64, f64, f64, f64, f64) = (1447.49, 16.558, 0.018886, 0.36448 * sharp, 0.66816);
    let z = (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3);
    let t = (1.0 + ((phi.ln() - pc.ln()) / s).exp()).powf(-nu);
    phi * z * (kl + (kg - kl) * t)
}

struct Truth {
    name: String,
    p: Box<dyn Fn(f64) -> f64>,
}

fn truths() -> Vec<Truth> {
    let mut out = Vec::new();
    let x: Vec<f64> = QUICK.iter().rev().map(|q| (1.0 / q.0).ln()).collect();
    let y: Vec<f64> = QUICK.iter().rev().map(|q| q.1).collect();
    for d in [-0.15f64, 0.08, 0.15] {
        let s = Spline::new(x.clone(), y.clone());
        let (lo, hi) = (x[0], x[x.len() - 1]);
        // Shifted in ln v; beyond the knots the ends continue linearly in ln v.
        out.push(Truth {
            name: format!("quick-shift{d:+.2}"),
            p: Box::new(move |v: f64| {
                let t = v.ln() - d;
                if t < lo {
                    s.eval(lo) + (t - lo) * (s.eval(lo + 1e-4) - s.eval(lo)) / 1e-4
                } else if t > hi {
                    s.eval(hi) + (t - hi) * (s.eval(hi) - s.eval(hi - 1e-4)) / 1e-4
                } else {
                    s.eval(t)
                }
            }),
        });
    }
    out.push(Truth { name: "logistic".into(), p: Box::new(|v| logistic(1.0 / v, 1.0)) });
    out.push(Truth { name: "logistic-sharp".into(), p: Box::new(|v| logistic(1.0 / v, 0.67)) });
    out
}

/// Densities and each density's relative seed noise σ_seed/P.
fn designs() -> Vec<(&'static str, Vec<(f64, f64)>)> {
    let quick: Vec<(f64, f64)> = QUICK.iter().map(|q| (q.0, 3f64.sqrt() * q.2 / q.1)).collect();
    let rel_at = |phi: f64| {
        let k = QUICK.iter().position(|q| q.0 >= phi).unwrap_or(QUICK.len() - 1).max(1);
        let (a, b) = (QUICK[k - 1], QUICK[k]);
        let t = ((phi.ln() - a.0.ln()) / (b.0.ln() - a.0.ln())).clamp(0.0, 1.0);
        3f64.sqrt() * ((1.0 - t) * a.2 / a.1 + t * b.2 / b.1)
    };
    let log20: Vec<(f64, f64)> = (0..20)
        .map(|i| (0.005f64.ln() + (0.26f64.ln() - 0.005f64.ln()) * i as f64 / 19.0).exp())
        .map(|phi| (phi, rel_at(phi)))
        .collect();
    vec![("quick-14", quick), ("log-20", log20)]
}

/// Equal areas on the truth itself (fine grid over the sampled range).
fn truth_construction(t: &Truth, v_min: f64, v_max: f64) -> [f64; 3] {
    let n = 4001;
    let y: Vec<f64> =
        (0..n).map(|i| (t.p)((v_min.ln() + (v_max.ln() - v_min.ln()) * i as f64 / (n - 1) as f64).exp())).collect();
    let c = construct(&SmoothEos::from_grid(v_min, v_max, y, None)).expect("the truth has a loop");
    [c.p_coex, 1.0 / c.v_gas, 1.0 / c.v_liquid]
}

#[derive(Default, Clone)]
struct Tally {
    n: usize,
    failed: usize,
    rel_bias: [f64; 3],
    pull_sq: [f64; 3],
    within2: [usize; 3],
    rel_err: [f64; 3],
}

const SEEDS: usize = 3;
/// Blocks behind one run's block error (48 periods in blocks of ~6).
const BLOCK_DOF: usize = 8;

impl Tally {
    /// One fit's values `got` and sigmas `sig` against the truth `exact`
    /// (P_EA, φ_gas, φ_liquid).
    fn record(&mut self, got: [f64; 3], sig: [f64; 3], exact: [f64; 3]) {
        for q in 0..3 {
            let pull = (got[q] - exact[q]) / sig[q];
            self.rel_bias[q] += (got[q] - exact[q]) / exact[q];
            self.rel_err[q] += sig[q] / exact[q];
            self.pull_sq[q] += pull * pull;
            self.within2[q] += usize::from(pull.abs() <= 2.0);
        }
    }
    fn add(&mut self, t: &Tally) {
        self.n += t.n;
        self.failed += t.failed;
        for q in 0..3 {
            self.rel_bias[q] += t.rel_bias[q];
            self.rel_err[q] += t.rel_err[q];
            self.pull_sq[q] += t.pull_sq[q];
            self.within2[q] += t.within2[q];
        }
    }
}

/// One sampled EOS at the volumes `v`: each point the mean of SEEDS runs
/// with relative noise `rel`, and its error by `rule` (see the test).
fn sample_eos(v: &[f64], rel: &[f64], truth: &Truth, rule: &str, rng: &mut Normal) -> (Vec<f64>, Vec<f64>) {
    let mut p = Vec::new();
    let mut err = Vec::new();
    for (i, &vi) in v.iter().enumerate() {
        let pt = (truth.p)(vi);
        let sd = rel[i] * pt;
        let runs: Vec<f64> = (0..SEEDS).map(|_| pt + sd * rng.sample()).collect();
        let m = runs.iter().sum::<f64>() / SEEDS as f64;
        let se = (runs.iter().map(|r| (r - m).powi(2)).sum::<f64>() / (SEEDS - 1) as f64 / SEEDS as f64).sqrt();
        // Each run's own block error, itself estimated from BLOCK_DOF blocks.
        let block: f64 = (0..SEEDS)
            .map(|_| sd * sd * (0..BLOCK_DOF).map(|_| rng.sample().powi(2)).sum::<f64>() / BLOCK_DOF as f64)
            .sum::<f64>()
            .sqrt()
            / SEEDS as f64;
        p.push(m);
        err.push(match rule {
            "oracle" => sd / (SEEDS as f64).sqrt(),
            "seeds" => se,
            _ => se.max(block),
        });
    }
    (p, err)
}

/// `repeats` sampled EOSs of `truth`, each fitted by every method: their tallies.
fn calibrate(v: &[f64], rel: &[f64], truth: &Truth, methods: &[EosMethod], repeats: usize, rule: &str, rng: &mut Normal) -> Vec<Tally> {
    let exact = truth_construction(truth, v[0], v[v.len() - 1]);
    let mut per = vec![Tally::default(); methods.len()];
    for _ in 0..repeats {
        let (p, err) = sample_eos(v, rel, truth, rule, rng);
        for (k, &method) in methods.iter().enumerate() {
            let o = MaxwellOptions { method, samples: 100, seed: 7, suggest: 0 };
            let t = &mut per[k];
            t.n += 1;
            match maxwell_with(v, &p, Some(&err), o) {
                Ok(r) => t.record(
                    [r.value.p_coex, 1.0 / r.value.v_gas, 1.0 / r.value.v_liquid],
                    [r.errors.p_coex, r.errors.phi_gas, r.errors.phi_liquid],
                    exact,
                ),
                Err(_) => t.failed += 1,
            }
        }
    }
    per
}

#[test]
fn maxwell_calibration() {
    // How each point's P_err is formed: "max" (the analyzer's rule: the
    // larger of the seeds' standard error and the runs' block errors),
    // "seeds" (standard error of 3 seeds alone) or "oracle" (the true σ).
    let rule = std::env::var("GRANLOG_CALIBRATION_ERRORS").unwrap_or_else(|_| "max".into());
    let repeats: usize = std::env::var("GRANLOG_CALIBRATION_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let methods = [EosMethod::Gp, EosMethod::Chebyshev];
    let mut tallies = vec![Tally::default(); methods.len()];
    let mut rows = Vec::new();
    let mut rng = Normal::new(2026);
    for (design, pts) in designs() {
        let v: Vec<f64> = pts.iter().rev().map(|p| 1.0 / p.0).collect();
        let rel: Vec<f64> = pts.iter().rev().map(|p| p.1).collect();
        for truth in truths() {
            let exact = truth_construction(&truth, v[0], v[v.len() - 1]);
            let per = calibrate(&v, &rel, &truth, &methods, repeats, &rule, &mut rng);
            for (k, t) in per.iter().enumerate() {
                let ok = (t.n - t.failed).max(1) as f64;
                let row = serde_json::json!({
                    "design": design, "truth": truth.name, "method": format!("{:?}", methods[k]).to_lowercase(),
                    "repeats": t.n, "failed": t.failed,
                    "p_coex_true_pa": exact[0], "phi_gas_true": exact[1], "phi_liquid_true": exact[2],
                    "p_coex_rel_bias": t.rel_bias[0] / ok, "p_coex_mean_rel_err": t.rel_err[0] / ok,
                    "p_coex_within_2sigma": t.within2[0] as f64 / ok, "p_coex_rms_pull": (t.pull_sq[0] / ok).sqrt(),
                    "phi_gas_rel_bias": t.rel_bias[1] / ok, "phi_gas_within_2sigma": t.within2[1] as f64 / ok,
                    "phi_liquid_rel_bias": t.rel_bias[2] / ok, "phi_liquid_within_2sigma": t.within2[2] as f64 / ok,
                });
                println!("{row}");
                rows.push(row);
                tallies[k].add(t);
            }
        }
    }
    let mut summary = Vec::new();
    for (k, t) in tallies.iter().enumerate() {
        let ok = (t.n - t.failed).max(1) as f64;
        let s = serde_json::json!({
            "method": format!("{:?}", methods[k]).to_lowercase(), "repeats": t.n, "failed": t.failed,
            "p_coex_rel_bias": t.rel_bias[0] / ok, "p_coex_mean_rel_err": t.rel_err[0] / ok,
            "p_coex_within_2sigma": t.within2[0] as f64 / ok, "p_coex_rms_pull": (t.pull_sq[0] / ok).sqrt(),
            "phi_gas_rel_bias": t.rel_bias[1] / ok, "phi_gas_within_2sigma": t.within2[1] as f64 / ok,
            "phi_liquid_rel_bias": t.rel_bias[2] / ok, "phi_liquid_within_2sigma": t.within2[2] as f64 / ok,
        });
        println!("overall {s}");
        summary.push(s);
    }
    if let Ok(path) = std::env::var("GRANLOG_CALIBRATION_OUT") {
        let doc = serde_json::json!({
            "what": "equal-areas calibration: known P(v), quick-protocol sampling and noise (3 seeds, block errors from 8 blocks)",
            "point_error_rule": rule, "repeats_per_case": repeats, "posterior_samples": 100, "summary": summary, "cases": rows,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    }
    let gp = &summary[0];
    let f = |k: &str| gp[k].as_f64().unwrap();
    assert_eq!(gp["failed"], 0, "the GP fit found no loop in some repeats: {gp}");
    assert!(f("p_coex_rel_bias").abs() < 0.005, "P_EA biased: {gp}");
    // 2σ coverage near 95%: with n ≈ 200 repeats the binomial spread is ±1.5%.
    let cov = f("p_coex_within_2sigma");
    assert!((0.88..=0.995).contains(&cov), "P_EA coverage {cov}: {gp}");
    for key in ["phi_gas_within_2sigma", "phi_liquid_within_2sigma"] {
        assert!(f(key) >= 0.85, "{key} = {}: {gp}", f(key));
    }
}
