//! The equal-areas (Maxwell) construction on P(v), done in v = 1/φ.
//!
//! Method (also in the README):
//! 1. Smooth fit. P is fitted as a Chebyshev series in x = ln v over the
//!    data's range, by weighted least squares with weights 1/P_err² (or
//!    1/P², relative weights, without errors). The degree (3…20) minimises
//!    the weighted leave-one-out cross-validation error, so dense exact data
//!    get a high degree and sparse noisy data a low one. ln v spreads the
//!    dilute points, which span decades of v, evenly over the fit interval.
//! 2. Spinodals: the local minimum (liquid side, smaller v) and the local
//!    maximum (gas side) of the fit, from sign changes of dP/dv refined by
//!    bisection. Of several extrema the pair with the largest rise is the loop.
//! 3. Binodals: P_EA in (P(v_sl), P(v_sg)) such that with P(v_l) = P(v_g) =
//!    P_EA on the outer branches ∫_{v_l}^{v_g} (P − P_EA) dv = 0. That
//!    integral falls monotonically with P_EA, so bisection finds it.
//! 4. Errors: parametric bootstrap. Each P_i is redrawn from N(P_i, P_err_i)
//!    (or, without P_err, from the fit's residual scatter), refitted at the
//!    selected degree and reconstructed; the standard deviation over the
//!    replicates is the error. Replicates without a loop are counted.

use super::numeric::{ChebFit, Normal, bisect, integrate};
use crate::error::{Error, Result};

/// A smooth P(v) from scattered points: P as a Chebyshev series in ln v.
#[derive(Debug, Clone)]
pub struct SmoothEos {
    fit: ChebFit,
    pub v_min: f64,
    pub v_max: f64,
}

pub const MIN_DEGREE: usize = 3;
pub const MAX_DEGREE: usize = 20;

impl SmoothEos {
    /// Fit with the degree chosen by cross-validation.
    pub fn fit(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Result<SmoothEos> {
        Self::fit_degree(v, p, p_err, None)
    }

    /// Weighted least squares of P against ln v; σ_i = P_err_i, or |P_i|
    /// (relative weights) without errors.
    pub fn fit_degree(v: &[f64], p: &[f64], p_err: Option<&[f64]>, degree: Option<usize>) -> Result<SmoothEos> {
        if v.len() < MIN_DEGREE + 3 {
            return Err(Error::Analysis(format!(
                "need at least {} EOS points for a smooth fit, got {}",
                MIN_DEGREE + 3,
                v.len()
            )));
        }
        if v.iter().any(|&x| !(x > 0.0 && x.is_finite())) || p.iter().any(|x| !x.is_finite()) {
            return Err(Error::Analysis("EOS points must have finite P and v > 0".into()));
        }
        let x: Vec<f64> = v.iter().map(|x| x.ln()).collect();
        let sigma: Vec<f64> = match p_err {
            Some(e) if e.iter().all(|s| *s > 0.0 && s.is_finite()) => e.to_vec(),
            _ => {
                let floor = 1e-12 * p.iter().map(|x| x.abs()).fold(0.0, f64::max);
                p.iter().map(|x| x.abs().max(floor).max(f64::MIN_POSITIVE)).collect()
            }
        };
        let fit = match degree {
            Some(d) => ChebFit::fit(&x, p, Some(&sigma), d),
            None => ChebFit::fit_cv(&x, p, Some(&sigma), MIN_DEGREE, MAX_DEGREE),
        }
        .ok_or_else(|| Error::Analysis("the EOS fit is singular (too few distinct v)".into()))?;
        let v_min = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let v_max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        Ok(SmoothEos { fit, v_min, v_max })
    }

    pub fn degree(&self) -> usize {
        self.fit.degree()
    }
    pub fn method(&self) -> &'static str {
        "chebyshev series of P in ln v, weighted least squares, degree by leave-one-out cross-validation"
    }

    pub fn p(&self, v: f64) -> f64 {
        self.fit.eval(v.ln())
    }

    pub fn dp_dv(&self, v: f64) -> f64 {
        self.fit.deriv(v.ln()) / v
    }

