//! Fisher's combination of independent p-values.

/// Survival function of χ² with 2k degrees of freedom at x, in closed form:
/// e^{−x/2} Σ_{j<k} (x/2)^j / j!.
pub fn chi2_sf_even(x: f64, k: usize) -> f64 {
    let h = x / 2.0;
    let (mut term, mut s) = (1.0, 1.0);
    for j in 1..k {
        term *= h / j as f64;
        s += term;
    }
    ((-h).exp() * s).min(1.0)
}

/// Fisher's method: X = −2 Σ ln pᵢ is χ²_{2k} under the joint null of k
/// independent tests, so the combined p-value is its survival function at X.
/// A p-value of 0 (a test with no surrogate beyond it) is floored at 1e-300
/// so that X stays finite. NaN for no p-values.
pub fn fisher_combination(ps: &[f64]) -> f64 {
    if ps.is_empty() {
        return f64::NAN;
    }
    let x: f64 = -2.0 * ps.iter().map(|p| p.max(1e-300).ln()).sum::<f64>();
    chi2_sf_even(x, ps.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_scipy_combine_pvalues() {
        // scipy 1.x: stats.combine_pvalues(ps, method='fisher').pvalue, and
        // stats.chi2.sf(7.3, 6) for the survival function.
        const FISHER_REF: [f64; 4] = [0.0695157750039958, 0.5000000000000001, 0.004637287797820444, 0.2939921553986965];
        let cases: [(&[f64], f64); 3] = [(&[0.023, 0.4, 0.11, 0.7], FISHER_REF[0]), (&[0.5], FISHER_REF[1]), (&[1e-4, 0.9, 0.95], FISHER_REF[2])];
        for (ps, want) in cases {
            let got = fisher_combination(ps);
            assert!((got - want).abs() <= 1e-12 * want, "{ps:?}: {got} against {want}");
        }
        assert!((chi2_sf_even(7.3, 3) - FISHER_REF[3]).abs() < 1e-14);
        assert!(fisher_combination(&[]).is_nan());
    }
}
