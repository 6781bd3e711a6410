//! Fig. 4 beyond the per-phase means: the liquid slab's breathing mode
//! against its acoustic estimate, the test of "at each time, the average
//! pressures in the two phases are equal" at several block lengths, and P*'s
//! error with blocks longer than the breathing period (docs/analysis.md,
//! "Breathing and the pressure balance").
//!
//! A liquid slab against an end wall rings like a quarter-wave resonator
//! (a pressure node at its free surface, a velocity node at the wall): its
//! fundamental has the period 4L/c; a slab between two interfaces (free at
//! both ends) rings at 2L/c. The ringing does not decay within a run, so
//! block errors with blocks shorter than its period understate the errors of
//! means over the run.

use super::long::{LongRun, Phase};
use super::eos_spread::{EosSpread, eos_spread};
use super::maxwell::SmoothEos;
use crate::error::{Error, Result};
use crate::stats::{block_error_beyond, block_means, line_fit, mean, pearson};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// The block lengths, drive periods, of the pressure-balance test.
pub const BALANCE_BLOCK_PERIODS: [usize; 3] = [1, 20, 60];
/// Fewest whole oscillations within the span for a spectral peak to count.
const MIN_CYCLES: usize = 2;

/// The breathing mode: the strongest line in the spectrum of the total
/// liquid length, with at least two cycles in the span.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Breathing {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_period_s: f64,
    /// Half the periodogram's frequency resolution (½/T_span), propagated
    /// to the period: the peak's position is known to within a bin.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_period_err_s: f64,
    /// 4L/c for a slab at a wall, 2L/c for a slab between two interfaces,
    /// L the longest liquid domain's mean length.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_period_predicted_s: f64,
    /// The prediction's error from the EOS error of c
    /// (`sound_speed_err_m_per_s`); NaN where not computed or undetermined.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_period_predicted_err_s: f64,
    /// Amplitude of the total liquid length at the peak, m.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_amplitude_m: f64,
    /// Amplitude of the liquid's bulk pressure at the same frequency, Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub breathing_amplitude_pa: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub liquid_length_m: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub sound_speed_m_per_s: f64,
    /// EOS error of c (crate::analysis::eos_spread): posterior curves ⊕
    /// covariance families ⊕ fit range; NaN where not computed.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub sound_speed_err_m_per_s: f64,
    /// "eos" (c² = dP/dρ of the small-cell EOS at the liquid plateau's v) or
    /// "log" (the slope of the liquid's P against its mass density over the windows).
    pub sound_speed_source: String,
}

/// P_l − P_g over blocks of one length.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BalanceBlocks {
    pub periods: usize,
    pub blocks: usize,
    /// Mean of the block differences, Pa, and its error with blocks no
    /// shorter than this length nor than the breathing period.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_liquid_minus_gas_pa: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_liquid_minus_gas_err_pa: f64,
    /// RMS of the block differences, Pa: at equal pressures "at each time"
    /// it falls with the block length as the noise does.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub rms_pa: f64,
    /// Pearson correlation of the blocks' P_l and P_g (+1 if they move together).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub corr_liquid_gas: f64,
}

/// The breathing mode, the pressure balance and P* with long blocks.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Fig4 {
    #[serde(flatten)]
    pub breathing: Breathing,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_liquid_minus_gas_pa: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_liquid_minus_gas_err_pa: f64,
    pub p_liquid_minus_gas_blocks: Vec<BalanceBlocks>,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star_pa: f64,
    /// P*'s error with blocks no shorter than the breathing period, Pa.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star_err_breathing_pa: f64,
    /// Block length that error came from, windows.
    pub p_star_err_block_windows: usize,
}

