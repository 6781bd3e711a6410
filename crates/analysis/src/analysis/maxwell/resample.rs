//! Step 4 of the construction: its errors, from the construction repeated
//! on posterior curves (GP) or on bootstrap replicates of the points
//! (Chebyshev), and the densities whose new runs would most reduce σ(P_EA).

use super::super::gp::{Gp, Kernel};
use super::smooth::{SmoothEos, grid_x, valid_errors};
use super::{Construction, MaxwellOptions, MaxwellResult, Quantities, Residual, Suggestion, construct};
use crate::error::Result;
use crate::math::numeric::Normal;

fn std_columns(acc: &[[f64; 9]]) -> [f64; 9] {
    let mut errors = [f64::NAN; 9];
    if acc.len() >= 2 {
        for k in 0..9 {
            let xs: Vec<f64> = acc.iter().map(|a| a[k]).collect();
            errors[k] = crate::stats::std_dev(&xs);
        }
    }
    errors
}

fn residuals(v: &[f64], p: &[f64], sigma: &[f64], fit: &[f64]) -> Vec<Residual> {
    (0..v.len())
        .map(|i| Residual { v: v[i], p_pa: p[i], p_err_pa: sigma[i], p_fit_pa: fit[i], pull: (p[i] - fit[i]) / sigma[i] })
        .collect()
}

pub(super) fn maxwell_gp(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    let (eos, gp) = SmoothEos::fit_gp(v, p, p_err, Kernel::Matern52)?;
    let value = construct(&eos)?;
    let x: Vec<f64> = v.iter().map(|v| v.ln()).collect();
    let at_data = gp.mean(&x);
    let (sigma, error_source): (Vec<f64>, &'static str) = match valid_errors(p_err) {
        Some(e) => (e.to_vec(), "p_err_pa"),
        None => {
            let r = gp.map_hyper().rel_noise;
            (p.iter().map(|p| r * p.abs()).collect(), "fit residuals")
        }
    };
    let res = residuals(v, p, &sigma, &at_data);
    let eff = gp.effective_parameters();
    let chi2: f64 = res.iter().map(|r| r.pull * r.pull).sum();
    let chi2_per_dof = chi2 / (v.len() as f64 - eff).max(1.0);

    let xs = grid_x(eos.v_min, eos.v_max);
    let mut rng = Normal::new(o.seed);
    let curves = gp.samples(&xs, o.samples, &mut rng);
    let mut acc = Vec::with_capacity(curves.len());
    let mut failures = o.samples - curves.len();
    for c in curves {
        match construct(&SmoothEos::from_grid(eos.v_min, eos.v_max, c, Some(Kernel::Matern52))) {
            Ok(c) => acc.push(c.values()),
            Err(_) => failures += 1,
        }
    }
    let stat = std_columns(&acc);
    let base = value.values();
    let mut model = [0.0f64; 9];
    let mut alternatives = Vec::new();
    for k in [Kernel::Matern32, Kernel::SquaredExponential] {
        let alt = SmoothEos::fit_gp(v, p, p_err, k).and_then(|(e, _)| construct(&e)).ok();
        if let Some(a) = alt {
            let av = a.values();
            for i in 0..9 {
                model[i] = model[i].max((av[i] - base[i]).abs());
            }
        }
        alternatives.push((k, alt.map(|a| a.p_coex)));
    }
    let errors: [f64; 9] = std::array::from_fn(|i| stat[i].hypot(model[i]));
    let (suggest, linear) = if o.suggest > 0 { suggest_points(&gp, &eos, &value, v, p, &sigma, o.suggest) } else { (Vec::new(), None) };
    Ok(MaxwellResult {
        eos,
        value,
        errors: Quantities::from_array(errors),
        stat_errors: Quantities::from_array(stat),
        model_errors: Quantities::from_array(model),
        alternatives,
        bootstrap_samples: o.samples,
        bootstrap_failures: failures,
        error_source,
        n_points: v.len(),
        chi2_per_dof,
        effective_parameters: eff,
        length_scale_ln_v: Some(gp.map_hyper().length * (x.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - x.iter().cloned().fold(f64::INFINITY, f64::min))),
        residuals: res,
        suggest,
        linear_p_coex_err: linear,
    })
}

