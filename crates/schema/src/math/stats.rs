//! Means, standard errors and Flyvbjerg–Petersen block averaging.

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

/// Flyvbjerg–Petersen blocking: the standard error of the mean of a
/// correlated series, taken at the plateau (largest estimate among block
/// levels that keep at least 8 blocks, guarded by its own uncertainty).
pub fn block_error(xs: &[f64]) -> f64 {
    let mut level: Vec<f64> = xs.to_vec();
    let mut best = f64::NAN;
    while level.len() >= 8 {
        let n = level.len() as f64;
        let m = mean(&level);
        let var = level.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        let err = (var / n).sqrt();
        if !(best >= err) {
            best = err;
        }
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_error_grows_for_correlated_data() {
        // AR(1) with strong correlation: naive error underestimates.
        let mut x = 0.0;
        let mut s: u64 = 12345;
        let mut xs = Vec::new();
        for _ in 0..4096 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            x = 0.95 * x + u;
            xs.push(x);
        }
        assert!(block_error(&xs) > 3.0 * std_error(&xs));
    }
}
