//! Errors of the mean of correlated series by block averaging
//! (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)): the series is
//! averaged in blocks of 1, 2, 4, … samples, and the naive error of the block
//! means grows until the blocks are longer than the correlation time, where
//! it levels off at the true error of the mean.

use super::{autocorrelation_time, mean, std_error};

/// Fewest blocks a level may keep: with fewer, the block variance itself is
/// uncertain by more than ~25%.
pub const MIN_BLOCKS: usize = 8;

/// Means of consecutive blocks of `b` samples (a short last block dropped).
pub fn block_means(x: &[f64], b: usize) -> Vec<f64> {
    x.chunks_exact(b).map(|c| c.iter().sum::<f64>() / b as f64).collect()
}

/// Flyvbjerg–Petersen blocking over every level: the largest estimate among
/// the levels that keep at least [`MIN_BLOCKS`] blocks (the plateau, or
/// above it by the estimate's own noise). NaN for fewer than 8 samples.
pub fn block_error(xs: &[f64]) -> f64 {
    let mut level: Vec<f64> = xs.to_vec();
    let mut best = f64::NAN;
    while level.len() >= MIN_BLOCKS {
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

/// The error of the mean of one correlated series, and how it was had.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct RunError {
    /// Standard error of the mean, in the series' units.
    pub err: f64,
    /// Integrated autocorrelation time, samples (Sokal's window).
    pub tau: f64,
    /// Block length used, samples (0 when the τ formula was used).
    pub block: usize,
}

/// The largest Flyvbjerg–Petersen estimate among the levels whose blocks are
/// at least `min_len` samples and that keep at least [`MIN_BLOCKS`] blocks,
/// with the block length it came from.
fn blocked_beyond(xs: &[f64], min_len: f64) -> Option<(f64, usize)> {
    let mut level: Vec<f64> = xs.to_vec();
    let mut size = 1usize;
    let mut best: Option<(f64, usize)> = None;
    while level.len() >= MIN_BLOCKS {
        if size as f64 >= min_len {
            let e = std_error(&level);
            if best.is_none_or(|(b, _)| e > b) {
                best = Some((e, size));
            }
        }
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        size *= 2;
    }
    best
}

/// The error of the mean of `xs`: Flyvbjerg–Petersen blocking restricted to
/// block lengths ≥ 2τ_int (shorter blocks are correlated with their
/// neighbours and understate the error), taking the largest estimate among
/// those levels that keep at least 8 blocks (the plateau). When no such level
/// exists (a short or very correlated run), the asymptotic formula
/// sqrt(2 τ_int s² / n) is used instead. τ_int is floored at ½, so
/// uncorrelated data give the naive standard error; fewer than 4 samples
/// give the naive error (NaN for one sample).
pub fn run_error(xs: &[f64]) -> RunError {
    let n = xs.len();
    let tau = autocorrelation_time(xs);
    if !tau.is_finite() {
        return RunError { err: std_error(xs), tau: f64::NAN, block: 1 };
    }
    match blocked_beyond(xs, 2.0 * tau) {
        Some((err, block)) => RunError { err, tau, block },
        None => {
            let m = mean(xs);
            let s2 = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            RunError { err: (2.0 * tau * s2 / n as f64).sqrt(), tau, block: 0 }
        }
    }
}

/// The error of the mean with blocks no shorter than `min_len` samples (say,
/// a slow oscillation's period, which τ_int of a ringing series does not
/// bound) nor than 2τ_int: the Flyvbjerg–Petersen plateau over such levels;
/// when the series is too short for 8 of them, the naive error of the means
/// of blocks of exactly ⌈min_len⌉ samples, if there are at least 4 (an
/// estimate that is itself uncertain by ~1/sqrt(2(n_b − 1))); NaN otherwise.
pub fn block_error_beyond(xs: &[f64], min_len: f64) -> RunError {
    let tau = autocorrelation_time(xs);
    let need = if tau.is_finite() { min_len.max(2.0 * tau) } else { min_len };
    if let Some((err, block)) = blocked_beyond(xs, need) {
        return RunError { err, tau, block };
    }
    let b = (need.ceil().max(1.0)) as usize;
    let m = block_means(xs, b);
    if m.len() >= 4 { RunError { err: std_error(&m), tau, block: b } } else { RunError { err: f64::NAN, tau, block: b } }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// An AR(1) series x_t = φ x_{t−1} + u_t, u uniform on (−½, ½), from a
    /// 64-bit LCG: the same numbers in the Python reference below.
    pub(in crate::stats) fn ar1(n: usize, phi: f64) -> Vec<f64> {
        let (mut x, mut s, mut out) = (0.0, 12345u64, Vec::with_capacity(n));
        for _ in 0..n {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            x = phi * x + u;
            out.push(x);
        }
        out
    }

    #[test]
    fn block_error_grows_for_correlated_data() {
        let xs = ar1(4096, 0.95);
        assert!(block_error(&xs) > 3.0 * std_error(&xs));
    }

    #[test]
    fn blocking_matches_an_independent_numpy_implementation() {
        // numpy 2.x, the series regenerated with the same LCG in Python
        // integers; per level: x.reshape(-1, 2).mean(1) (odd tail dropped),
        // err = x.std(ddof=1)/sqrt(len) while len ≥ 8; the maximum over all
        // levels, over levels of block ≥ 16, and the means of 100-sample blocks.
        const BLOCK_REF: [f64; 5] = [0.10194369095693408, 0.10194369095693408, 64.0, 0.14073631903079373, 0.0035593219774896793];
        let xs = ar1(1000, 0.9);
        assert!((block_error(&xs) - BLOCK_REF[0]).abs() < 1e-13, "{}", block_error(&xs));
        let r = block_error_beyond(&xs, 16.0);
        assert!((r.err - BLOCK_REF[1]).abs() < 1e-13 && r.block == BLOCK_REF[2] as usize, "{r:?}");
        // 10 blocks of 100 cannot make 8 power-of-two blocks: exact blocks.
        let r = block_error_beyond(&xs, 100.0);
        assert!((r.err - BLOCK_REF[3]).abs() < 1e-13 && r.block == 100, "{r:?}");
        assert!(block_error_beyond(&xs, 300.0).err.is_nan());
        let m = block_means(&xs, 100);
        assert!(m.len() == 10 && (m[3] - BLOCK_REF[4]).abs() < 1e-14);
    }

    #[test]
    fn white_noise_gets_about_the_naive_error() {
        let xs: Vec<f64> = ar1(4096, 0.0);
        let e = run_error(&xs);
        assert!((e.err / std_error(&xs) - 1.0).abs() < 0.3, "{e:?}");
    }

    #[test]
    fn short_series_fall_back() {
        assert!(run_error(&[1.0]).err.is_nan());
        let e = run_error(&[1.0, 2.0, 1.5, 1.2, 0.9]);
        assert!(e.err > 0.0 && e.block == 0, "{e:?}");
    }
}