/// The strongest periodogram line of `x` (mean removed) at k ≥ MIN_CYCLES:
/// its fractional bin (parabolic interpolation of ln power) and amplitude.
fn peak(x: &[f64]) -> Option<(f64, usize, f64)> {
    let n = x.len();
    if n < 4 * MIN_CYCLES {
        return None;
    }
    let spec = spectrum(x);
    let power: Vec<f64> = spec.iter().map(|c| c.norm_sqr()).collect();
    let k = (MIN_CYCLES..n / 2).max_by(|&a, &b| power[a].total_cmp(&power[b]))?;
    let frac = if k + 1 < n / 2 && k > 1 {
        let (a, b, c) = (power[k - 1].ln(), power[k].ln(), power[k + 1].ln());
        let den = a - 2.0 * b + c;
        if den < 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 }
    } else {
        0.0
    };
    Some((k as f64 + frac, k, line_amplitude(&power, k, n)))
}

/// Amplitude of a sinusoid whose power leaks over bins k−1..=k+1: for
/// a sin(2π f t) on a bin, |X_k|² = (N a / 2)².
fn line_amplitude(power: &[f64], k: usize, n: usize) -> f64 {
    let s: f64 = (k.saturating_sub(1)..=(k + 1).min(n / 2 - 1)).map(|j| power[j]).sum();
    2.0 * s.sqrt() / n as f64
}

