//! The equal-areas (Maxwell) construction on P(v), done in v = 1/φ.
//!
//! Method (also in docs/analysis.md):
//! 1. Smooth fit. By default a Gaussian process of P in x = ln v
//!    ([`super::gp`]): Matérn-5/2 covariance plus a straight line, each
//!    point weighted by its own P_err, the amplitude and length scale
//!    averaged over their posterior. Chosen by the calibration study in
//!    `tests/maxwell_calibration.rs` (known loops, the quick protocol's
//!    sampling and noise), where a global polynomial missed the sharp
//!    gas-side peak. `--method chebyshev` keeps the older fit: a Chebyshev
//!    series in ln v whose degree minimises the leave-one-out error.
//! 2. Spinodals: the local minimum (liquid side, smaller v) and the local
//!    maximum (gas side) of the curve, from sign changes of dP/dv refined by
//!    bisection. Of several extrema the pair with the largest rise is the loop.
//! 3. Binodals: P_EA in (P(v_sl), P(v_sg)) such that with P(v_l) = P(v_g) =
//!    P_EA on the outer branches ∫_{v_l}^{v_g} (P − P_EA) dv = 0. That
//!    integral falls monotonically with P_EA, so bisection finds it.
//! 4. Errors. GP: the construction is repeated on curves drawn from the
//!    posterior (data noise, interpolation between points and the
//!    hyperparameters' spread), and their standard deviation is the
//!    statistical error; the model error is the largest shift of the
//!    result when the covariance family is changed (Matérn-3/2, squared
//!    exponential); the reported error is both in quadrature. Chebyshev:
//!    a parametric bootstrap at the selected degree, no model error.

use super::gp::{Gp, GridCurve, Kernel};
use crate::math::numeric::{ChebFit, Normal, bisect, integrate};
use crate::error::{Error, Result};

/// How P(v) is smoothed before the construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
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

fn valid_errors(p_err: Option<&[f64]>) -> Option<&[f64]> {
    p_err.filter(|e| e.iter().all(|s| *s > 0.0 && s.is_finite()))
}

