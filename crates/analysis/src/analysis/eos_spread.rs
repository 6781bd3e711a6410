//! The EOS fit's error in a quantity read off it (the work model's
//! predicted slope, the liquid's sound speed). It is made as P_EA's error
//! is (`maxwell`, step 4): the quantity repeated on curves drawn from the
//! GP's posterior (data noise, interpolation, hyperparameters), their
//! standard deviation the statistical part; the largest shift under the
//! other covariance families (Matérn-3/2, squared exponential) the model
//! part; and the fit range's part, the shift when the fit leaves out its
//! densest row (docs/claims.md: the liquid's density lies near the top of
//! the fitted range, and what the smoother does there is set by the rows
//! it has on either side).

use crate::analysis::gp::Kernel;
use crate::analysis::maxwell::{SmoothEos, grid_x};
use crate::error::Result;
use crate::math::numeric::Normal;

/// A quantity's value on the EOS fit and the parts of its EOS error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EosSpread {
    /// The value on the fit itself (Matérn-5/2, as the analyzers fit).
    pub value: f64,
    /// Standard deviation over the posterior curves where it exists.
    pub stat: f64,
    /// Largest |shift| under the other covariance families.
    pub model: f64,
    /// |shift| when the fit leaves out its densest row; NaN where it then
    /// has no value (the liquid's density past its densest row, or no
    /// loop): the error is then undetermined.
    pub range: f64,
    /// Posterior curves drawn, and those without a value.
    pub samples: usize,
    pub failures: usize,
}

impl EosSpread {
    /// stat ⊕ model ⊕ range; NaN where the range part is undetermined.
    pub fn total(&self) -> f64 {
        self.stat.hypot(self.model).hypot(self.range)
    }
}

/// The EOS error of `f` (a quantity read off a fit) from the EOS points
/// (v, p, p_err); `samples` posterior curves drawn with `seed`. An error of
/// `f` on the fit itself is returned; elsewhere a failure only leaves that
/// curve out.
pub fn eos_spread(v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64, f: impl Fn(&SmoothEos) -> Result<f64>) -> Result<EosSpread> {
    let (eos, gp) = SmoothEos::fit_gp(v, p, p_err, Kernel::Matern52)?;
    let base = f(&eos)?;
    let xs = grid_x(eos.v_min, eos.v_max);
    let mut rng = Normal::new(seed);
    let drawn = gp.samples(&xs, samples, &mut rng);
    let values: Vec<f64> = drawn
        .into_iter()
        .filter_map(|c| f(&SmoothEos::from_grid(eos.v_min, eos.v_max, c, Some(Kernel::Matern52))).ok())
        .filter(|s| s.is_finite())
        .collect();
    let stat = if values.len() >= 2 { crate::stats::std_dev(&values) } else { f64::NAN };
    let model = [Kernel::Matern32, Kernel::SquaredExponential]
        .into_iter()
        .filter_map(|k| SmoothEos::fit_gp(v, p, p_err, k).ok().and_then(|(e, _)| f(&e).ok()))
        .map(|q| (q - base).abs())
        .fold(0.0, f64::max);
    let range = without_densest(v, p, p_err)
        .and_then(|(v, p, e)| SmoothEos::fit_gp(&v, &p, e.as_deref(), Kernel::Matern52).ok())
        .and_then(|(e, _)| f(&e).ok())
        .map_or(f64::NAN, |q| (q - base).abs());
    Ok(EosSpread { value: base, stat, model, range, samples, failures: samples - values.len() })
}

/// The EOS points without the densest one (the smallest v).
type Rows = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);
fn without_densest(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Option<Rows> {
    let densest = (0..v.len()).min_by(|&a, &b| v[a].total_cmp(&v[b]))?;
    let keep = |x: &[f64]| -> Vec<f64> { x.iter().enumerate().filter(|&(i, _)| i != densest).map(|(_, &y)| y).collect() };
    Some((keep(v), keep(p), p_err.map(keep)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P = 10 + 400 φ² as (v, p, p_err), rows at `phis` with relative
    /// errors `rel`.
    fn table(phis: &[f64], rel: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let p = |phi: f64| 10.0 + 400.0 * phi * phi;
        let v: Vec<f64> = phis.iter().map(|f| 1.0 / f).collect();
        let pp: Vec<f64> = phis.iter().map(|&f| p(f)).collect();
        let e: Vec<f64> = pp.iter().map(|x| rel * x).collect();
        (v, pp, e)
    }

    /// dP/dv at φ 0.2 (v 5) read off the fit.
    fn slope_at_5(e: &SmoothEos) -> Result<f64> {
        if (e.v_min..=e.v_max).contains(&5.0) { Ok(e.dp_dv(5.0)) } else { Err(crate::error::Error::Analysis("v 5 outside the fit".into())) }
    }

    #[test]
    fn the_spread_grows_with_the_noise_and_is_undetermined_past_the_second_densest_row() {
        let phis = [0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.18, 0.2, 0.21, 0.22, 0.23, 0.24];
        let (v, p, e) = table(&phis, 0.002);
        let small = eos_spread(&v, &p, Some(&e), 50, 1, slope_at_5).unwrap();
        // dP/dv = dP/dφ · (−φ²) = −800 φ³ = −6.4 at φ 0.2.
        assert!((small.value + 6.4).abs() < 0.1 * 6.4, "{small:?}");
        assert!(small.stat > 0.0 && small.range.is_finite() && small.failures == 0, "{small:?}");
        let (v2, p2, e2) = table(&phis, 0.02);
        let large = eos_spread(&v2, &p2, Some(&e2), 50, 1, slope_at_5).unwrap();
        assert!(large.stat > 2.0 * small.stat, "{small:?} {large:?}");
        // Rows to φ 0.2 only: without the 0.2 row the fit ends at φ 0.18, and
        // v 5 lies outside it.
        let (v3, p3, e3) = table(&phis[..10], 0.002);
        let edge = eos_spread(&v3, &p3, Some(&e3), 50, 1, slope_at_5).unwrap();
        assert!(edge.value.is_finite() && edge.range.is_nan() && edge.total().is_nan(), "{edge:?}");
    }
}
