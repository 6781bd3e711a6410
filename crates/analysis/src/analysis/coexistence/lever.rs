//! The lever rule: f_l linear in φ̄ over the separated runs, extrapolated
//! to f_l = 0 (φ_g) and 1 (φ_l).

use super::{Coexistence, Estimate, ExcludedRun, excluded_runs};
use crate::analysis::json::Finite;
use crate::error::{Error, Result};
use crate::stats::{LineFit, WeightedLineFit, line_fit, weighted_line_fit};

/// Lever rule: linear fit of f_l against φ̄. Serialises as [`LeverJson`],
/// the `analyze lever --json` object.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(into = "LeverJson")]
pub struct Lever {
    pub fit: LineFit,
    pub phi_gas: f64,
    pub phi_gas_err: f64,
    pub phi_liquid: f64,
    pub phi_liquid_err: f64,
    pub points: Vec<LeverPoint>,
    /// Weighted by 1/σ(f_l)² (all errors finite and positive), else unweighted.
    pub weighted: bool,
    /// χ²/(n − 2) of the weighted fit (NaN unweighted).
    pub chi2_per_dof: f64,
    /// Runs left out as not separated.
    pub excluded: Vec<ExcludedRun>,
    /// Dividing-surface systematic of the end points: |φ from the fit of the
    /// equimolar f_l − φ from the fit of the tanh-midpoint f_l| (NaN without equimolar values).
    pub phi_gas_dividing_sys: f64,
    pub phi_liquid_dividing_sys: f64,
}

/// One separated run on the line (fields in the sorted order of their JSON keys).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct LeverPoint {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub f_liquid: f64,
    /// f_l with the interfaces at their equimolar surfaces.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub f_liquid_equimolar: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub f_liquid_err: f64,
    /// The run's own lever f_l, (φ̄ − φ_g)/(φ_l − φ_g) from its plateaus, and the
    /// liquid domains' share in f_l's departure from it (the gas's is 1 minus it).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub f_liquid_lever: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub f_shortfall_liquid_share: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_mean: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub residual: f64,
}

/// [`Lever`] by the keys of `analyze lever --json`: the fit's parameters at
/// the top level, `n_runs` the runs on the line. Fields in the sorted order
/// of their keys ([`crate::analysis::json`]).
/// A key an older granlog did not write reads as its default (numbers as NaN).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct LeverJson {
    pub chi2_per_dof: Finite,
    pub excluded_runs: Vec<ExcludedRun>,
    pub intercept: Finite,
    pub intercept_err: Finite,
    pub n_runs: usize,
    pub phi_gas: Finite,
    pub phi_gas_dividing_sys: Finite,
    pub phi_gas_err: Finite,
    pub phi_liquid: Finite,
    pub phi_liquid_dividing_sys: Finite,
    pub phi_liquid_err: Finite,
    pub points: Vec<LeverPoint>,
    pub r_squared: Finite,
    pub slope: Finite,
    pub slope_err: Finite,
    pub weighted: bool,
}

impl From<Lever> for LeverJson {
    fn from(l: Lever) -> Self {
        LeverJson {
            chi2_per_dof: Finite(l.chi2_per_dof),
            excluded_runs: l.excluded,
            intercept: Finite(l.fit.intercept),
            intercept_err: Finite(l.fit.intercept_err),
            n_runs: l.points.len(),
            phi_gas: Finite(l.phi_gas),
            phi_gas_dividing_sys: Finite(l.phi_gas_dividing_sys),
            phi_gas_err: Finite(l.phi_gas_err),
            phi_liquid: Finite(l.phi_liquid),
            phi_liquid_dividing_sys: Finite(l.phi_liquid_dividing_sys),
            phi_liquid_err: Finite(l.phi_liquid_err),
            points: l.points,
            r_squared: Finite(l.fit.r_squared),
            slope: Finite(l.fit.slope),
            slope_err: Finite(l.fit.slope_err),
            weighted: l.weighted,
        }
    }
}

/// Least separated runs the lever rule takes: two points fix a line, and a
/// third is the first that can test it.
pub const LEVER_MIN_RUNS: usize = 3;

