//! The work model: W_tot(𝒫) = ½ (g_l N_l* + g_g N_g*) v_p 𝒫², in J, with
//! g_i = −∂v/∂P at v_i* from the small-cell EOS (v dimensionless, so v_p
//! converts to volume), v_i* the EOS branch volumes at the long cell's P*,
//! and N_i* the mean particle numbers of the phases. If the fluctuations of
//! 𝒫 are governed by W_tot, p(𝒫) ∝ exp(−W_tot(𝒫)/Θ): a Gaussian, with
//! Θ = 2⟨W_tot⟩ the effective "temperature" of the fluctuations.
//!
//! That Gaussian comparison is partly circular (Θ is set from the measured
//! variance of 𝒫), so the model is also tested on a quantity it predicts
//! without a fitted parameter: at fixed total volume, a pressure change δ𝒫
//! compresses both phases by g_i N_i δ𝒫 (in particle volumes), and the
//! freed volume is taken up by particles passing from liquid to gas, each
//! gaining v_g* − v_l*. Hence
//! δN_g = [(g_l N_l* + g_g N_g*)/(v_g* − v_l*)] δ𝒫,
//! compared with the regression slope of N_g(t) = N − N_l(t) on 𝒫(t) over
//! block means of 20 windows ([`WORK_BLOCK_WINDOWS`]: over single windows
//! the slope is biased towards zero by the sampling noise of 𝒫).

mod eos_error;

pub use eos_error::{PredictionError, prediction_error};

use super::correlate::fluctuation_series;
use super::long::LongRun;
use super::maxwell::{SmoothEos, construct};
use super::runs::run_error;
use crate::error::{Error, Result};
use crate::stats::{block_means, mean};

/// A least-squares slope of autocorrelated pairs with an honest error.
#[derive(Debug, Clone, Copy)]
pub struct SlopeFit {
    pub slope: f64,
    pub err: f64,
    /// Integrated autocorrelation time of the slope's influence series, samples.
    pub tau: f64,
}

/// OLS slope of y on x, with the error of a sandwich (HAC) estimate: the
/// slope's deviation from the truth is mean(δx_t e_t)/var(x), e the
/// residuals, so its error is the error of the mean of the series δx_t e_t
/// divided by var(x), taken with the same blocked estimator as a run's mean
/// ([`run_error`]: Flyvbjerg–Petersen at blocks ≥ 2τ_int). For independent
/// pairs this is the usual (heteroscedasticity-robust) error; for
/// autocorrelated x and e it grows as their correlation times demand.
pub fn slope_with_error(x: &[f64], y: &[f64]) -> Option<SlopeFit> {
    let n = x.len().min(y.len());
    if n < 4 {
        return None;
    }
    let (mx, my) = (mean(&x[..n]), mean(&y[..n]));
    let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let slope = x[..n].iter().zip(&y[..n]).map(|(a, b)| (a - mx) * (b - my)).sum::<f64>() / sxx;
    let z: Vec<f64> = x[..n].iter().zip(&y[..n]).map(|(a, b)| (a - mx) * ((b - my) - slope * (a - mx))).collect();
    let e = run_error(&z);
    Some(SlopeFit { slope, err: e.err / (sxx / n as f64), tau: e.tau })
}

