//! Pressure fluctuations against interface displacement (long cells).
//! 𝒫(t) = P̄(t) − P*, with P̄ the bulk pressure of a window and P* its time
//! mean; the displacement is δℓ(t) = ℓ(t) − ⟨ℓ⟩, ℓ the length of the liquid
//! (positive when the liquid grows, whichever end it sits at).
//!
//! Two strongly autocorrelated series have large sample cross-correlations
//! by chance alone, so the peak |C| is judged against surrogates: the
//! interface series with its Fourier amplitudes kept and its phases drawn at
//! random (the same power spectrum, hence the same autocorrelation, but no
//! relation to the pressure), the peak taken over the same lags each time.
//! p = (1 + #{surrogate peak ≥ observed}) / (1 + N).

use super::long::LongRun;
use crate::stats::{autocorrelation_time, cross_correlation};
use crate::error::{Error, Result};
use crate::math::numeric::Normal;
use crate::stats::mean;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// Default number of surrogates (p resolves down to 1/1000).
pub const DEFAULT_SURROGATES: usize = 999;
/// Seed of the surrogate phases: fixed, so the p-value is reproducible.
pub const SURROGATE_SEED: u64 = 0x5EED_C0DE;
pub const SURROGATE_METHOD: &str = "phase-randomised interface series (FFT amplitudes kept, phases uniform), peak |C| over the same lags";

/// The correlation of one long run; `analyze correlate --json` writes it as
/// it is, without the autocorrelations. Fields in the sorted order of their
/// JSON keys ([`super::json`]).
/// A key an older granlog did not write reads as its default (numbers as NaN).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Correlation {
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub c: Vec<f64>,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub c_zero: f64,
    /// Mean low-frequency coherence of 𝒫 and δℓ ([`super::zero_lag`]), its
    /// surrogate p-value and the band's upper edge, Hz.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub coherence_low: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub coherence_low_band_hz: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub coherence_low_p_value: f64,
    /// Correlation of block means at lag 0 and its one-sided surrogate
    /// p-value for the predicted negative sign ([`super::zero_lag`]).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub correlation_zero_lag: f64,
    pub correlation_zero_lag_block_windows: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub correlation_zero_lag_p_value: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub dt_s: f64,
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub lags_s: Vec<f64>,
    /// Significance of |peak| against phase-randomised surrogates.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_value: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub peak: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub peak_lag_s: f64,
    pub samples: usize,
    /// How the surrogates were made ([`SURROGATE_METHOD`]).
    pub surrogate_method: String,
    pub surrogates: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub tau_interface_s: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub tau_pressure_s: f64,
    #[serde(skip)]
    pub acf_pressure: Vec<f64>,
    #[serde(skip)]
    pub acf_interface: Vec<f64>,
}

/// Peak |C(k)| over |k| ≤ max_lag, with C normalised as in
/// [`cross_correlation`] (overlapping pairs; means and σ of the whole series),
/// from FFTs of the zero-padded series. `xf` is the FFT of the padded,
/// mean-removed x, of length m ≥ 2n.
struct PeakCorr {
    m: usize,
    fwd: std::sync::Arc<dyn rustfft::Fft<f64>>,
    inv: std::sync::Arc<dyn rustfft::Fft<f64>>,
    xf: Vec<Complex<f64>>,
    sx: f64,
    n: usize,
    max_lag: usize,
}

impl PeakCorr {
    fn new(planner: &mut FftPlanner<f64>, x: &[f64], max_lag: usize) -> PeakCorr {
        let n = x.len();
        let m = (2 * n).next_power_of_two();
        let mx = mean(x);
        let sx = (x.iter().map(|v| (v - mx).powi(2)).sum::<f64>() / n as f64).sqrt();
        let (fwd, inv) = (planner.plan_fft_forward(m), planner.plan_fft_inverse(m));
        let mut xf: Vec<Complex<f64>> = x.iter().map(|v| Complex::new(v - mx, 0.0)).collect();
        xf.resize(m, Complex::new(0.0, 0.0));
        fwd.process(&mut xf);
        PeakCorr { m, fwd, inv, xf, sx, n, max_lag: max_lag.min(n.saturating_sub(1)) }
    }

