//! Equal areas on van der Waals isotherms, against an independent solve of
//! the reduced vdW coexistence conditions.

use granlog_analysis::analysis::maxwell::{SmoothEos, construct, maxwell};
use granlog_schema::math::numeric::Normal;

mod common;

const T: f64 = 0.9;

fn p_vdw(v: f64) -> f64 {
    8.0 * T / (3.0 * v - 1.0) - 3.0 / (v * v)
}

/// ∫ P dv in closed form.
fn int_vdw(a: f64, b: f64) -> f64 {
    (8.0 * T / 3.0) * ((3.0 * b - 1.0) / (3.0 * a - 1.0)).ln() + 3.0 / b - 3.0 / a
}

/// Coexistence by Newton on the two conditions P(v_l) = P(v_g) and
/// ∫ P dv = P (v_g − v_l), with a numerical Jacobian.
fn vdw_coexistence() -> (f64, f64, f64) {
    let f = |x: [f64; 2]| -> [f64; 2] {
        let (l, g) = (x[0], x[1]);
        [p_vdw(l) - p_vdw(g), int_vdw(l, g) - p_vdw(g) * (g - l)]
    };
    let mut x = [0.6, 2.3];
    for _ in 0..100 {
        let f0 = f(x);
        let h = 1e-7;
        let mut j = [[0.0; 2]; 2];
        for k in 0..2 {
            let mut xp = x;
            xp[k] += h;
            let fp = f(xp);
            j[0][k] = (fp[0] - f0[0]) / h;
            j[1][k] = (fp[1] - f0[1]) / h;
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let dx = [(f0[0] * j[1][1] - f0[1] * j[0][1]) / det, (j[0][0] * f0[1] - j[1][0] * f0[0]) / det];
        x = [x[0] - dx[0], x[1] - dx[1]];
        if dx[0].abs() + dx[1].abs() < 1e-14 {
            break;
        }
    }
    (p_vdw(x[0]), x[0], x[1])
}

/// Spinodals from 4 T v³ = (3v − 1)², by bisection.
fn vdw_spinodals() -> (f64, f64) {
    let g = |v: f64| 4.0 * T * v * v * v - (3.0 * v - 1.0).powi(2);
    let bis = |mut a: f64, mut b: f64| {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (g(m) > 0.0) == (g(a) > 0.0) { a = m } else { b = m }
        }
        0.5 * (a + b)
    };
    (bis(0.45, 1.0), bis(1.0, 3.0))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn independent_reference_matches_published_values() {
    // Published reduced vdW coexistence at T_r = 0.9: P_r = 0.6470, v_l = 0.6034, v_g = 2.3488.
    let (p, l, g) = vdw_coexistence();
    assert!((p - 0.6470).abs() < 2e-4, "{p}");
    assert!((l - 0.6034).abs() < 2e-4, "{l}");
    assert!((g - 2.3488).abs() < 5e-4, "{g}");
}

#[test]
fn finely_sampled_isotherm_within_half_a_percent() {
    let (p0, l0, g0) = vdw_coexistence();
    let (sl, sg) = vdw_spinodals();
    let v: Vec<f64> = (0..300).map(|i| (0.5f64.ln() + (5.0f64.ln() - 0.5f64.ln()) * i as f64 / 299.0).exp()).collect();
    let p: Vec<f64> = v.iter().map(|&v| p_vdw(v)).collect();
    let eos = SmoothEos::fit(&v, &p, None).unwrap();
    let c = construct(&eos).unwrap();
    eprintln!(
        "fine: degree {} p {:.3e} vl {:.3e} vg {:.3e} sl {:.3e} sg {:.3e} (relative errors)",
        eos.label(),
        rel(c.p_coex, p0),
        rel(c.v_liquid, l0),
        rel(c.v_gas, g0),
        rel(c.v_spinodal_liquid, sl),
        rel(c.v_spinodal_gas, sg)
    );
    for (got, want) in [(c.p_coex, p0), (c.v_liquid, l0), (c.v_gas, g0), (c.v_spinodal_liquid, sl), (c.v_spinodal_gas, sg)] {
        assert!(rel(got, want) < 0.005, "got {got}, want {want}");
    }
    assert!(rel(c.p_spinodal_liquid, p_vdw(sl)) < 0.005 && rel(c.p_spinodal_gas, p_vdw(sg)) < 0.005);
}

#[test]
fn coarse_noisy_isotherm_within_three_percent() {
    let (p0, l0, g0) = vdw_coexistence();
    for seed in 1..=5u64 {
        let mut rng = Normal::new(seed);
        // 25 irregularly spaced points in ln v, 1% Gaussian noise on P with P_err given.
        let mut v: Vec<f64> = (0..25)
            .map(|i| {
                let jitter = 0.35 * rng.sample().clamp(-1.0, 1.0);
                let s = ((i as f64 + 0.5 + jitter) / 25.0).clamp(0.0, 1.0);
                (0.5f64.ln() + (5.0f64.ln() - 0.5f64.ln()) * s).exp()
            })
            .collect();
        v.sort_by(f64::total_cmp);
        let err: Vec<f64> = v.iter().map(|&v| 0.01 * p_vdw(v)).collect();
        let p: Vec<f64> = v.iter().zip(&err).map(|(&v, e)| p_vdw(v) + e * rng.sample()).collect();
        let r = maxwell(&v, &p, Some(&err), 100, seed).unwrap();
        let c = r.value;
        eprintln!(
            "seed {seed}: degree {} p {:+.4} vl {:+.4} vg {:+.4}  boot err p {:.4} vl {:.4} vg {:.4}",
            r.eos.label(),
            c.p_coex / p0 - 1.0,
            c.v_liquid / l0 - 1.0,
            c.v_gas / g0 - 1.0,
            r.errors.p_coex / p0,
            r.errors.v_liquid / l0,
            r.errors.v_gas / g0
        );
        assert!(rel(c.p_coex, p0) < 0.03, "seed {seed}: p {} vs {p0}", c.p_coex);
        assert!(rel(c.v_liquid, l0) < 0.03, "seed {seed}: v_l {} vs {l0}", c.v_liquid);
        assert!(rel(c.v_gas, g0) < 0.03, "seed {seed}: v_g {} vs {g0}", c.v_gas);
        // The bootstrap errors are real uncertainties: nonzero and not absurd.
        for (name, err, value) in [("p_coex", r.errors.p_coex, c.p_coex), ("v_liquid", r.errors.v_liquid, c.v_liquid), ("v_gas", r.errors.v_gas, c.v_gas)] {
            assert!(err > 0.0 && err < 0.05 * value, "{name}: error {err} of {value}");
        }
    }
}

#[test]
fn monotonic_curve_has_no_loop() {
    let v: Vec<f64> = (1..30).map(|i| i as f64).collect();
    let p: Vec<f64> = v.iter().map(|v| 2.0 / v + 0.1 / (v * v)).collect();
    let e = maxwell(&v, &p, None, 10, 1).unwrap_err();
    assert!(e.to_string().contains("no van der Waals loop"), "{e}");
}

/// The JSON object of a result: every method's keys, the suggestion keys
/// only when densities were suggested, and fields in sorted key order.
#[test]
fn result_serialises_with_sorted_keys() {
    use granlog_analysis::analysis::maxwell::{EosMethod, MaxwellOptions, maxwell_with};
    let v: Vec<f64> = (0..40).map(|i| (0.5f64.ln() + (5.0f64.ln() - 0.5f64.ln()) * i as f64 / 39.0).exp()).collect();
    let p: Vec<f64> = v.iter().map(|&v| p_vdw(v)).collect();
    let err: Vec<f64> = p.iter().map(|p| 0.005 * p.abs()).collect();
    for (method, suggest) in [(EosMethod::Gp, 0), (EosMethod::Gp, 2), (EosMethod::Chebyshev, 0)] {
        let r = maxwell_with(&v, &p, Some(&err), MaxwellOptions { method, samples: 20, seed: 1, suggest }).unwrap();
        common::assert_sorted_keys(&r);
        let j = serde_json::to_value(&r).unwrap();
        assert_eq!(j.get("suggest").is_some(), !r.suggest.is_empty(), "{method:?} suggest {suggest}");
        assert_eq!(j.get("linear_p_ea_err_pa").is_some(), !r.suggest.is_empty());
        assert_eq!(j["fit_kernel"].is_null(), method == EosMethod::Chebyshev);
        assert_eq!(j["fit_degree"].is_null(), method == EosMethod::Gp);
        assert!(j["p_ea_stat_err_pa"].as_f64().is_some() && j["model_err"].as_f64().is_some());
    }
}
