//! The work model: W_tot(𝒫) = ½ (g_l N_l* + g_g N_g*) v_p 𝒫², in J, with
//! g_i = −∂v/∂P at v_i* from the small-cell EOS (v dimensionless, so v_p
//! converts to volume), v_i* the EOS branch volumes at the long cell's P*,
//! and N_i* the mean particle numbers of the phases. If the fluctuations of
//! 𝒫 are governed by W_tot, p(𝒫) ∝ exp(−W_tot(𝒫)/Θ): a Gaussian, with
//! Θ = 2⟨W_tot⟩ the effective "temperature" of the fluctuations.

use super::correlate::fluctuation_series;
use super::long::LongRun;
use super::maxwell::{SmoothEos, construct, num};
use crate::error::{Error, Result};
use crate::math::stats::mean;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Work {
    pub p_star_pa: f64,
    pub v_liquid_star: f64,
    pub v_gas_star: f64,
    pub g_liquid_per_pa: f64,
    pub g_gas_per_pa: f64,
    pub n_liquid_star: f64,
    pub n_gas_star: f64,
    /// ½ (g_l N_l + g_g N_g) v_p, J/Pa².
    pub stiffness_j_per_pa2: f64,
    pub fluctuation_std_pa: f64,
    pub mean_work_j: f64,
    pub effective_temperature_j: f64,
    pub skewness: f64,
    pub excess_kurtosis: f64,
    /// Histogram: (𝒫 bin centre Pa, measured density 1/Pa, predicted density 1/Pa, count).
    pub histogram: Vec<(f64, f64, f64, usize)>,
    pub chi2_per_bin: f64,
    pub samples: usize,
}

pub fn work(r: &LongRun, eos: &SmoothEos, bins: usize) -> Result<Work> {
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
    let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let bins = bins.max(3);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &p {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    // Predicted density from exp(−W/Θ), normalised: a Gaussian of variance Θ/(2K).
    let pred_var = theta / (2.0 * k);
    let mut chi2 = 0.0;
    let mut used = 0;
    let histogram: Vec<(f64, f64, f64, usize)> = counts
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
            (x, cnt as f64 / (n as f64 * width), pred, cnt)
        })
        .collect();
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
        chi2_per_bin: if used > 0 { chi2 / used as f64 } else { f64::NAN },
        samples: n,
    })
}

impl Work {
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "p_star": num(self.p_star_pa),
            "v_liquid_star": num(self.v_liquid_star), "v_gas_star": num(self.v_gas_star),
            "g_liquid": num(self.g_liquid_per_pa), "g_gas": num(self.g_gas_per_pa),
            "n_liquid_star": num(self.n_liquid_star), "n_gas_star": num(self.n_gas_star),
            "stiffness_j_per_pa2": num(self.stiffness_j_per_pa2),
            "fluctuation_std_pa": num(self.fluctuation_std_pa),
            "mean_work_j": num(self.mean_work_j),
            "effective_temperature_j": num(self.effective_temperature_j),
            "skewness": num(self.skewness), "excess_kurtosis": num(self.excess_kurtosis),
            "chi2_per_bin": num(self.chi2_per_bin), "samples": self.samples,
            "histogram": self.histogram.iter().map(|h| serde_json::json!({
                "p_fluct_pa": num(h.0), "density_per_pa": num(h.1), "predicted_per_pa": num(h.2), "count": h.3
            })).collect::<Vec<_>>(),
        })
    }
}