    /// Sample points, uniform in ln v.
    fn grid(&self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                (self.v_min.ln() + s * (self.v_max.ln() - self.v_min.ln())).exp()
            })
            .collect()
    }

    /// Curve samples for plotting.
    pub fn curve(&self, n: usize) -> Vec<(f64, f64)> {
        self.grid(n).into_iter().map(|v| (v, self.p(v))).collect()
    }

    /// ∫_a^b P dv, as ∫ P(e^x) e^x dx (smooth in x).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        integrate(a.ln(), b.ln(), 64, |x| self.fit.eval(x) * x.exp())
    }

    /// Local minima and maxima of P(v): (v, is_min).
    pub fn extrema(&self) -> Vec<(f64, bool)> {
        let g = self.grid(4001);
        let mut out = Vec::new();
        let d: Vec<f64> = g.iter().map(|&v| self.dp_dv(v)).collect();
        for k in 0..g.len() - 1 {
            if (d[k] < 0.0) != (d[k + 1] < 0.0) {
                if let Some(v) = bisect(g[k], g[k + 1], |v| self.dp_dv(v)) {
                    out.push((v, d[k] < 0.0));
                }
            }
        }
        out
    }

    /// v on [a, b] where P(v) = level.
    pub fn solve(&self, a: f64, b: f64, level: f64) -> Option<f64> {
        bisect(a, b, |v| self.p(v) - level)
    }

    /// −∂v/∂P at v (the compressibility g of the paper), 1/Pa.
    pub fn compressibility(&self, v: f64) -> f64 {
        -1.0 / self.dp_dv(v)
    }
}

/// The equal-areas result for one curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Construction {
    pub p_coex: f64,
    pub v_liquid: f64,
    pub v_gas: f64,
    pub v_spinodal_liquid: f64,
    pub v_spinodal_gas: f64,
    pub p_spinodal_liquid: f64,
    pub p_spinodal_gas: f64,
}

impl Construction {
    pub fn values(&self) -> [f64; 9] {
        [
            self.p_coex,
            self.v_liquid,
            self.v_gas,
            1.0 / self.v_liquid,
            1.0 / self.v_gas,
            self.v_spinodal_liquid,
            self.v_spinodal_gas,
            self.p_spinodal_liquid,
            self.p_spinodal_gas,
        ]
    }
}

pub const KEYS: [&str; 9] = [
    "p_coex",
    "v_liquid",
    "v_gas",
    "phi_liquid",
    "phi_gas",
    "v_spinodal_liquid",
    "v_spinodal_gas",
    "p_spinodal_liquid",
    "p_spinodal_gas",
];

/// Equal areas on a smooth curve.
pub fn construct(eos: &SmoothEos) -> Result<Construction> {
    let ext = eos.extrema();
    let mut best: Option<(f64, f64, f64)> = None;
    for (i, &(va, a_min)) in ext.iter().enumerate() {
        if !a_min {
            continue;
        }
        for &(vb, b_min) in &ext[i + 1..] {
            if b_min {
                continue;
            }
            let rise = eos.p(vb) - eos.p(va);
            if rise > 0.0 && best.is_none_or(|b| rise > b.2) {
                best = Some((va, vb, rise));
            }
        }
    }
    let Some((v_sl, v_sg, _)) = best else {
        return Err(Error::Analysis(format!(
            "no van der Waals loop: the fitted P(v) has no local minimum followed by a local maximum \
             on v = {:.4}..{:.4} (monotonic curve); no equal-areas construction exists",
            eos.v_min, eos.v_max
        )));
    };
    let (p_sl, p_sg) = (eos.p(v_sl), eos.p(v_sg));
    // The tie line must cut both outer branches inside the data.
    let lo = p_sl.max(eos.p(eos.v_max));
    let hi = p_sg.min(eos.p(eos.v_min));
    if !(hi > lo) {
        return Err(Error::Analysis(format!(
            "the EOS does not extend far enough past the loop: a tie line between P = {p_sl:.4e} and {p_sg:.4e} Pa \
             must meet both outer branches inside v = {:.4}..{:.4}; add points at smaller and larger v",
            eos.v_min, eos.v_max
        )));
    }
    let area = |level: f64| -> Option<(f64, f64, f64)> {
        let vl = eos.solve(eos.v_min, v_sl, level)?;
        let vg = eos.solve(v_sg, eos.v_max, level)?;
        Some((eos.integral(vl, vg) - level * (vg - vl), vl, vg))
    };
    let eps = 1e-9 * (hi - lo);
    let (a_lo, a_hi) = (area(lo + eps), area(hi - eps));
    let (Some(a_lo), Some(a_hi)) = (a_lo, a_hi) else {
        return Err(Error::Analysis("equal areas: the tie line does not meet the outer branches".into()));
    };
    if !(a_lo.0 > 0.0 && a_hi.0 < 0.0) {
        return Err(Error::Analysis(format!(
            "equal areas: no balancing pressure inside the sampled range (area {:.3e} at P = {lo:.4e}, {:.3e} at {hi:.4e}); \
             extend the EOS past the binodals",
            a_lo.0, a_hi.0
        )));
    }
    let p_coex = bisect(lo + eps, hi - eps, |l| area(l).map_or(f64::NAN, |a| a.0))
        .ok_or_else(|| Error::Analysis("equal areas: bisection failed".into()))?;
    let (_, v_liquid, v_gas) = area(p_coex).ok_or_else(|| Error::Analysis("equal areas: lost the tie line".into()))?;
    Ok(Construction { p_coex, v_liquid, v_gas, v_spinodal_liquid: v_sl, v_spinodal_gas: v_sg, p_spinodal_liquid: p_sl, p_spinodal_gas: p_sg })
}

