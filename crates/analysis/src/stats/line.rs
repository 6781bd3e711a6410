//! Straight-line fits y = a + b x.

/// A fitted line: (a, b, σ_a, σ_b, cov_ab, R²).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct LineFit {
    pub intercept: f64,
    pub slope: f64,
    pub intercept_err: f64,
    pub slope_err: f64,
    pub cov: f64,
    pub r_squared: f64,
}

/// Ordinary least squares; the parameter errors from the residual variance
/// s² = SS_res/(n − 2) (NaN for two points). None for fewer than two points,
/// unequal lengths or constant x.
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    let n = x.len();
    if n < 2 || n != y.len() {
        return None;
    }
    let mx = super::mean(x);
    let my = super::mean(y);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = x.iter().zip(y).map(|(a, b)| (b - intercept - slope * a).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    let s2 = if n > 2 { ss_res / (n - 2) as f64 } else { f64::NAN };
    let slope_var = s2 / sxx;
    let intercept_var = s2 * (1.0 / n as f64 + mx * mx / sxx);
    Some(LineFit {
        intercept,
        slope,
        intercept_err: intercept_var.sqrt(),
        slope_err: slope_var.sqrt(),
        cov: -mx * s2 / sxx,
        r_squared: if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { f64::NAN },
    })
}

/// A weighted fit and its χ²/dof (NaN with no degree of freedom).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct WeightedLineFit {
    pub fit: LineFit,
    pub chi2_per_dof: f64,
}

/// Weighted least squares with weights 1/σ², the parameter errors scaled by
/// sqrt(χ²/dof) when that exceeds 1: the scatter of the points then says
/// more than their own errors (the PDG's scale factor). R² is the weighted
/// one. None for fewer than two points, unequal lengths or a singular system
/// (constant x, a zero or non-finite σ).
pub fn weighted_line_fit(x: &[f64], y: &[f64], s: &[f64]) -> Option<WeightedLineFit> {
    let n = x.len();
    if n < 2 || y.len() != n || s.len() != n {
        return None;
    }
    let w: Vec<f64> = s.iter().map(|e| 1.0 / (e * e)).collect();
    let (sw, sx, sy) = (w.iter().sum::<f64>(), (0..n).map(|i| w[i] * x[i]).sum::<f64>(), (0..n).map(|i| w[i] * y[i]).sum::<f64>());
    let sxx: f64 = (0..n).map(|i| w[i] * x[i] * x[i]).sum();
    let sxy: f64 = (0..n).map(|i| w[i] * x[i] * y[i]).sum();
    let det = sw * sxx - sx * sx;
    if !(det > 0.0) || !det.is_finite() {
        return None;
    }
    let b = (sw * sxy - sx * sy) / det;
    let a = (sxx * sy - sx * sxy) / det;
    let chi2: f64 = (0..n).map(|i| w[i] * (y[i] - a - b * x[i]).powi(2)).sum();
    let dof = (n - 2) as f64;
    let chi2_per_dof = if n > 2 { chi2 / dof } else { f64::NAN };
    // f64::max ignores NaN: no degree of freedom leaves the errors unscaled.
    let scale = chi2_per_dof.max(1.0);
    let yw = sy / sw;
    let ss_tot: f64 = (0..n).map(|i| w[i] * (y[i] - yw).powi(2)).sum();
    let fit = LineFit {
        intercept: a,
        slope: b,
        intercept_err: (scale * sxx / det).sqrt(),
        slope_err: (scale * sw / det).sqrt(),
        cov: -scale * sx / det,
        r_squared: if ss_tot > 0.0 { 1.0 - chi2 / ss_tot } else { f64::NAN },
    };
    Some(WeightedLineFit { fit, chi2_per_dof })
}

#[cfg(test)]
mod tests {
    use super::*;

    const X: [f64; 6] = [0.5, 1.0, 2.0, 3.5, 4.0, 6.0];
    const Y: [f64; 6] = [1.1, 1.9, 4.2, 6.8, 8.1, 12.3];
    const S: [f64; 6] = [0.05, 0.1, 0.05, 0.15, 0.1, 0.2];
    // The reference numbers (printed by numpy 2.x / scipy 1.x, as quoted at each test).
    const OLS_REF: [f64; 6] = [2.0335937499999996, -0.028515624999998046, 0.04182242209909218, 0.14233967110478316, 0.9983110537209563, -0.004955825805664128];
    const WLS_REF: [f64; 7] = [2.013159797541576, 0.08869125090383176, 3.1404193781634206, 0.04181461445544756, 0.08899609938495512, -0.0029519488008766764, 0.23595776427584134];

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn ols_matches_scipy_linregress() {
        // scipy.stats.linregress(X, Y): slope, intercept, stderr,
        // intercept_stderr, rvalue²; cov from np.polyfit(X, Y, 1, cov=True).
        let f = line_fit(&X, &Y).unwrap();
        assert!(close(f.slope, OLS_REF[0]) && close(f.intercept, OLS_REF[1]), "{f:?}");
        assert!(close(f.slope_err, OLS_REF[2]) && close(f.intercept_err, OLS_REF[3]), "{f:?}");
        assert!(close(f.r_squared, OLS_REF[4]) && close(f.cov, OLS_REF[5]), "{f:?}");
        assert!(line_fit(&[1.0, 1.0], &[2.0, 3.0]).is_none());
    }

    #[test]
    fn weighted_fit_matches_numpy_with_its_chi2_scale() {
        // np.polyfit(X, Y, 1, w=1/S, cov='unscaled') for the parameters and
        // their unscaled covariance; χ²/dof from the residuals; the errors
        // here are scaled by sqrt(χ²/dof) because it exceeds 1.
        let f = weighted_line_fit(&X, &Y, &S).unwrap();
        assert!(close(f.fit.slope, WLS_REF[0]) && close(f.fit.intercept, WLS_REF[1]), "{f:?}");
        assert!(close(f.chi2_per_dof, WLS_REF[2]), "{f:?}");
        assert!(close(f.fit.slope_err, WLS_REF[3]) && close(f.fit.intercept_err, WLS_REF[4]), "{f:?}");
        assert!(close(f.fit.cov, WLS_REF[5]), "{f:?}");
        // Errors ten times larger: χ²/dof < 1 and the errors are the unscaled ones.
        let big: Vec<f64> = S.iter().map(|s| 10.0 * s).collect();
        let g = weighted_line_fit(&X, &Y, &big).unwrap();
        assert!(g.chi2_per_dof < 1.0 && close(g.fit.slope_err, WLS_REF[6]), "{g:?}");
        // Two points: an exact line, no degree of freedom.
        let h = weighted_line_fit(&X[..2], &Y[..2], &S[..2]).unwrap();
        assert!(h.chi2_per_dof.is_nan() && h.fit.slope_err.is_finite());
    }
}