    fn peak(&self, y: &[f64]) -> f64 {
        let (n, m) = (self.n, self.m);
        let my = mean(y);
        let sy = (y.iter().map(|v| (v - my).powi(2)).sum::<f64>() / n as f64).sqrt();
        let mut yf: Vec<Complex<f64>> = y.iter().map(|v| Complex::new(v - my, 0.0)).collect();
        yf.resize(m, Complex::new(0.0, 0.0));
        self.fwd.process(&mut yf);
        // Σ_t x_t y_{t+k} is the inverse transform of conj(X)·Y at index k (mod m).
        for (a, b) in yf.iter_mut().zip(&self.xf) {
            *a = b.conj() * *a;
        }
        self.inv.process(&mut yf);
        let norm = self.sx * sy * m as f64;
        let mut best = 0.0f64;
        for k in -(self.max_lag as isize)..=(self.max_lag as isize) {
            let idx = if k >= 0 { k as usize } else { (m as isize + k) as usize };
            let c = yf[idx].re / norm / (n - k.unsigned_abs()) as f64;
            best = best.max(c.abs());
        }
        best
    }
}

/// A surrogate of `y`: the same Fourier amplitudes, uniformly random phases
/// (conjugate-symmetric, so real; the mean and, for even n, the Nyquist term kept).
pub(super) fn phase_randomised(y: &[f64], yf: &[Complex<f64>], inv: &dyn rustfft::Fft<f64>, rng: &mut Normal) -> Vec<f64> {
    let n = y.len();
    let mut s = yf.to_vec();
    for k in 1..n.div_ceil(2) {
        // An isotropic Gaussian pair has a uniform angle.
        let phase = rng.sample().atan2(rng.sample());
        s[k] = Complex::from_polar(yf[k].norm(), phase);
        s[n - k] = s[k].conj();
    }
    inv.process(&mut s);
    s.iter().map(|c| c.re / n as f64).collect()
}

/// p-value of the observed peak |C| between `x` and `y` over |lag| ≤
/// max_lag against `surrogates` phase-randomised versions of `y`, seeded.
pub fn surrogate_p_value(x: &[f64], y: &[f64], max_lag: usize, surrogates: usize, seed: u64) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut planner = FftPlanner::new();
    let pc = PeakCorr::new(&mut planner, x, max_lag);
    let observed = pc.peak(y);
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    let mut yf: Vec<Complex<f64>> = y.iter().map(|v| Complex::new(*v, 0.0)).collect();
    fwd.process(&mut yf);
    let mut rng = Normal::new(seed);
    // A relative tolerance keeps a surrogate equal to the observed series
    // (up to rounding) counted as "at least as large".
    let above = (0..surrogates).filter(|_| pc.peak(&phase_randomised(y, &yf, inv.as_ref(), &mut rng)) >= observed * (1.0 - 1e-12)).count();
    (1 + above) as f64 / (1 + surrogates) as f64
}


/// Correlation of two evenly sampled series (spacing dt), lags up to max_lag samples.
pub fn correlate_series(p: &[f64], l: &[f64], dt: f64, max_lag: usize) -> Result<Correlation> {
    correlate_series_with(p, l, dt, max_lag, DEFAULT_SURROGATES)
}

