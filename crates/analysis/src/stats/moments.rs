//! Means and standard errors of independent samples.

pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() { f64::NAN } else { xs.iter().sum::<f64>() / xs.len() as f64 }
}

/// Sample standard deviation (n − 1).
pub fn std_dev(xs: &[f64]) -> f64 {
    let n = xs.len();
    if n < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// Standard error of the mean of independent samples.
pub fn std_error(xs: &[f64]) -> f64 {
    std_dev(xs) / (xs.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_match_numpy() {
        // numpy 2.x: x.mean(), x.std(ddof=1), x.std(ddof=1)/sqrt(5)
        // for x = [1.5, 2.25, -0.5, 4.0, 3.125].
        let x = [1.5, 2.25, -0.5, 4.0, 3.125];
        assert!((mean(&x) - 2.075).abs() < 1e-15);
        assert!((std_dev(&x) - 1.717_556_403_731_766_8).abs() < 1e-14);
        assert!((std_error(&x) - 0.768_114_574_786_860_7).abs() < 1e-14);
        assert!(mean(&[]).is_nan() && std_dev(&[1.0]).is_nan());
    }
}