fn spectrum(x: &[f64]) -> Vec<Complex<f64>> {
    let m = mean(x);
    let mut buf: Vec<Complex<f64>> = x.iter().map(|v| Complex::new(v - m, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(buf.len()).process(&mut buf);
    buf
}

/// Replaces non-finite values by the series mean (a gap would otherwise
/// break the equal spacing the spectrum needs).
fn filled(x: impl Iterator<Item = f64>) -> Vec<f64> {
    let v: Vec<f64> = x.collect();
    let m = mean(&v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>());
    v.into_iter().map(|x| if x.is_finite() { x } else { m }).collect()
}

/// c of the liquid, m/s: from the EOS at the liquid plateau's v, else from
/// the windows' liquid P against its mass density.
fn sound_speed(r: &LongRun, eos: Option<&SmoothEos>) -> (f64, &'static str) {
    let rho_s = r.meta.mass_kg / r.meta.particle_volume_m3();
    if let Some(e) = eos {
        return (eos_sound_speed(e, liquid_v(r), rho_s), "eos");
    }
    let (x, y): (Vec<f64>, Vec<f64>) =
        r.windows.iter().filter(|w| w.phi_liquid_plateau.is_finite() && w.p_liquid_pa.is_finite()).map(|w| (w.phi_liquid_plateau * rho_s, w.p_liquid_pa)).unzip();
    let c2 = line_fit(&x, &y).map_or(f64::NAN, |f| f.slope);
    (if c2 > 0.0 { c2.sqrt() } else { f64::NAN }, "log")
}

/// The liquid's mean v: its bulk plateau, or where a window has no bulk (a
/// liquid too short for one, dense cells), the tanh fit's value.
fn liquid_v(r: &LongRun) -> f64 {
    let phi: Vec<f64> = r.windows.iter().map(|w| if w.phi_liquid_plateau.is_finite() { w.phi_liquid_plateau } else { w.phi_liquid_fit }).collect();
    1.0 / mean(&phi.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>())
}

/// c = √(dP/dρ) of the EOS at `v`, m/s; NaN outside it or where dP/dρ ≤ 0.
fn eos_sound_speed(e: &SmoothEos, v: f64, rho_s: f64) -> f64 {
    // ρ = ρ_s/v, so dP/dρ = −(v²/ρ_s) dP/dv.
    let c2 = -v * v * e.dp_dv(v) / rho_s;
    if c2 > 0.0 && v >= e.v_min && v <= e.v_max { c2.sqrt() } else { f64::NAN }
}

/// The EOS error of the liquid's sound speed in `r` (the spread's `value`,
/// m/s), from the EOS points (v, p, p_err) the fit is made of.
pub fn sound_speed_error(r: &LongRun, v: &[f64], p: &[f64], p_err: Option<&[f64]>, samples: usize, seed: u64) -> Result<EosSpread> {
    let (vl, rho_s) = (liquid_v(r), r.meta.mass_kg / r.meta.particle_volume_m3());
    eos_spread(v, p, p_err, samples, seed, |e| {
        let c = eos_sound_speed(e, vl, rho_s);
        if c.is_finite() { Ok(c) } else { Err(Error::Analysis(format!("no sound speed: dP/dρ ≤ 0 or v = {vl:.4} outside the EOS at the liquid"))) }
    })
}

impl Breathing {
    /// With the EOS error `e` of the sound speed the prediction used: the
    /// period 4L/c or 2L/c has c's relative error (L is measured).
    pub fn with_sound_speed_error(mut self, e: &EosSpread) -> Breathing {
        self.sound_speed_err_m_per_s = e.total();
        self.breathing_period_predicted_err_s = (self.breathing_period_predicted_s * e.total() / self.sound_speed_m_per_s).abs();
        self
    }
}

/// The breathing mode of `r`'s liquid, from the total liquid length.
pub fn breathing(r: &LongRun, eos: Option<&SmoothEos>) -> Breathing {
    let len: Vec<f64> = filled(r.windows.iter().map(|w| w.f_liquid * r.meta.box_m[0]));
    let p_l = filled(r.windows.iter().map(|w| w.p_liquid_pa));
    let (c, source) = sound_speed(r, eos);
    let nd = r.domains.len();
    let slab = r
        .domains
        .iter()
        .enumerate()
        .filter(|(_, d)| d.phase == Phase::Liquid)
        .map(|(k, d)| (d.to_m - d.from_m, k == 0 || k + 1 == nd))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    breathing_of(&len, &p_l, r.meta.window_s, slab, (c, source))
}

/// The breathing mode from the liquid-length series `len` (m) and the
/// liquid pressure `p_l` (Pa), windows of `window_s`; `slab` the longest
/// liquid domain (length, at a wall), `c` its sound speed and its source.
pub fn breathing_of(len: &[f64], p_l: &[f64], window_s: f64, slab: Option<(f64, bool)>, (c, source): (f64, &str)) -> Breathing {
    let span = len.len() as f64 * window_s;
    let predicted = slab.map_or(f64::NAN, |(l, at_wall)| if at_wall { 4.0 * l / c } else { 2.0 * l / c });
    let (period, err, amp_m, amp_pa) = match peak(len) {
        Some((kf, k, a)) if kf > 0.0 => {
            let power_p: Vec<f64> = spectrum(p_l).iter().map(|c| c.norm_sqr()).collect();
            let t = span / kf;
            (t, t * t * 0.5 / span, a, line_amplitude(&power_p, k, p_l.len()))
        }
        _ => (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
    };
    Breathing {
        breathing_period_s: period,
        breathing_period_err_s: err,
        breathing_period_predicted_s: predicted,
        breathing_period_predicted_err_s: f64::NAN,
        breathing_amplitude_m: amp_m,
        breathing_amplitude_pa: amp_pa,
        liquid_length_m: slab.map_or(f64::NAN, |s| s.0),
        sound_speed_m_per_s: c,
        sound_speed_err_m_per_s: f64::NAN,
        sound_speed_source: source.to_string(),
    }
}


/// P_l − P_g over blocks of each of `block_periods` drive periods
/// (`per_period` windows each), errors with blocks no shorter than the block
/// nor than `breath_w` windows; and the same over single windows.
pub fn balance(pl: &[f64], pg: &[f64], per_period: f64, breath_w: f64, block_periods: &[usize]) -> (Vec<BalanceBlocks>, f64, f64) {
    let delta: Vec<f64> = pl.iter().zip(pg).map(|(l, g)| l - g).collect();
    let blocks = block_periods
        .iter()
        .map(|&p| {
            let w = ((p as f64 * per_period) as usize).max(1);
            let (bl, bg) = (block_means(pl, w), block_means(pg, w));
            let bd: Vec<f64> = bl.iter().zip(&bg).map(|(l, g)| l - g).collect();
            let e = block_error_beyond(&delta, (w as f64).max(breath_w));
            BalanceBlocks {
                periods: p,
                blocks: bd.len(),
                p_liquid_minus_gas_pa: mean(&bd),
                p_liquid_minus_gas_err_pa: e.err,
                rms_pa: (bd.iter().map(|x| x * x).sum::<f64>() / bd.len() as f64).sqrt(),
                corr_liquid_gas: if bd.len() >= 3 { pearson(&bl, &bg) } else { f64::NAN },
            }
        })
        .collect();
    (blocks, mean(&delta), block_error_beyond(&delta, breath_w).err)
}

/// Breathing, the P_l − P_g test at `block_periods` and P* with long blocks.
/// Windows without both phases' bulk pressure are left out of the balance.
pub fn fig4(r: &LongRun, eos: Option<&SmoothEos>, block_periods: &[usize]) -> Fig4 {
    let b = breathing(r, eos);
    let per_period = r.meta.drive_period_s().map_or(1.0, |t| (t / r.meta.window_s).round().max(1.0));
    let breath_w = if b.breathing_period_s.is_finite() { b.breathing_period_s / r.meta.window_s } else { 1.0 };
    let (pl, pg): (Vec<f64>, Vec<f64>) = r.windows.iter().filter(|w| w.p_liquid_pa.is_finite() && w.p_gas_pa.is_finite()).map(|w| (w.p_liquid_pa, w.p_gas_pa)).unzip();
    let (blocks, d, d_err) = balance(&pl, &pg, per_period, breath_w, block_periods);
    let p: Vec<f64> = r.windows.iter().map(|w| w.p_bulk_pa).filter(|x| x.is_finite()).collect();
    let ep = block_error_beyond(&p, breath_w);
    Fig4 {
        breathing: b,
        p_liquid_minus_gas_pa: d,
        p_liquid_minus_gas_err_pa: d_err,
        p_liquid_minus_gas_blocks: blocks,
        p_star_pa: mean(&p),
        p_star_err_breathing_pa: ep.err,
        p_star_err_block_windows: ep.block,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::numeric::Normal;

    const WINDOW_S: f64 = 1.0 / 60.0;
    const N: usize = 1800;

    /// AR(1) noise of unit-scale innovations times `sd`, correlation `a` per window.
    fn ar1(g: &mut Normal, a: f64, sd: f64) -> Vec<f64> {
        let mut x = 0.0;
        (0..N)
            .map(|_| {
                x = a * x + sd * g.sample();
                x
            })
            .collect()
    }

    fn sine(period_s: f64, amp: f64, phase: f64) -> Vec<f64> {
        (0..N).map(|k| amp * (std::f64::consts::TAU * k as f64 * WINDOW_S / period_s + phase).sin()).collect()
    }

    #[test]
    fn breathing_period_and_amplitude_are_recovered_from_a_noisy_slab() {
        // A 30 s run, a 2.7 s mode of 2 mm in the liquid length on AR(1)
        // noise of the same size; the period's stated error must cover the truth.
        let (truth, amp) = (2.7, 2e-3);
        let (mut covered, trials) = (0, 40);
        for seed in 0..trials {
            let mut g = Normal::new(100 + seed);
            let ph = 3.0 * g.sample();
            let len: Vec<f64> = sine(truth, amp, ph).iter().zip(ar1(&mut g, 0.8, 0.6e-3)).map(|(s, n)| 0.05 + s + n).collect();
            let p: Vec<f64> = sine(truth, 0.3, ph).iter().zip(ar1(&mut g, 0.5, 0.2)).map(|(s, n)| 17.0 + s + n).collect();
            let b = breathing_of(&len, &p, WINDOW_S, Some((0.02, true)), (0.03, "log"));
            covered += ((b.breathing_period_s - truth).abs() <= b.breathing_period_err_s) as usize;
            assert!((b.breathing_amplitude_m / amp - 1.0).abs() < 0.25, "seed {seed}: {b:?}");
            assert!((b.breathing_amplitude_pa / 0.3 - 1.0).abs() < 0.3, "seed {seed}: {b:?}");
            assert!((b.breathing_period_predicted_s - 4.0 * 0.02 / 0.03).abs() < 1e-12);
        }
        eprintln!("breathing period covered in {covered} of {trials}");
        assert!(covered as f64 >= 0.9 * trials as f64, "{covered} of {trials}");
    }

    #[test]
    fn the_predicted_period_has_the_sound_speeds_relative_error() {
        let b = breathing_of(&[0.05; 8], &[17.0; 8], WINDOW_S, Some((0.02, true)), (0.04, "eos"));
        let e = EosSpread { value: 0.04, stat: 0.003, model: 0.0, range: 0.004, samples: 10, failures: 0 };
        let b = b.with_sound_speed_error(&e);
        // 4 L / c = 2 s, and 5 % of c (0.003 ⊕ 0.004 = 0.005 of 0.04 is 12.5 %).
        assert!((b.breathing_period_predicted_s - 2.0).abs() < 1e-12);
        assert!((b.sound_speed_err_m_per_s - 0.005).abs() < 1e-12);
        assert!((b.breathing_period_predicted_err_s - 0.25).abs() < 1e-12, "{b:?}");
        let undetermined = EosSpread { range: f64::NAN, ..e };
        assert!(b.with_sound_speed_error(&undetermined).breathing_period_predicted_err_s.is_nan());
    }

    #[test]
    fn balance_errors_cover_a_known_offset_despite_the_breathing() {
        // P_l and P_g breathe in antiphase (a 2.7 s mode, ±0.4 and ∓0.2 Pa)
        // on AR(1) noise; the true P_l − P_g is 0.05 Pa. Errors from blocks
        // beyond the breathing period must cover it at about their 2σ rate;
        // errors from blocks of 2τ_int alone are printed beside them.
        let (delta, period) = (0.05, 2.7);
        let trials = 200;
        let (mut covered, mut covered_short) = (0, 0);
        for seed in 0..trials {
            let mut g = Normal::new(7000 + seed);
            let ph = 3.0 * g.sample();
            let pl: Vec<f64> = sine(period, 0.4, ph).iter().zip(ar1(&mut g, 0.7, 0.3)).map(|(s, n)| 17.0 + delta + s + n).collect();
            let pg: Vec<f64> = sine(period, -0.2, ph).iter().zip(ar1(&mut g, 0.7, 0.1)).map(|(s, n)| 17.0 + s + n).collect();
            let (blocks, d, e) = balance(&pl, &pg, 1.0, period / WINDOW_S, &BALANCE_BLOCK_PERIODS);
            covered += ((d - delta).abs() <= 2.0 * e) as usize;
            let short = crate::stats::run_error(&pl.iter().zip(&pg).map(|(l, g)| l - g).collect::<Vec<_>>()).err;
            covered_short += ((d - delta).abs() <= 2.0 * short) as usize;
            assert_eq!(blocks.len(), 3);
            assert_eq!(blocks[1].blocks, N / 20);
            // Antiphase breathing: block P_l and P_g anticorrelate at 20 periods.
            if seed == 0 {
                assert!(blocks[1].corr_liquid_gas < 0.0, "{blocks:?}");
            }
        }
        eprintln!("P_l - P_g: 2σ covered in {covered} of {trials} (short blocks: {covered_short})");
        assert!(covered as f64 >= 0.88 * trials as f64, "{covered} of {trials}");
    }
}