/// Greedy choice of new densities: P_EA = ∫_{v_l}^{v_g} P dv / (v_g − v_l)
/// at equal areas, so to first order its variance is wᵀ Σ w with w the
/// quadrature weights of that mean over the posterior covariance Σ of the
/// curve on the grid; a new point at node c with noise σ_c removes
/// (wᵀ Σ e_c)² / (Σ_cc + σ_c²). Each new run's σ_c is the data's relative
/// P_err interpolated in ln v (a run like the present ones).
fn suggest_points(
    gp: &Gp,
    eos: &SmoothEos,
    c: &Construction,
    v: &[f64],
    p: &[f64],
    sigma: &[f64],
    count: usize,
) -> (Vec<Suggestion>, Option<f64>) {
    let xs = grid_x(eos.v_min, eos.v_max);
    let g = xs.len();
    let (mean, mut cov) = gp.map_mean_cov(&xs);
    let (xl, xg) = (c.v_liquid.ln(), c.v_gas.ln());
    let h = xs[1] - xs[0];
    let w: Vec<f64> = xs
        .iter()
        .map(|&x| {
            let inside = (x - xl).max(0.0).min(h).min((xg - x).max(0.0)) / h;
            let part = if x >= xl && x <= xg { 1.0 } else { inside };
            part * x.exp() * h / (c.v_gas - c.v_liquid)
        })
        .collect();
    // Relative errors of the data, interpolated in ln v.
    let xd: Vec<f64> = v.iter().map(|v| v.ln()).collect();
    let rel: Vec<f64> = sigma.iter().zip(p).map(|(s, p)| s / p.abs().max(f64::MIN_POSITIVE)).collect();
    let rel_at = |x: f64| -> f64 {
        let k = xd.iter().position(|&a| a >= x).unwrap_or(xd.len() - 1);
        if k == 0 {
            return rel[0];
        }
        let t = ((x - xd[k - 1]) / (xd[k] - xd[k - 1])).clamp(0.0, 1.0);
        rel[k - 1] + t * (rel[k] - rel[k - 1])
    };
    let var = |cov: &[f64]| -> f64 { (0..g).map(|a| w[a] * (0..g).map(|b| cov[a * g + b] * w[b]).sum::<f64>()).sum() };
    let start = var(&cov).max(0.0).sqrt();
    let mut out = Vec::new();
    for _ in 0..count {
        let sw: Vec<f64> = (0..g).map(|a| (0..g).map(|b| cov[a * g + b] * w[b]).sum()).collect();
        let mut best: Option<(usize, f64)> = None;
        for c in 0..g {
            let s2 = (rel_at(xs[c]) * mean[c]).powi(2);
            let gain = sw[c] * sw[c] / (cov[c * g + c] + s2);
            if best.is_none_or(|b| gain > b.1) {
                best = Some((c, gain));
            }
        }
        let Some((k, _)) = best else { break };
        let s2 = (rel_at(xs[k]) * mean[k]).powi(2);
        let den = cov[k * g + k] + s2;
        let col: Vec<f64> = (0..g).map(|a| cov[a * g + k]).collect();
        for a in 0..g {
            for b in 0..g {
                cov[a * g + b] -= col[a] * col[b] / den;
            }
        }
        let vk = xs[k].exp();
        out.push(Suggestion { phi: 1.0 / vk, v: vk, expected_p_coex_err: var(&cov).max(0.0).sqrt() });
    }
    (out, Some(start))
}

pub(super) fn maxwell_chebyshev(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    let eos = SmoothEos::fit_degree(v, p, p_err, None)?;
    let value = construct(&eos)?;
    let degree = eos.degree().unwrap_or(0);
    let (sigma, error_source): (Vec<f64>, &'static str) = match valid_errors(p_err) {
        Some(e) => (e.to_vec(), "p_err_pa"),
        None => {
            // Relative residual scatter of the fit.
            let dof = (v.len() as f64 - degree as f64 - 1.0).max(1.0);
            let s2: f64 = v.iter().zip(p).map(|(v, p)| ((p - eos.p(*v)) / p.abs().max(f64::MIN_POSITIVE)).powi(2)).sum::<f64>() / dof;
            (p.iter().map(|p| p.abs() * s2.sqrt()).collect(), "fit residuals")
        }
    };
    let mut rng = Normal::new(o.seed);
    let mut acc: Vec<[f64; 9]> = Vec::with_capacity(o.samples);
    let mut failures = 0;
    let mut pr = vec![0.0; p.len()];
    for _ in 0..o.samples {
        for i in 0..p.len() {
            pr[i] = p[i] + sigma[i] * rng.sample();
        }
        let sig = if error_source == "p_err_pa" { Some(sigma.as_slice()) } else { None };
        match SmoothEos::fit_degree(v, &pr, sig, Some(degree)).and_then(|e| construct(&e)) {
            Ok(c) => acc.push(c.values()),
            Err(_) => failures += 1,
        }
    }
    let errors = std_columns(&acc);
    let fit: Vec<f64> = v.iter().map(|&v| eos.p(v)).collect();
    let res = residuals(v, p, &sigma, &fit);
    let chi2: f64 = res.iter().map(|r| r.pull * r.pull).sum();
    Ok(MaxwellResult {
        eos,
        value,
        errors: Quantities::from_array(errors),
        stat_errors: Quantities::from_array(errors),
        model_errors: Quantities::default(),
        alternatives: Vec::new(),
        bootstrap_samples: o.samples,
        bootstrap_failures: failures,
        error_source,
        n_points: v.len(),
        chi2_per_dof: chi2 / (v.len() as f64 - degree as f64 - 1.0).max(1.0),
        effective_parameters: (degree + 1) as f64,
        length_scale_ln_v: None,
        residuals: res,
        suggest: Vec::new(),
        linear_p_coex_err: None,
    })
}