/// Construction with bootstrap errors.
#[derive(Debug, Clone)]
pub struct MaxwellResult {
    pub eos: SmoothEos,
    pub value: Construction,
    /// Standard deviations over the bootstrap replicates, in KEYS order.
    pub errors: [f64; 9],
    pub bootstrap_samples: usize,
    pub bootstrap_failures: usize,
    /// Where the resampling widths came from: "P_err" or "fit residuals".
    pub error_source: &'static str,
    pub n_points: usize,
}

pub fn maxwell(v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<MaxwellResult> {
    let eos = SmoothEos::fit(v, p, p_err)?;
    let value = construct(&eos)?;
    let (sigma, error_source): (Vec<f64>, &'static str) = match p_err {
        Some(e) if e.iter().all(|x| *x > 0.0 && x.is_finite()) => (e.to_vec(), "P_err"),
        _ => {
            // Relative residual scatter of the fit.
            let dof = (v.len() as f64 - eos.degree() as f64 - 1.0).max(1.0);
            let s2: f64 = v.iter().zip(p).map(|(v, p)| ((p - eos.p(*v)) / p.abs().max(f64::MIN_POSITIVE)).powi(2)).sum::<f64>() / dof;
            (p.iter().map(|p| p.abs() * s2.sqrt()).collect(), "fit residuals")
        }
    };
    let mut rng = Normal::new(seed);
    let mut acc: Vec<[f64; 9]> = Vec::with_capacity(samples);
    let mut failures = 0;
    let mut pr = vec![0.0; p.len()];
    for _ in 0..samples {
        for i in 0..p.len() {
            pr[i] = p[i] + sigma[i] * rng.sample();
        }
        let sig = if error_source == "P_err" { Some(sigma.as_slice()) } else { None };
        match SmoothEos::fit_degree(v, &pr, sig, Some(eos.degree())).and_then(|e| construct(&e)) {
            Ok(c) => acc.push(c.values()),
            Err(_) => failures += 1,
        }
    }
    let mut errors = [f64::NAN; 9];
    if acc.len() >= 2 {
        for k in 0..9 {
            let xs: Vec<f64> = acc.iter().map(|a| a[k]).collect();
            errors[k] = crate::math::stats::std_dev(&xs);
        }
    }
    Ok(MaxwellResult { eos, value, errors, bootstrap_samples: samples, bootstrap_failures: failures, error_source, n_points: v.len() })
}

impl MaxwellResult {
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        let vals = self.value.values();
        for k in 0..9 {
            m.insert(KEYS[k].into(), num(vals[k]));
            m.insert(format!("{}_err", KEYS[k]), num(self.errors[k]));
        }
        m.insert("fit_method".into(), self.eos.method().into());
        m.insert("fit_degree".into(), self.eos.degree().into());
        m.insert("n_points".into(), self.n_points.into());
        m.insert("bootstrap_samples".into(), self.bootstrap_samples.into());
        m.insert("bootstrap_failures".into(), self.bootstrap_failures.into());
        m.insert("error_source".into(), self.error_source.into());
        serde_json::Value::Object(m)
    }
}

/// A JSON number, or null when not finite.
pub fn num(x: f64) -> serde_json::Value {
    if x.is_finite() { serde_json::Value::from(x) } else { serde_json::Value::Null }
}
