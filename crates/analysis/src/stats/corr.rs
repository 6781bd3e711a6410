//! Correlation functions of series sampled at equal intervals.

use super::mean;

/// Pearson's sample correlation coefficient of paired values (NaN when
/// either has no spread).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let (mx, my) = (mean(x), mean(y));
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    sxy / (sxx * syy).sqrt()
}

/// Normalised cross-correlation C(k) = ⟨δx(t) δy(t+k)⟩ / (σ_x σ_y) for
/// k = −max_lag..=max_lag (index max_lag is k = 0). Overlapping pairs only.
pub fn cross_correlation(x: &[f64], y: &[f64], max_lag: usize) -> Vec<f64> {
    let n = x.len().min(y.len());
    let mx = mean(&x[..n]);
    let my = mean(&y[..n]);
    let sx = (x[..n].iter().map(|v| (v - mx).powi(2)).sum::<f64>() / n as f64).sqrt();
    let sy = (y[..n].iter().map(|v| (v - my).powi(2)).sum::<f64>() / n as f64).sqrt();
    let max_lag = max_lag.min(n.saturating_sub(1));
    let mut out = Vec::with_capacity(2 * max_lag + 1);
    for l in -(max_lag as isize)..=(max_lag as isize) {
        let mut s = 0.0;
        let mut c = 0usize;
        for t in 0..n as isize {
            let u = t + l;
            if u < 0 || u >= n as isize {
                continue;
            }
            s += (x[t as usize] - mx) * (y[u as usize] - my);
            c += 1;
        }
        out.push(if c > 0 { s / c as f64 / (sx * sy) } else { f64::NAN });
    }
    out
}

/// Integrated autocorrelation time in samples, τ = ½ + Σ_{k≥1} ρ(k), with
/// Sokal's automatic window (stop at the first M ≥ 5 τ(M)).
pub fn autocorrelation_time(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 4 {
        return f64::NAN;
    }
    let m = mean(x);
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64;
    if !(var > 0.0) {
        return f64::NAN;
    }
    let mut tau = 0.5;
    for k in 1..n / 2 {
        let rho = (0..n - k).map(|t| (x[t] - m) * (x[t + k] - m)).sum::<f64>() / (n as f64 * var);
        tau += rho;
        if k as f64 >= 5.0 * tau {
            break;
        }
    }
    tau.max(0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_matches_numpy_corrcoef() {
        // numpy.corrcoef([1, 2, 3, 4, 5], [2, 1, 4, 3, 6])[0, 1]
        let r = super::pearson(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 6.0]);
        assert!((r - 0.8219949365267863).abs() < 1e-15, "{r}");
        assert!(super::pearson(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
    }

    #[test]
    fn tau_and_cross_correlation_match_numpy() {
        // numpy 2.x on the AR(1) series of block.rs's tests (φ = 0.9, 1000
        // samples): Sokal's window written out in Python; C(k) as
        // sum(dx[t]*dy[t+k])/count/(σx σy) with np.std (ddof=0), y = x shifted by 3.
        let x = crate::stats::block::tests::ar1(1000, 0.9);
        assert!((autocorrelation_time(&x) - 18.364733159238995).abs() < 1e-11);
        let y: Vec<f64> = (0..1000).map(|t| x[(t + 997) % 1000]).collect();
        const CORR_REF: [f64; 3] = [0.7697575119547464, 0.998368230554626, 0.6213736480677851];
        let c = cross_correlation(&x, &y, 5);
        assert!((c[5] - CORR_REF[0]).abs() < 1e-13 && (c[8] - CORR_REF[1]).abs() < 1e-13 && (c[2] - CORR_REF[2]).abs() < 1e-13, "{c:?}");
    }
}