/// The slope of y on x when x carries noise independent from sample to
/// sample (a window's sampling noise in 𝒫) beside a slow signal: an
/// instrumental-variable estimate with the neighbours' mean z_t, the mean
/// of x over the [`IV_HALF_WIDTH`] samples each side of t beyond the
/// [`IV_GAP`] next to it (x_t and its neighbours left out), as
/// the instrument: β = Σ z̃ ỹ / Σ z̃ x̃ (tildes: means removed). z shares the
/// slow part of x_t but not its own noise, so the attenuation that biases
/// OLS towards 0 cancels; averaging 2K neighbours keeps the instrument strong
/// where the window noise dominates x. The [`IV_GAP`] samples next to t are
/// left out of z too: a window's noise is not independent of its
/// neighbours', and an instrument sharing it is biased towards OLS. Its error is that of
/// the mean of z̃_t (ỹ_t − β x̃_t), blocked beyond 2τ_int ([`run_error`]),
/// over mean(z̃ x̃). None for fewer than [`IV_MIN_SAMPLES`] or no slow part
/// (Σ z̃ x̃ ≤ 0: the instrument is too weak to say anything).
/// Samples each side of t in the instrument of [`iv_slope_with_error`]:
/// 6 windows, within the ~50-window correlation of the slow 𝒫 of the
/// 460 d cells, yet the mean of 12 noises; an even number, so that a
/// window-to-window alternation of 𝒫 (the period-2 bounce of a dense bed,
/// autocorrelation +0.9 at lag 2 in a 460 d cell at A = 2.4 d, φ̄ 0.065)
/// cancels in the instrument.
pub const IV_HALF_WIDTH: usize = 6;

/// Samples next to t left out of the instrument: the window noise of 𝒫 in
/// the event engine's 460 d cells has autocorrelation 0.40, 0.15–0.18 and
/// 0.05–0.10 at lags 1, 2, 3 once the slow part is removed (a 41-window
/// running mean), so its neighbours within 3 windows share x_t's noise.
/// With no gap, the IV slope came out at 0.39–0.86 of the prediction on
/// those runs, and at 0.97–1.43 from a gap of 3 on (docs/analysis.md).
pub const IV_GAP: usize = 3;

/// Fewest samples for [`iv_slope_with_error`].
pub const IV_MIN_SAMPLES: usize = 2 * (IV_GAP + IV_HALF_WIDTH) + 8;

pub fn iv_slope_with_error(x: &[f64], y: &[f64]) -> Option<SlopeFit> {
    iv_slope_gapped(x, y, IV_GAP, IV_HALF_WIDTH)
}

/// [`iv_slope_with_error`] with the instrument over `half` samples each
/// side beyond a gap of `gap` (the calibration compares gaps).
fn iv_slope_gapped(x: &[f64], y: &[f64], gap: usize, half: usize) -> Option<SlopeFit> {
    let n = x.len().min(y.len());
    let (g, k) = (gap, gap + half);
    if n < 2 * k + 8 {
        return None;
    }
    let z: Vec<f64> = (k..n - k).map(|t| (x[t - k..t - g].iter().sum::<f64>() + x[t + 1 + g..=t + k].iter().sum::<f64>()) / (2 * half) as f64).collect();
    let (x, y) = (&x[k..n - k], &y[k..n - k]);
    let (mx, my, mz) = (mean(x), mean(y), mean(&z));
    let szx: f64 = z.iter().zip(x).map(|(a, b)| (a - mz) * (b - mx)).sum::<f64>() / z.len() as f64;
    if !(szx > 0.0) {
        return None;
    }
    let slope = z.iter().zip(y).map(|(a, b)| (a - mz) * (b - my)).sum::<f64>() / z.len() as f64 / szx;
    let u: Vec<f64> = z.iter().zip(x.iter().zip(y)).map(|(a, (b, c))| (a - mz) * ((c - my) - slope * (b - mx))).collect();
    let e = run_error(&u);
    Some(SlopeFit { slope, err: e.err / szx, tau: e.tau })
}