/// The lever rule over the separated runs of `cs`; fails naming how many
/// were separated when fewer than [`LEVER_MIN_RUNS`].
pub fn lever_runs(cs: &[Coexistence]) -> Result<Lever> {
    let sep: Vec<&Coexistence> = cs.iter().filter(|c| c.separated).collect();
    let excluded = excluded_runs(cs);
    if sep.len() < LEVER_MIN_RUNS {
        let why: Vec<String> = excluded.iter().map(|x| format!("{}: {}", x.path, x.reason)).collect();
        return Err(Error::Analysis(format!(
            "the lever rule needs at least {LEVER_MIN_RUNS} separated runs, got {} separated of {}{}",
            sep.len(),
            cs.len(),
            if why.is_empty() { String::new() } else { format!(" (excluded: {})", why.join("; ")) }
        )));
    }
    let pts: Vec<(f64, Estimate)> = sep.iter().map(|c| (c.phi_mean, c.f_liquid)).collect();
    let equimolar: Vec<f64> = sep.iter().map(|c| c.f_liquid_equimolar.value).collect();
    let mut l = lever_dividing(&pts, &equimolar)?;
    l.excluded = excluded;
    for (p, c) in l.points.iter_mut().zip(&sep) {
        p.f_liquid_lever = c.f_liquid_lever;
        p.f_shortfall_liquid_share = c.f_shortfall_liquid_share;
    }
    Ok(l)
}

/// [`lever`] through `points` (φ̄, f_l at the tanh midpoints), with the
/// dividing-surface systematic of its end points: the same line through
/// each run's equimolar f_l (`equimolar[i]`, with point i's error), and
/// how far φ_g and φ_l move (NaN where an equimolar value is missing).
pub fn lever_dividing(points: &[(f64, Estimate)], equimolar: &[f64]) -> Result<Lever> {
    let mut l = lever(points)?;
    for (p, &e) in l.points.iter_mut().zip(equimolar) {
        p.f_liquid_equimolar = e;
    }
    let eq: Vec<(f64, Estimate)> = points.iter().zip(equimolar).map(|(p, &e)| (p.0, Estimate { value: e, err: p.1.err })).collect();
    if eq.len() == points.len() && eq.iter().all(|p| p.1.value.is_finite()) {
        if let Ok(e) = lever(&eq) {
            l.phi_gas_dividing_sys = (e.phi_gas - l.phi_gas).abs();
            l.phi_liquid_dividing_sys = (e.phi_liquid - l.phi_liquid).abs();
        }
    }
    Ok(l)
}

pub fn lever(points: &[(f64, Estimate)]) -> Result<Lever> {
    let mut distinct: Vec<f64> = points.iter().map(|p| p.0).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if distinct.len() < 2 || points.len() < LEVER_MIN_RUNS {
        return Err(Error::Analysis(format!(
            "the lever rule needs at least {LEVER_MIN_RUNS} runs at two or more mean densities, got {} runs at {} distinct",
            points.len(),
            distinct.len()
        )));
    }
    let x: Vec<f64> = points.iter().map(|p| p.0).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1.value).collect();
    let s: Vec<f64> = points.iter().map(|p| p.1.err).collect();
    let weighted = s.iter().all(|e| e.is_finite() && *e > 0.0);
    // The weighted fit's χ² scaling: the scatter between runs may say more than their own errors.
    let (fit, chi2_per_dof) = match weighted.then(|| weighted_line_fit(&x, &y, &s)).flatten() {
        Some(WeightedLineFit { fit, chi2_per_dof }) => (fit, chi2_per_dof),
        None => (line_fit(&x, &y).ok_or_else(|| Error::Analysis("lever rule: degenerate fit".into()))?, f64::NAN),
    };
    let weighted = chi2_per_dof.is_finite();
    let (a, b) = (fit.intercept, fit.slope);
    // φ at f = c is (c − a)/b; first-order propagation with the a–b covariance.
    let at = |c: f64| -> (f64, f64) {
        let phi = (c - a) / b;
        let (da, db) = (-1.0 / b, -(c - a) / (b * b));
        let var = da * da * fit.intercept_err.powi(2) + db * db * fit.slope_err.powi(2) + 2.0 * da * db * fit.cov;
        (phi, var.max(0.0).sqrt())
    };
    let (pg, pge) = at(0.0);
    let (pl, ple) = at(1.0);
    let pts = points
        .iter()
        .map(|(phi, f)| LeverPoint {
            phi_mean: *phi,
            f_liquid: f.value,
            f_liquid_equimolar: f64::NAN,
            f_liquid_err: f.err,
            f_liquid_lever: f64::NAN,
            f_shortfall_liquid_share: f64::NAN,
            residual: f.value - (a + b * phi),
        })
        .collect();
    Ok(Lever {
        fit,
        phi_gas: pg,
        phi_gas_err: pge,
        phi_liquid: pl,
        phi_liquid_err: ple,
        points: pts,
        weighted,
        chi2_per_dof,
        excluded: Vec::new(),
        phi_gas_dividing_sys: f64::NAN,
        phi_liquid_dividing_sys: f64::NAN,
    })
}
