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

/// Autocorrelation at `lag` of a series sampled on an integer grid with
/// gaps (`at[i]` the grid index of `x[i]`, increasing) once slow motion is
/// removed: each sample less the mean of the samples within `half` steps of
/// it (a running mean over 2·half + 1 steps, so what is left is motion
/// faster than about that), the samples whose window runs past either end
/// left out. Only pairs exactly `lag` steps apart count, so a gap never
/// joins two samples that were not neighbours. NaN for fewer than 3 pairs
/// or no spread.
pub fn detrended_autocorrelation(at: &[i64], x: &[f64], half: i64, lag: i64) -> f64 {
    let n = at.len().min(x.len());
    if n == 0 {
        return f64::NAN;
    }
    let (first, last) = (at[0], at[n - 1]);
    let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0);
    let mut resid: Vec<(i64, f64)> = Vec::with_capacity(n);
    for i in 0..n {
        while hi < n && at[hi] <= at[i] + half {
            sum += x[hi];
            hi += 1;
        }
        while at[lo] < at[i] - half {
            sum -= x[lo];
            lo += 1;
        }
        if at[i] - half >= first && at[i] + half <= last {
            resid.push((at[i], x[i] - sum / (hi - lo) as f64));
        }
    }
    let var = resid.iter().map(|r| r.1 * r.1).sum::<f64>() / resid.len() as f64;
    let (mut s, mut pairs, mut j) = (0.0, 0usize, 0usize);
    for &(a, e) in &resid {
        while j < resid.len() && resid[j].0 < a + lag {
            j += 1;
        }
        if j < resid.len() && resid[j].0 == a + lag {
            s += e * resid[j].1;
            pairs += 1;
        }
    }
    if pairs < 3 || !(var > 0.0) { f64::NAN } else { s / pairs as f64 / var }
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
    #[test]
    fn detrended_autocorrelation_tells_a_period_two_alternation_from_smooth_noise() {
        // A slow drift, plus an alternation that flips phase every 90 samples
        // (a bed bouncing at half the drive frequency, with slips), plus AR(1)
        // noise; and the same drift and noise without the alternation.
        let noise = crate::stats::block::tests::ar1(2000, 0.4);
        let at: Vec<i64> = (0..2000).collect();
        let drift = |t: usize| 3.0 * (t as f64 / 300.0).sin();
        let alt: Vec<f64> = (0..2000).map(|t| drift(t) + 2.0 * if (t / 90) % 2 == 0 { 1.0 } else { -1.0 } * if t % 2 == 0 { 1.0 } else { -1.0 } + noise[t]).collect();
        let plain: Vec<f64> = (0..2000).map(|t| drift(t) + noise[t]).collect();
        let (a1, a2) = (detrended_autocorrelation(&at, &alt, 20, 1), detrended_autocorrelation(&at, &alt, 20, 2));
        let (p1, p2) = (detrended_autocorrelation(&at, &plain, 20, 1), detrended_autocorrelation(&at, &plain, 20, 2));
        assert!(a2 > 0.7 && a1 < -0.5, "alternating: lag 1 {a1}, lag 2 {a2}");
        assert!(p1 > 0.2 && p2 < p1 && p2 < 0.3, "smooth: lag 1 {p1}, lag 2 {p2}");
        // A gap: the samples around it are not paired across it.
        let (at_gap, x_gap): (Vec<i64>, Vec<f64>) = at.iter().zip(&plain).filter(|(t, _)| !(1000..1003).contains(*t)).map(|(t, x)| (*t, *x)).unzip();
        let g1 = detrended_autocorrelation(&at_gap, &x_gap, 20, 1);
        assert!((g1 - p1).abs() < 0.02, "with a gap {g1}, without {p1}");
        assert!(detrended_autocorrelation(&at[..10], &plain[..10], 20, 1).is_nan(), "too short for its window");
    }
}