/// The work model of one long run; `analyze work --json` writes it as it
/// is. Fields in the sorted order of their JSON keys ([`super::json`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Work {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub chi2_per_bin: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub effective_temperature_j: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub excess_kurtosis: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub fluctuation_std_pa: f64,
    #[serde(rename = "g_gas", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub g_gas_per_pa: f64,
    #[serde(rename = "g_liquid", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub g_liquid_per_pa: f64,
    pub histogram: Vec<HistogramBin>,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub mean_work_j: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub n_gas_star: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub n_liquid_star: f64,
    #[serde(rename = "p_star_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star_pa: f64,
    pub samples: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub skewness: f64,
    /// ½ (g_l N_l + g_g N_g) v_p, J/Pa².
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub stiffness_j_per_pa2: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub v_gas_star: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub v_liquid_star: f64,
    /// The errors-in-variables slope over the predicted: the model's verdict,
    /// with the error of the measured slope only (the EOS's is not in it).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_ratio: f64,
    /// The ratio's error from the prediction's EOS error
    /// (`work_slope_predicted_err`), beside `work_ratio_err`.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_ratio_eos_err: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_ratio_err: f64,
    /// Windows per block of the measured slope (20, or 1 for a short record).
    pub work_slope_block_windows: usize,
    /// The same regression on block means of `windows` consecutive windows:
    /// sampling noise in a window's 𝒫 biases the slope towards 0 (errors in
    /// the regressor), and averaging removes it, while a slow response of
    /// N_g shows as a slope that grows with the block.
    pub work_slope_blocks: Vec<BlockSlope>,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_err: f64,
    /// [`iv_slope_with_error`] of N_g on 𝒫 over single windows, particles per Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_iv: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_iv_err: f64,
    /// Regression slope of N_g(t) on 𝒫(t), particles per Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_measured: f64,
    /// (g_l N_l* + g_g N_g*)/(v_g* − v_l*), gas particles per Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_predicted: f64,
    /// The prediction's EOS error ([`prediction_error`]): its spread over
    /// the EOS fit's posterior curves ⊕ its largest shift under the other
    /// covariance families ⊕ the fit range's part
    /// (`work_slope_predicted_range_sys`); NaN where not computed or
    /// undetermined.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_predicted_err: f64,
    /// stat ⊕ model of [`prediction_error`], without the fit range's part:
    /// finite where the error was computed, so a null
    /// `work_slope_predicted_err` beside it means "undetermined", not "not
    /// computed".
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_predicted_fit_err: f64,
    /// The prediction's shift when the EOS fit leaves out its densest row,
    /// particles per Pa; NaN where the fit then has no prediction, or not
    /// computed.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_predicted_range_sys: f64,
    /// (measured − predicted)/err.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub work_slope_z: f64,
}

impl Work {
    /// With the prediction's EOS error `e` (of this run's prediction).
    pub fn with_eos_error(mut self, e: &PredictionError) -> Work {
        self.work_slope_predicted_err = e.total();
        self.work_slope_predicted_range_sys = e.range;
        self.work_slope_predicted_fit_err = e.stat.hypot(e.model);
        self.work_ratio_eos_err = (self.work_ratio * e.total() / self.work_slope_predicted).abs();
        self
    }
}

/// One bin of the histogram of 𝒫.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct HistogramBin {
    pub count: usize,
    /// Measured density, 1/Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub density_per_pa: f64,
    /// Bin centre, Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_fluct_pa: f64,
    /// Predicted density, 1/Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub predicted_per_pa: f64,
}

/// Windows (drive periods) averaged per point of the measured slope. A
/// window's 𝒫 carries sampling noise that is independent from window to
/// window, which biases a regression of N_g on it towards zero (errors in
/// the regressor); the phase response the model describes is slow. In the
/// 460 d cells of `reproduction/standard` the slope grows from ~55 (single
/// windows) to ~330 (5) and ~500 (20) particles/Pa, then changes within
/// its errors to 60 windows; 20 keeps about 30 points in a 10 s record.
pub const WORK_BLOCK_WINDOWS: usize = 20;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlockSlope {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub err: f64,
    pub samples: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub slope: f64,
    pub windows: usize,
}