impl SmoothEos {
    /// The default fit (Gaussian process).
    pub fn fit(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Result<SmoothEos> {
        Self::fit_method(v, p, p_err, EosMethod::Gp)
    }

    pub fn fit_method(v: &[f64], p: &[f64], p_err: Option<&[f64]>, method: EosMethod) -> Result<SmoothEos> {
        match method {
            EosMethod::Chebyshev => Self::fit_degree(v, p, p_err, None),
            EosMethod::Gp => Ok(Self::fit_gp(v, p, p_err, Kernel::Matern52)?.0),
        }
    }

    /// The GP fit with its posterior mean as the curve.
    pub fn fit_gp(v: &[f64], p: &[f64], p_err: Option<&[f64]>, kernel: Kernel) -> Result<(SmoothEos, Gp)> {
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
    /// The nine results by name (φ = 1/v).
    pub fn quantities(&self) -> Quantities {
        Quantities::from_array(self.values())
    }

    /// The same, as the resampling loops accumulate them.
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

/// The nine results of an equal-areas construction, by name: their values
/// (`Construction::quantities`) or one kind of their errors.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Quantities {
    pub p_coex: f64,
    pub v_liquid: f64,
    pub v_gas: f64,
    pub phi_liquid: f64,
    pub phi_gas: f64,
    pub v_spinodal_liquid: f64,
    pub v_spinodal_gas: f64,
    pub p_spinodal_liquid: f64,
    pub p_spinodal_gas: f64,
}

impl Quantities {
    /// From the [`KEYS`]-ordered array the resampling loops fill.
    pub fn from_array(a: [f64; 9]) -> Self {
        let [p_coex, v_liquid, v_gas, phi_liquid, phi_gas, v_spinodal_liquid, v_spinodal_gas, p_spinodal_liquid, p_spinodal_gas] = a;
        Quantities { p_coex, v_liquid, v_gas, phi_liquid, phi_gas, v_spinodal_liquid, v_spinodal_gas, p_spinodal_liquid, p_spinodal_gas }
    }

    pub fn to_array(&self) -> [f64; 9] {
        [
            self.p_coex,
            self.v_liquid,
            self.v_gas,
            self.phi_liquid,
            self.phi_gas,
            self.v_spinodal_liquid,
            self.v_spinodal_gas,
            self.p_spinodal_liquid,
            self.p_spinodal_gas,
        ]
    }

    /// (key, value) pairs, in [`KEYS`] order.
    pub fn named(&self) -> [(&'static str, f64); 9] {
        let a = self.to_array();
        std::array::from_fn(|k| (KEYS[k], a[k]))
    }
}

/// The JSON keys of [`Quantities`], in its field order.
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

/// How to run the construction.
#[derive(Debug, Clone, Copy)]
pub struct MaxwellOptions {
    pub method: EosMethod,
    /// Posterior curves (GP) or bootstrap replicates (Chebyshev).
    pub samples: usize,
    pub seed: u64,
    /// Densities to suggest for new runs (0: none).
    pub suggest: usize,
}

impl Default for MaxwellOptions {
    fn default() -> Self {
        MaxwellOptions { method: EosMethod::Gp, samples: 200, seed: 1, suggest: 0 }
    }
}

/// One data point against the fitted curve.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Residual {
    pub v: f64,
    pub p_pa: f64,
    pub p_err_pa: f64,
    pub p_fit_pa: f64,
    /// (P − P_fit)/P_err.
    pub pull: f64,
}

/// A density whose new run would most reduce σ(P_EA).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Suggestion {
    pub phi: f64,
    pub v: f64,
    /// The expected σ(P_EA) once this and the suggestions before it are
    /// run (linearised, at the most probable hyperparameters), Pa.
    pub expected_p_coex_err: f64,
}

/// Construction with errors.
#[derive(Debug, Clone)]
pub struct MaxwellResult {
    pub eos: SmoothEos,
    pub value: Construction,
    /// Total errors (statistical and model in quadrature).
    pub errors: Quantities,
    /// Standard deviations over the posterior curves or bootstrap replicates.
    pub stat_errors: Quantities,
    /// Largest shift under another covariance family (GP); 0 for Chebyshev.
    pub model_errors: Quantities,
    /// P_EA of each alternative covariance family (None: no loop).
    pub alternatives: Vec<(Kernel, Option<f64>)>,
    pub bootstrap_samples: usize,
    pub bootstrap_failures: usize,
    /// Where the resampling widths came from: "P_err" or "fit residuals".
    pub error_source: &'static str,
    pub n_points: usize,
    pub chi2_per_dof: f64,
    /// Parameters the fit spends: degree + 1, or the GP's tr(K (K+Σ)⁻¹).
    pub effective_parameters: f64,
    /// The most probable GP length scale, in ln v.
    pub length_scale_ln_v: Option<f64>,
    pub residuals: Vec<Residual>,
    pub suggest: Vec<Suggestion>,
    /// Linearised σ(P_EA) with the present points (the start of `suggest`).
    pub linear_p_coex_err: Option<f64>,
}

pub fn maxwell(v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<MaxwellResult> {
    maxwell_with(v, p, p_err, MaxwellOptions { samples, seed, ..MaxwellOptions::default() })
}

fn std_columns(acc: &[[f64; 9]]) -> [f64; 9] {
    let mut errors = [f64::NAN; 9];
    if acc.len() >= 2 {
        for k in 0..9 {
            let xs: Vec<f64> = acc.iter().map(|a| a[k]).collect();
            errors[k] = crate::math::stats::std_dev(&xs);
        }
    }
    errors
}

fn residuals(v: &[f64], p: &[f64], sigma: &[f64], fit: &[f64]) -> Vec<Residual> {
    (0..v.len())
        .map(|i| Residual { v: v[i], p_pa: p[i], p_err_pa: sigma[i], p_fit_pa: fit[i], pull: (p[i] - fit[i]) / sigma[i] })
        .collect()
}

pub fn maxwell_with(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    match o.method {
        EosMethod::Chebyshev => maxwell_chebyshev(v, p, p_err, o),
        EosMethod::Gp => maxwell_gp(v, p, p_err, o),
    }
}

fn maxwell_gp(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    let (eos, gp) = SmoothEos::fit_gp(v, p, p_err, Kernel::Matern52)?;
    let value = construct(&eos)?;
    let x: Vec<f64> = v.iter().map(|v| v.ln()).collect();
    let at_data = gp.mean(&x);
    let (sigma, error_source): (Vec<f64>, &'static str) = match valid_errors(p_err) {
        Some(e) => (e.to_vec(), "P_err"),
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

fn maxwell_chebyshev(v: &[f64], p: &[f64], p_err: Option<&[f64]>, o: MaxwellOptions) -> Result<MaxwellResult> {
    let eos = SmoothEos::fit_degree(v, p, p_err, None)?;
    let value = construct(&eos)?;
    let degree = eos.degree().unwrap_or(0);
    let (sigma, error_source): (Vec<f64>, &'static str) = match valid_errors(p_err) {
        Some(e) => (e.to_vec(), "P_err"),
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
        let sig = if error_source == "P_err" { Some(sigma.as_slice()) } else { None };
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

impl MaxwellResult {
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        let rows = self.value.quantities().named().into_iter().zip(self.errors.named()).zip(self.stat_errors.named()).zip(self.model_errors.named());
        for ((((key, value), (_, err)), (_, stat)), (_, model)) in rows {
            m.insert(key.into(), num(value));
            m.insert(format!("{key}_err"), num(err));
            m.insert(format!("{key}_stat_err"), num(stat));
            m.insert(format!("{key}_model_err"), num(model));
        }
        m.insert("model_err".into(), num(self.model_errors.p_coex));
        m.insert("fit_method".into(), self.eos.method().into());
        m.insert("fit_degree".into(), self.eos.degree().map_or(serde_json::Value::Null, |d| d.into()));
        m.insert("fit_kernel".into(), self.eos.kernel().map_or(serde_json::Value::Null, |k| k.name().into()));
        m.insert("fit_length_scale_ln_v".into(), self.length_scale_ln_v.map_or(serde_json::Value::Null, num));
        m.insert("fit_chi2_per_dof".into(), num(self.chi2_per_dof));
        m.insert("fit_effective_parameters".into(), num(self.effective_parameters));
        m.insert("n_points".into(), self.n_points.into());
        m.insert("bootstrap_samples".into(), self.bootstrap_samples.into());
        m.insert("bootstrap_failures".into(), self.bootstrap_failures.into());
        m.insert("error_source".into(), self.error_source.into());
        m.insert(
            "model_alternatives".into(),
            self.alternatives.iter().map(|(k, p)| serde_json::json!({"kernel": k.name(), "p_coex": p.map_or(serde_json::Value::Null, num)})).collect(),
        );
        m.insert("residuals".into(), serde_json::to_value(&self.residuals).unwrap_or_default());
        if !self.suggest.is_empty() {
            m.insert("suggest_phi".into(), self.suggest.iter().map(|s| num(s.phi)).collect());
            m.insert("suggest".into(), serde_json::to_value(&self.suggest).unwrap_or_default());
            m.insert("linear_p_coex_err".into(), self.linear_p_coex_err.map_or(serde_json::Value::Null, num));
        }
        serde_json::Value::Object(m)
    }
}

/// A JSON number, or null when not finite.
pub fn num(x: f64) -> serde_json::Value {
    if x.is_finite() { serde_json::Value::from(x) } else { serde_json::Value::Null }
}

/// Serialises an f64 the way [`num`] writes it: a number, or null when not
/// finite (`#[serde(serialize_with = "finite_or_null")]`).
pub fn finite_or_null<S: serde::Serializer>(x: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    if x.is_finite() { s.serialize_f64(*x) } else { s.serialize_unit() }
}
