//! Pressure fluctuations against interface displacement (long cells).
//! 𝒫(t) = P̄(t) − P*, with P̄ the bulk pressure of a window and P* its time
//! mean; the displacement is δℓ(t) = ℓ(t) − ⟨ℓ⟩, ℓ the length of the liquid
//! (positive when the liquid grows, whichever end it sits at).

use super::long::LongRun;
use super::maxwell::num;
use super::numeric::{autocorrelation_time, cross_correlation};
use crate::error::{Error, Result};
use crate::math::stats::mean;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Correlation {
    pub dt_s: f64,
    pub lags_s: Vec<f64>,
    pub c: Vec<f64>,
    pub peak: f64,
    pub peak_lag_s: f64,
    pub c_zero: f64,
    pub tau_pressure_s: f64,
    pub tau_interface_s: f64,
    pub samples: usize,
    pub acf_pressure: Vec<f64>,
    pub acf_interface: Vec<f64>,
}

/// Correlation of two evenly sampled series (spacing dt), lags up to max_lag samples.
pub fn correlate_series(p: &[f64], l: &[f64], dt: f64, max_lag: usize) -> Result<Correlation> {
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
    Ok(Correlation {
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
    let (p, l) = fluctuation_series(r);
    let dt = r.meta.window_s;
    let max_lag = max_lag_s.map_or(p.len() / 4, |s| (s / dt).round() as usize).max(1);
    correlate_series(&p, &l, dt, max_lag).map_err(|e| Error::Analysis(format!("{}: {e}", r.path.display())))
}

impl Correlation {
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "peak": num(self.peak), "peak_lag_s": num(self.peak_lag_s), "c_zero": num(self.c_zero),
            "tau_pressure_s": num(self.tau_pressure_s), "tau_interface_s": num(self.tau_interface_s),
            "samples": self.samples, "dt_s": num(self.dt_s),
            "lags_s": self.lags_s.iter().map(|x| num(*x)).collect::<Vec<_>>(),
            "c": self.c.iter().map(|x| num(*x)).collect::<Vec<_>>(),
        })
    }
}