/// As [`correlate_series`], with `surrogates` surrogates for the p-value (0: none, p NaN).
pub fn correlate_series_with(p: &[f64], l: &[f64], dt: f64, max_lag: usize, surrogates: usize) -> Result<Correlation> {
    let n = p.len().min(l.len());
    if n < 6 {
        return Err(Error::Analysis(format!("correlation needs at least 6 samples, got {n}")));
    }
    let max_lag = max_lag.min(n / 2);
    let c = cross_correlation(&p[..n], &l[..n], max_lag);
    let (mut best, mut k_best) = (0.0f64, max_lag);
    for (k, v) in c.iter().enumerate() {
        if v.abs() > best.abs() {
            best = *v;
            k_best = k;
        }
    }
    let acf = |x: &[f64]| -> Vec<f64> { cross_correlation(x, x, max_lag)[max_lag..].to_vec() };
    let zl = super::zero_lag::zero_lag(&p[..n], &l[..n], dt, super::zero_lag::ZERO_LAG_BLOCK_WINDOWS, surrogates, SURROGATE_SEED);
    let pick = |f: fn(&super::zero_lag::ZeroLag) -> f64| zl.as_ref().map_or(f64::NAN, f);
    Ok(Correlation {
        coherence_low: pick(|z| z.coherence_low),
        coherence_low_band_hz: pick(|z| z.band_hz),
        coherence_low_p_value: pick(|z| z.coherence_p_value),
        correlation_zero_lag: pick(|z| z.correlation),
        correlation_zero_lag_block_windows: super::zero_lag::ZERO_LAG_BLOCK_WINDOWS,
        correlation_zero_lag_p_value: pick(|z| z.p_value),
        dt_s: dt,
        lags_s: (0..c.len()).map(|k| (k as f64 - max_lag as f64) * dt).collect(),
        peak: best,
        peak_lag_s: (k_best as f64 - max_lag as f64) * dt,
        c_zero: c[max_lag],
        c,
        tau_pressure_s: autocorrelation_time(&p[..n]) * dt,
        tau_interface_s: autocorrelation_time(&l[..n]) * dt,
        samples: n,
        acf_pressure: acf(&p[..n]),
        acf_interface: acf(&l[..n]),
        p_value: if surrogates > 0 { surrogate_p_value(&p[..n], &l[..n], max_lag, surrogates, SURROGATE_SEED) } else { f64::NAN },
        surrogate_method: SURROGATE_METHOD.into(),
        surrogates,
    })
}

/// The two series of a long run: (𝒫, δℓ), both evenly sampled per window.
pub fn fluctuation_series(r: &LongRun) -> (Vec<f64>, Vec<f64>) {
    let ok: Vec<_> = r.windows.iter().filter(|w| w.p_bulk_pa.is_finite()).collect();
    let p: Vec<f64> = ok.iter().map(|w| w.p_bulk_pa).collect();
    let len: Vec<f64> = ok.iter().map(|w| w.f_liquid * r.meta.box_m[0]).collect();
    let (mp, ml) = (mean(&p), mean(&len));
    (p.iter().map(|x| x - mp).collect(), len.iter().map(|x| x - ml).collect())
}

pub fn correlate(r: &LongRun, max_lag_s: Option<f64>) -> Result<Correlation> {
    correlate_with(r, max_lag_s, DEFAULT_SURROGATES)
}

pub fn correlate_with(r: &LongRun, max_lag_s: Option<f64>, surrogates: usize) -> Result<Correlation> {
    let (p, l) = fluctuation_series(r);
    let dt = r.meta.window_s;
    let max_lag = max_lag_s.map_or(p.len() / 4, |s| (s / dt).round() as usize).max(1);
    correlate_series_with(&p, &l, dt, max_lag, surrogates).map_err(|e| Error::Analysis(format!("{}: {e}", r.path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_peak_equals_the_direct_cross_correlation() {
        let mut g = Normal::new(5);
        let x: Vec<f64> = (0..301).map(|_| g.sample()).collect();
        let y: Vec<f64> = (0..301).map(|t| if t >= 2 { x[t - 2] } else { 0.0 } + g.sample()).collect();
        let direct = cross_correlation(&x, &y, 30).iter().fold(0.0f64, |a, c| a.max(c.abs()));
        let pc = PeakCorr::new(&mut FftPlanner::new(), &x, 30);
        assert!((pc.peak(&y) - direct).abs() < 1e-12, "{} vs {direct}", pc.peak(&y));
    }

    #[test]
    fn surrogates_keep_the_amplitude_spectrum() {
        let mut g = Normal::new(6);
        let y: Vec<f64> = (0..200).map(|_| g.sample()).collect();
        let mut planner = FftPlanner::new();
        let (fwd, inv) = (planner.plan_fft_forward(200), planner.plan_fft_inverse(200));
        let mut yf: Vec<Complex<f64>> = y.iter().map(|v| Complex::new(*v, 0.0)).collect();
        fwd.process(&mut yf);
        let s = phase_randomised(&y, &yf, inv.as_ref(), &mut Normal::new(1));
        let mut sf: Vec<Complex<f64>> = s.iter().map(|v| Complex::new(*v, 0.0)).collect();
        fwd.process(&mut sf);
        for k in 0..200 {
            assert!((sf[k].norm() - yf[k].norm()).abs() < 1e-9 * (1.0 + yf[k].norm()), "bin {k}");
        }
        assert!(s.iter().zip(&y).any(|(a, b)| (a - b).abs() > 0.1), "the phases changed");
    }
}