/// [`slope_with_error`] of y on x over block means of each length in
/// `blocks` that leaves at least 8 points.
pub fn slopes_over_blocks(x: &[f64], y: &[f64], blocks: &[usize]) -> Vec<BlockSlope> {
    blocks
        .iter()
        .filter_map(|&b| {
            let (bx, by) = (block_means(x, b.max(1)), block_means(y, b.max(1)));
            let f = slope_with_error(&bx, &by)?;
            (bx.len() >= 8).then_some(BlockSlope { windows: b, samples: bx.len(), slope: f.slope, err: f.err })
        })
        .collect()
}

/// What the model predicts for one run from an EOS fit: the branch
/// volumes and compressibilities at the run's P*, and the slope.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Prediction {
    pub p_star: f64,
    pub vl: f64,
    pub vg: f64,
    pub gl: f64,
    pub gg: f64,
    pub nl: f64,
    pub ng: f64,
    /// (g_l N_l* + g_g N_g*)/(v_g* − v_l*), gas particles per Pa.
    pub slope: f64,
}

pub(crate) fn prediction(r: &LongRun, eos: &SmoothEos) -> Result<Prediction> {
    let c = construct(eos).map_err(|e| Error::Analysis(format!("work model needs the EOS loop: {e}")))?;
    let p_star = mean(&r.windows.iter().map(|w| w.p_bulk_pa).filter(|x| x.is_finite()).collect::<Vec<_>>());
    let vl = eos.solve(eos.v_min, c.v_spinodal_liquid, p_star);
    let vg = eos.solve(c.v_spinodal_gas, eos.v_max, p_star);
    let (Some(vl), Some(vg)) = (vl, vg) else {
        return Err(Error::Analysis(format!(
            "P* = {p_star:.4e} Pa does not cut both outer branches of the EOS (spinodal pressures {:.4e}, {:.4e} Pa)",
            c.p_spinodal_liquid, c.p_spinodal_gas
        )));
    };
    let (gl, gg) = (eos.compressibility(vl), eos.compressibility(vg));
    let nl = mean(&r.windows.iter().map(|w| w.n_liquid).collect::<Vec<_>>());
    let ng = r.meta.n_particles as f64 - nl;
    Ok(Prediction { p_star, vl, vg, gl, gg, nl, ng, slope: (gl * nl + gg * ng) / (vg - vl) })
}

pub fn work(r: &LongRun, eos: &SmoothEos, bins: usize) -> Result<Work> {
    let Prediction { p_star, vl, vg, gl, gg, nl, ng, slope: pred_slope } = prediction(r, eos)?;
    let k = 0.5 * (gl * nl + gg * ng) * r.meta.particle_volume_m3();
    let (p, _) = fluctuation_series(r);
    let n = p.len();
    if n < 6 {
        return Err(Error::Analysis(format!("{}: too few windows ({n}) for a distribution", r.path.display())));
    }
    let var = p.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let sd = var.sqrt();
    let skew = p.iter().map(|x| (x / sd).powi(3)).sum::<f64>() / n as f64;
    let kurt = p.iter().map(|x| (x / sd).powi(4)).sum::<f64>() / n as f64 - 3.0;
    let mean_w = k * var;
    let theta = 2.0 * mean_w;
    let (histogram, chi2_per_bin) = histogram(&p, k, theta, bins);
    let sl = slopes(r, p_star);
    let (ms, me, block, iv) = (sl.measured, sl.err, sl.block_windows, sl.iv);
    Ok(Work {
        p_star_pa: p_star,
        v_liquid_star: vl,
        v_gas_star: vg,
        g_liquid_per_pa: gl,
        g_gas_per_pa: gg,
        n_liquid_star: nl,
        n_gas_star: ng,
        stiffness_j_per_pa2: k,
        fluctuation_std_pa: sd,
        mean_work_j: mean_w,
        effective_temperature_j: theta,
        skewness: skew,
        excess_kurtosis: kurt,
        histogram,
        chi2_per_bin,
        samples: n,
        work_slope_predicted: pred_slope,
        work_slope_measured: ms,
        work_slope_err: me,
        work_slope_z: (ms - pred_slope) / me,
        work_ratio: iv.0 / pred_slope,
        work_ratio_err: iv.1 / pred_slope.abs(),
        work_ratio_eos_err: f64::NAN,
        work_slope_predicted_err: f64::NAN,
        work_slope_predicted_range_sys: f64::NAN,
        work_slope_predicted_fit_err: f64::NAN,
        work_slope_iv: iv.0,
        work_slope_iv_err: iv.1,
        work_slope_block_windows: block,
        work_slope_blocks: sl.blocks,
    })
}

