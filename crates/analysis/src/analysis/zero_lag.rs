//! The pressure–interface correlation as a one-sided test at zero lag: the
//! prediction is a sign (P falls as the liquid grows), so the statistic is
//! the correlation of block means at lag 0, not a peak over many lags of a
//! narrow-band signal; and the low-frequency coherence beside it. Both are
//! judged against surrogates of the interface series that keep its power
//! spectrum (phase-randomised, seeded), so autocorrelation alone cannot make
//! them significant.

use super::correlate::phase_randomised;
use crate::math::numeric::Normal;
use crate::stats::{block_means, mean, pearson};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// Block length of the zero-lag test, windows (20 drive periods at the
/// default one-period window): longer than the pressure noise's correlation,
/// short enough to keep tens of blocks in a run.
pub const ZERO_LAG_BLOCK_WINDOWS: usize = 20;
/// Segments of the Welch estimate of the coherence.
const SEGMENTS: usize = 8;
/// The low band: the lowest non-zero frequencies of a segment, averaged.
const LOW_BINS: usize = 3;

/// The zero-lag test and the low-frequency coherence with their surrogate p-values.
#[derive(Debug, Clone, Copy)]
pub struct ZeroLag {
    /// Pearson correlation of block means of 𝒫 and δℓ at lag 0.
    pub correlation: f64,
    /// One-sided: (1 + #{surrogate correlation ≤ observed}) / (1 + N).
    pub p_value: f64,
    pub block_windows: usize,
    /// Mean magnitude-squared coherence over the low band.
    pub coherence_low: f64,
    pub coherence_p_value: f64,
    /// Upper edge of the low band, Hz.
    pub band_hz: f64,
}


/// Welch spectra of x and y (Hann-windowed segments, no overlap), mean
/// coherence |S_xy|²/(S_xx S_yy) over bins 1..=LOW_BINS.
struct Coherence {
    fft: std::sync::Arc<dyn rustfft::Fft<f64>>,
    m: usize,
    window: Vec<f64>,
    x_segments: Vec<Vec<Complex<f64>>>,
}

impl Coherence {
    fn new(planner: &mut FftPlanner<f64>, x: &[f64]) -> Option<Coherence> {
        let m = x.len() / SEGMENTS;
        if m < 2 * LOW_BINS + 2 {
            return None;
        }
        let window: Vec<f64> = (0..m).map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / m as f64).cos()).collect();
        let fft = planner.plan_fft_forward(m);
        let mut c = Coherence { fft, m, window, x_segments: Vec::new() };
        c.x_segments = c.segments(x);
        Some(c)
    }
    fn segments(&self, x: &[f64]) -> Vec<Vec<Complex<f64>>> {
        x.chunks_exact(self.m)
            .take(SEGMENTS)
            .map(|s| {
                let ms = mean(s);
                let mut b: Vec<Complex<f64>> = s.iter().zip(&self.window).map(|(v, w)| Complex::new((v - ms) * w, 0.0)).collect();
                self.fft.process(&mut b);
                b
            })
            .collect()
    }
    fn low(&self, y: &[f64]) -> f64 {
        let ys = self.segments(y);
        let mut total = 0.0;
        for k in 1..=LOW_BINS {
            let (mut sxy, mut sxx, mut syy) = (Complex::new(0.0, 0.0), 0.0, 0.0);
            for (a, b) in self.x_segments.iter().zip(&ys) {
                sxy += a[k] * b[k].conj();
                sxx += a[k].norm_sqr();
                syy += b[k].norm_sqr();
            }
            total += sxy.norm_sqr() / (sxx * syy);
        }
        total / LOW_BINS as f64
    }
}

/// The zero-lag test of 𝒫 (`p`) against δℓ (`l`), windows of `dt` s, with
/// `surrogates` phase-randomised versions of `l` drawn from `seed`. None
/// when the series are too short for 8 blocks.
pub fn zero_lag(p: &[f64], l: &[f64], dt: f64, block: usize, surrogates: usize, seed: u64) -> Option<ZeroLag> {
    let n = p.len().min(l.len());
    let (p, l) = (&p[..n], &l[..n]);
    let bp = block_means(p, block.max(1));
    if bp.len() < 8 {
        return None;
    }
    let stat = |y: &[f64]| pearson(&bp, &block_means(y, block.max(1)));
    let observed = stat(l);
    let mut planner = FftPlanner::new();
    let coh = Coherence::new(&mut planner, p);
    let coh_obs = coh.as_ref().map_or(f64::NAN, |c| c.low(l));
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    let mut lf: Vec<Complex<f64>> = l.iter().map(|v| Complex::new(*v, 0.0)).collect();
    fwd.process(&mut lf);
    let mut rng = Normal::new(seed);
    let (mut below, mut above) = (0usize, 0usize);
    for _ in 0..surrogates {
        let s = phase_randomised(l, &lf, inv.as_ref(), &mut rng);
        below += (stat(&s) <= observed) as usize;
        if let Some(c) = &coh {
            above += (c.low(&s) >= coh_obs * (1.0 - 1e-12)) as usize;
        }
    }
    let pv = |k: usize| if surrogates > 0 { (1 + k) as f64 / (1 + surrogates) as f64 } else { f64::NAN };
    Some(ZeroLag {
        correlation: observed,
        p_value: pv(below),
        block_windows: block,
        coherence_low: coh_obs,
        coherence_p_value: if coh.is_some() { pv(above) } else { f64::NAN },
        band_hz: coh.as_ref().map_or(f64::NAN, |c| LOW_BINS as f64 / (c.m as f64 * dt)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ar1(g: &mut Normal, n: usize, a: f64) -> Vec<f64> {
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = a * x + g.sample();
                x
            })
            .collect()
    }

    #[test]
    fn a_coupled_pair_is_significant_and_independent_ones_are_uniform() {
        // Independent AR(1) pairs (τ ≈ 10 windows): the one-sided p-value must
        // be about uniform (≤ 0.05 in about 5 % of trials). A pair with
        // 𝒫 = −0.3 δℓ + noise must come out significant.
        let trials = 100;
        let mut small = 0;
        for seed in 0..trials {
            let mut g = Normal::new(900 + seed);
            let (p, l) = (ar1(&mut g, 1200, 0.9), ar1(&mut g, 1200, 0.9));
            let z = zero_lag(&p, &l, 1.0 / 60.0, ZERO_LAG_BLOCK_WINDOWS, 199, 1).unwrap();
            small += (z.p_value <= 0.05) as usize;
        }
        eprintln!("independent pairs with p ≤ 0.05: {small} of {trials}");
        assert!(small <= 12, "{small} of {trials}");
        let mut g = Normal::new(5);
        let l = ar1(&mut g, 1200, 0.9);
        let p: Vec<f64> = l.iter().map(|x| -0.3 * x + 2.0 * g.sample()).collect();
        let z = zero_lag(&p, &l, 1.0 / 60.0, ZERO_LAG_BLOCK_WINDOWS, 199, 1).unwrap();
        assert!(z.correlation < 0.0 && z.p_value <= 0.01, "{z:?}");
        assert!(z.coherence_p_value <= 0.05, "{z:?}");
        // Deterministic: the same seed gives the same p-value.
        assert_eq!(z.p_value, zero_lag(&p, &l, 1.0 / 60.0, ZERO_LAG_BLOCK_WINDOWS, 199, 1).unwrap().p_value);
    }
}
