//! The inverse-variance weighted mean.

/// Σ wᵢ xᵢ / Σ wᵢ with wᵢ = 1/σᵢ², its error (Σ wᵢ)^(−½), and the χ²/dof
/// of the values about it (NaN for one value): a χ²/dof well above 1 says
/// the values scatter more than their errors, and the error understates.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct WeightedMean {
    pub value: f64,
    pub err: f64,
    pub chi2_per_dof: f64,
    /// Values used (those with a finite value and a finite positive error).
    pub n: usize,
}

/// The weighted mean of the (value, σ) pairs with a finite value and a
/// finite positive σ; None when there is none.
pub fn inverse_variance_mean(xs: &[(f64, f64)]) -> Option<WeightedMean> {
    let ok: Vec<&(f64, f64)> = xs.iter().filter(|(v, e)| v.is_finite() && *e > 0.0 && e.is_finite()).collect();
    if ok.is_empty() {
        return None;
    }
    let w: f64 = ok.iter().map(|(_, e)| 1.0 / (e * e)).sum();
    let value = ok.iter().map(|(v, e)| v / (e * e)).sum::<f64>() / w;
    let chi2: f64 = ok.iter().map(|(v, e)| ((v - value) / e).powi(2)).sum();
    let chi2_per_dof = if ok.len() > 1 { chi2 / (ok.len() - 1) as f64 } else { f64::NAN };
    Some(WeightedMean { value, err: (1.0 / w).sqrt(), chi2_per_dof, n: ok.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_numpy_average() {
        // numpy 2.x: np.average(v, weights=1/e**2), 1/sqrt(sum(1/e**2)),
        // sum(((v-m)/e)**2)/(n-1), for the finite pairs below.
        let xs = [(17.2, 0.05), (17.13, 0.02), (17.19, 0.04), (f64::NAN, 0.1), (17.0, 0.0)];
        const MEAN_REF: [f64; 3] = [17.148581560283688, 0.016843038421330378, 1.4964539007092845];
    let m = inverse_variance_mean(&xs).unwrap();
        assert_eq!(m.n, 3);
        assert!((m.value - MEAN_REF[0]).abs() < 1e-12, "{m:?}");
        assert!((m.err - MEAN_REF[1]).abs() < 1e-15, "{m:?}");
        assert!((m.chi2_per_dof - MEAN_REF[2]).abs() < 1e-10, "{m:?}");
        assert!(inverse_variance_mean(&[(1.0, f64::NAN)]).is_none());
    }
}
