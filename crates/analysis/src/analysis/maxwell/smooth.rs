//! Step 1 of the construction: a smooth P(v) through the EOS points, as a
//! Gaussian process in ln v (the default) or a Chebyshev series in ln v.

use super::super::gp::{Gp, GridCurve, Kernel};
use crate::error::{Error, Result};
use crate::math::numeric::{ChebFit, bisect, integrate};

/// How P(v) is smoothed before the construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EosMethod {
    /// Gaussian-process regression in ln v (the default).
    #[default]
    Gp,
    /// Chebyshev series in ln v, degree by leave-one-out cross-validation.
    Chebyshev,
}

#[derive(Debug, Clone)]
enum Inner {
    Cheb(ChebFit),
    Grid(GridCurve),
}

/// A smooth P(v) from scattered points.
#[derive(Debug, Clone)]
pub struct SmoothEos {
    inner: Inner,
    method: EosMethod,
    kernel: Option<Kernel>,
    pub v_min: f64,
    pub v_max: f64,
}

pub const MIN_DEGREE: usize = 3;

pub const MAX_DEGREE: usize = 20;

/// Nodes of the grid a GP curve is represented on.
pub const GRID_NODES: usize = 161;

fn check_points(v: &[f64], p: &[f64], min: usize) -> Result<()> {
    if v.len() < min {
        return Err(Error::Analysis(format!("need at least {min} EOS points for a smooth fit, got {}", v.len())));
    }
    if v.iter().any(|&x| !(x > 0.0 && x.is_finite())) || p.iter().any(|x| !x.is_finite()) {
        return Err(Error::Analysis("EOS points must have finite P and v > 0".into()));
    }
    Ok(())
}

pub(super) fn valid_errors(p_err: Option<&[f64]>) -> Option<&[f64]> {
    p_err.filter(|e| e.iter().all(|s| *s > 0.0 && s.is_finite()))
}

impl SmoothEos {
    /// The default fit (Gaussian process).
    pub fn fit(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Result<SmoothEos> {
        Self::fit_method(v, p, p_err, EosMethod::Gp)
    }

    pub(crate) fn fit_method(v: &[f64], p: &[f64], p_err: Option<&[f64]>, method: EosMethod) -> Result<SmoothEos> {
        match method {
            EosMethod::Chebyshev => Self::fit_degree(v, p, p_err, None),
            EosMethod::Gp => Ok(Self::fit_gp(v, p, p_err, Kernel::Matern52)?.0),
        }
    }

    /// The GP fit with its posterior mean as the curve.
    pub(crate) fn fit_gp(v: &[f64], p: &[f64], p_err: Option<&[f64]>, kernel: Kernel) -> Result<(SmoothEos, Gp)> {
        check_points(v, p, MIN_DEGREE + 3)?;
        let x: Vec<f64> = v.iter().map(|v| v.ln()).collect();
        let gp = Gp::fit(&x, p, valid_errors(p_err), kernel)
            .ok_or_else(|| Error::Analysis("the EOS fit is singular (too few distinct v)".into()))?;
        let (v_min, v_max) = range(v);
        let xs = grid_x(v_min, v_max);
        let mean = gp.mean(&xs);
        let eos = Self::from_grid(v_min, v_max, mean, Some(kernel));
        Ok((eos, gp))
    }

    /// A curve from values at [`grid_x`] of (v_min, v_max).
    pub fn from_grid(v_min: f64, v_max: f64, y: Vec<f64>, kernel: Option<Kernel>) -> SmoothEos {
        let (x0, x1) = (v_min.ln(), v_max.ln());
        let h = (x1 - x0) / (y.len() - 1) as f64;
        SmoothEos { inner: Inner::Grid(GridCurve::new(x0, h, y)), method: EosMethod::Gp, kernel, v_min, v_max }
    }

    /// Weighted least squares of P against ln v; σ_i = P_err_i, or |P_i|
    /// (relative weights) without errors.
    pub fn fit_degree(v: &[f64], p: &[f64], p_err: Option<&[f64]>, degree: Option<usize>) -> Result<SmoothEos> {
        check_points(v, p, MIN_DEGREE + 3)?;
        let x: Vec<f64> = v.iter().map(|x| x.ln()).collect();
        let sigma: Vec<f64> = match valid_errors(p_err) {
            Some(e) => e.to_vec(),
            None => {
                let floor = 1e-12 * p.iter().map(|x| x.abs()).fold(0.0, f64::max);
                p.iter().map(|x| x.abs().max(floor).max(f64::MIN_POSITIVE)).collect()
            }
        };
        let fit = match degree {
            Some(d) => ChebFit::fit(&x, p, Some(&sigma), d),
            None => ChebFit::fit_cv(&x, p, Some(&sigma), MIN_DEGREE, MAX_DEGREE),
        }
        .ok_or_else(|| Error::Analysis("the EOS fit is singular (too few distinct v)".into()))?;
        let (v_min, v_max) = range(v);
        Ok(SmoothEos { inner: Inner::Cheb(fit), method: EosMethod::Chebyshev, kernel: None, v_min, v_max })
    }

    /// The Chebyshev degree (None for a GP curve).
    pub fn degree(&self) -> Option<usize> {
        match &self.inner {
            Inner::Cheb(f) => Some(f.degree()),
            Inner::Grid(_) => None,
        }
    }
    pub fn method_kind(&self) -> EosMethod {
        self.method
    }
    pub fn kernel(&self) -> Option<Kernel> {
        self.kernel
    }
    /// A short name for legends: "GP, matern-5/2" or "degree 7".
    pub fn label(&self) -> String {
        match (self.degree(), self.kernel) {
            (Some(d), _) => format!("Chebyshev degree {d}"),
            (None, Some(k)) => format!("GP, {}", k.name()),
            (None, None) => "GP".into(),
        }
    }
    pub fn method(&self) -> &'static str {
        match self.method {
            EosMethod::Chebyshev => "chebyshev series of P in ln v, weighted least squares, degree by leave-one-out cross-validation",
            EosMethod::Gp => "gaussian process of P in ln v (matern-5/2 plus a line), weights 1/P_err^2, hyperparameters marginalised",
        }
    }

    pub fn p(&self, v: f64) -> f64 {
        match &self.inner {
            Inner::Cheb(f) => f.eval(v.ln()),
            Inner::Grid(g) => g.eval_x(v.ln()),
        }
    }

    pub fn dp_dv(&self, v: f64) -> f64 {
        match &self.inner {
            Inner::Cheb(f) => f.deriv(v.ln()) / v,
            Inner::Grid(g) => g.deriv_x(v.ln()) / v,
        }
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
        match &self.inner {
            Inner::Cheb(f) => integrate(a.ln(), b.ln(), 64, |x| f.eval(x) * x.exp()),
            Inner::Grid(g) => g.integral_x(a.ln(), b.ln()),
        }
    }

    /// Local minima and maxima of P(v): (v, is_min).
    pub fn extrema(&self) -> Vec<(f64, bool)> {
        let g = self.grid(if matches!(self.inner, Inner::Grid(_)) { 4 * GRID_NODES } else { 4001 });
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

fn range(v: &[f64]) -> (f64, f64) {
    (v.iter().cloned().fold(f64::INFINITY, f64::min), v.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
}

/// The GP curves' nodes: [`GRID_NODES`] points uniform in ln v.
pub fn grid_x(v_min: f64, v_max: f64) -> Vec<f64> {
    let (a, b) = (v_min.ln(), v_max.ln());
    (0..GRID_NODES).map(|i| a + (b - a) * i as f64 / (GRID_NODES - 1) as f64).collect()
}