/// The histogram of the fluctuations `p` in `bins` bins (at least 3) with
/// the density exp(−W/Θ) predicts for stiffness `k`, and χ² per bin over
/// the bins that expect at least 5 counts (NaN if none does).
fn histogram(p: &[f64], k: f64, theta: f64, bins: usize) -> (Vec<HistogramBin>, f64) {
    let n = p.len();
    let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let bins = bins.max(3);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in p {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    // Predicted density from exp(−W/Θ), normalised: a Gaussian of variance Θ/(2K).
    let pred_var = theta / (2.0 * k);
    let mut chi2 = 0.0;
    let mut used = 0;
    let histogram: Vec<HistogramBin> = counts
        .iter()
        .enumerate()
        .map(|(b, &cnt)| {
            let x = lo + (b as f64 + 0.5) * width;
            let pred = (-k * x * x / theta).exp() / (2.0 * std::f64::consts::PI * pred_var).sqrt();
            let expect = pred * width * n as f64;
            if expect >= 5.0 {
                chi2 += (cnt as f64 - expect).powi(2) / expect;
                used += 1;
            }
            HistogramBin { count: cnt, density_per_pa: cnt as f64 / (n as f64 * width), p_fluct_pa: x, predicted_per_pa: pred }
        })
        .collect();
    (histogram, if used > 0 { chi2 / used as f64 } else { f64::NAN })
}

/// The measured responses of N_g to 𝒫 = P − P*.
struct Slopes {
    /// The slope the model is judged by and its error (particles per Pa).
    measured: f64,
    err: f64,
    /// The windows per block it came from.
    block_windows: usize,
    blocks: Vec<BlockSlope>,
    /// The errors-in-variables slope over single windows and its error.
    iv: (f64, f64),
}

fn slopes(r: &LongRun, p_star: f64) -> Slopes {
    // Pairs (𝒫, N_g) from the windows that define 𝒫 (finite bulk pressure).
    let ok: Vec<_> = r.windows.iter().filter(|w| w.p_bulk_pa.is_finite()).collect();
    let n_total = r.meta.n_particles as f64;
    let pf: Vec<f64> = ok.iter().map(|w| w.p_bulk_pa - p_star).collect();
    let n_gas: Vec<f64> = ok.iter().map(|w| n_total - w.n_liquid).collect();
    let sf = slope_with_error(&pf, &n_gas);
    let per_window = sf.map_or((f64::NAN, f64::NAN), |f| (f.slope, f.err));
    let blocks = slopes_over_blocks(&pf, &n_gas, &[1, 5, WORK_BLOCK_WINDOWS, 60]);
    // The measured slope is the one over 20-window blocks where there are
    // enough of them (see WORK_BLOCK_WINDOWS), else over single windows.
    let iv = iv_slope_with_error(&pf, &n_gas).map_or((f64::NAN, f64::NAN), |f| (f.slope, f.err));
    let chosen = blocks.iter().find(|b| b.windows == WORK_BLOCK_WINDOWS);
    let (measured, err, block_windows) = match chosen {
        Some(b) => (b.slope, b.err, b.windows),
        None => (per_window.0, per_window.1, 1),
    };
    Slopes { measured, err, block_windows, blocks, iv }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::numeric::Normal;

    /// Median ratio of the IV slope to the truth, its 1σ and 2σ coverage
    /// (a missing estimate counts as a miss), the misses, and OLS's mean
    /// ratio, over 200 series like a 10 s record of 600 windows: a slow 𝒫
    /// (AR(1), τ ≈ 50 windows, σ 0.1 Pa) under window noise of 0.3 Pa
    /// (variance 9× the signal's, as the 55 → 500 particles/Pa growth of the
    /// block slope suggests) that is AR(1) with lag-1 correlation `rho`,
    /// N_g = β ξ + AR(1) noise, β = 500 per Pa.
    fn calibrate(rho: f64, gap: usize, half: usize) -> (f64, usize, usize, usize, f64) {
        let (beta, trials) = (500.0, 200);
        let (mut c1, mut c2, mut weak, mut ratios, mut sum_ols) = (0, 0, 0, Vec::new(), 0.0);
        for seed in 0..trials {
            let mut g = Normal::new(31 + seed);
            let (mut xi, mut e, mut w) = (0.0, 0.0, 0.0);
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for _ in 0..600 {
                xi = 0.98 * xi + 0.1 * (1.0f64 - 0.98 * 0.98).sqrt() * g.sample();
                e = 0.9 * e + 5.0 * g.sample();
                w = rho * w + 0.3 * (1.0 - rho * rho).sqrt() * g.sample();
                x.push(xi + w);
                y.push(beta * xi + e);
            }
            sum_ols += slope_with_error(&x, &y).unwrap().slope / beta;
            let Some(f) = iv_slope_gapped(&x, &y, gap, half) else {
                weak += 1;
                continue;
            };
            ratios.push(f.slope / beta);
            c1 += ((f.slope - beta).abs() <= f.err) as usize;
            c2 += ((f.slope - beta).abs() <= 2.0 * f.err) as usize;
        }
        // The median: a ratio estimator's mean is ruled by its rare weak-instrument tails.
        ratios.sort_by(f64::total_cmp);
        (ratios[ratios.len() / 2], c1, c2, weak, sum_ols / trials as f64)
    }

    #[test]
    fn the_instrumental_slope_is_unbiased_where_ols_is_attenuated() {
        let trials = 200.0;
        // White window noise: unbiased, intervals that cover.
        let (median, c1, c2, weak, ols) = calibrate(0.0, IV_GAP, IV_HALF_WIDTH);
        eprintln!("white window noise: IV median ratio {median:.3}, 1σ coverage {c1}/200, 2σ {c2}/200, no estimate {weak}; OLS mean ratio {ols:.3}");
        assert!(ols < 0.3, "OLS should be attenuated: {ols}");
        assert!((median - 1.0).abs() < 0.1, "IV bias {median}");
        assert!(c2 as f64 >= 0.9 * trials && c1 as f64 >= 0.58 * trials, "{c1} {c2}");
        // Noise correlated as in the 460 d cells (lag 1: 0.4): a residual
        // bias of about −10 % and intervals that cover less (docs/analysis.md
        // quotes both), against a median near 0.6 without the gap.
        let (median, c1, c2, weak, _) = calibrate(0.4, IV_GAP, IV_HALF_WIDTH);
        eprintln!("correlated window noise: IV median ratio {median:.3}, 1σ coverage {c1}/200, 2σ {c2}/200, no estimate {weak}");
        assert!((median - 1.0).abs() < 0.15, "IV bias {median}");
        assert!(c2 as f64 >= 0.75 * trials, "{c1} {c2}");
        // Without the gap, correlated window noise leaks into the instrument
        // and pulls the slope towards OLS: the reason for IV_GAP.
        let (median, ..) = calibrate(0.4, 0, IV_HALF_WIDTH);
        eprintln!("no gap, correlated noise: IV median ratio {median:.3}");
        assert!(median < 0.8, "{median}");
    }
}
