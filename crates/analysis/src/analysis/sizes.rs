//! P against cell size L at fixed φ̄: convergence to the large-cell limit.

use super::eos::{EosPoint, RunPressure, pool, skip_s};
use crate::error::Result;
use crate::replay::typed::{Log, Message, Topic};
use crate::report::table::Table;
use std::path::Path;

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct SizePoint {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub l_d: f64,
    pub point: EosPoint,
    /// P(L)/P(L_max) − 1 at the same φ̄, and its error.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub rel_to_largest: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub rel_to_largest_err: f64,
    /// The largest [`x_contrast`] among the group's runs, and how many of
    /// them reach [`SEPARATED_CONTRAST`] (0 and NaN where not measured).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub x_contrast: f64,
    #[serde(default)]
    pub n_separated: usize,
}

/// Windows averaged into one x-profile of [`x_contrast`]: 10 drive periods,
/// long against the collision time, short against a slab's drift.
pub const CONTRAST_WINDOWS: usize = 10;

/// A run counts as separated when its x-profile's dense quarter is this many
/// times its dilute quarter: the long-cell classifier's plateau contrast
/// φ_l/φ_g ≥ 2.5. Homogeneous cells of 20–40 d give 1.03–1.1 (event engine,
/// A = 2.1 d, φ̄ 0.015–0.15), coexisting phases 10 or more.
pub const SEPARATED_CONTRAST: f64 = 2.5;

/// How far a periodic cell is from homogeneous along x: each run's coarse
/// density profile (bins of about 5 d) averaged over [`CONTRAST_WINDOWS`]
/// windows after the skip, the mean of its densest quarter of bins over
/// its most dilute quarter (one bin each with fewer than 8), and the
/// median of that ratio over the run's averages. NaN with no full average.
pub fn x_contrast(path: &Path, skip: Option<f64>) -> Result<f64> {
    let mut log = Log::open(path)?.topics(&[Topic::Density]);
    let cut = skip_s(log.meta(), skip);
    let mut profiles: Vec<Vec<f64>> = Vec::new();
    log.each(|m| {
        if let Message::Density(d) = m.message
            && d.time_s - d.window_s >= cut - 1e-9
            && let Some(c) = d.coarse
        {
            profiles.push(c.phi);
        }
        Ok(())
    })?;
    Ok(contrast_of(&profiles))
}

/// The median over [`CONTRAST_WINDOWS`]-window averages of the densest
/// quarter over the most dilute quarter (see [`x_contrast`]).
pub fn contrast_of(profiles: &[Vec<f64>]) -> f64 {
    let mut ratios: Vec<f64> = profiles
        .chunks_exact(CONTRAST_WINDOWS)
        .filter_map(|c| {
            let n = c[0].len();
            if n == 0 || c.iter().any(|p| p.len() != n) {
                return None;
            }
            let mut avg: Vec<f64> = (0..n).map(|i| c.iter().map(|p| p[i]).sum::<f64>() / c.len() as f64).collect();
            avg.sort_by(f64::total_cmp);
            let q = (n / 4).max(1);
            let (lo, hi) = (avg[..q].iter().sum::<f64>() / q as f64, avg[n - q..].iter().sum::<f64>() / q as f64);
            (lo > 0.0).then_some(hi / lo)
        })
        .collect();
    if ratios.is_empty() {
        return f64::NAN;
    }
    ratios.sort_by(f64::total_cmp);
    ratios[ratios.len() / 2]
}

/// [`sizes`], then each point's largest contrast and separated count from
/// the runs of its length and density (`contrasts[i]` is `runs[i]`'s).
pub fn sizes_classified(runs: &[RunPressure], contrasts: &[f64]) -> Vec<SizePoint> {
    let mut pts = sizes(runs);
    for p in &mut pts {
        let mine: Vec<f64> = runs
            .iter()
            .zip(contrasts)
            .filter(|(r, _)| ((r.meta.length_d() * 10.0).round() / 10.0 - p.l_d).abs() < 1e-6 && (r.meta.volume_fraction - p.point.phi).abs() <= 0.02 * p.point.phi)
            .map(|(_, c)| *c)
            .collect();
        p.x_contrast = mine.iter().copied().filter(|c| c.is_finite()).fold(f64::NAN, f64::max);
        p.n_separated = mine.iter().filter(|c| **c >= SEPARATED_CONTRAST).count();
    }
    pts
}

/// Groups runs by φ̄ (2% tolerance: N is rounded per cell) and then by L.
pub fn sizes(runs: &[RunPressure]) -> Vec<SizePoint> {
    let mut by_l: Vec<(f64, Vec<RunPressure>)> = Vec::new();
    for r in runs {
        let l = (r.meta.length_d() * 10.0).round() / 10.0;
        match by_l.iter_mut().find(|(x, _)| (*x - l).abs() < 1e-6) {
            Some((_, g)) => g.push(r.clone()),
            None => by_l.push((l, vec![r.clone()])),
        }
    }
    let mut pts: Vec<(f64, EosPoint)> = Vec::new();
    for (l, g) in &by_l {
        for p in pool(g, 0.02) {
            pts.push((*l, p));
        }
    }
    // Order by φ̄ group (its smallest φ), then by L.
    let rep = |phi: f64| pts.iter().map(|q| q.1.phi).filter(|q| (q - phi).abs() <= 0.02 * phi).fold(f64::INFINITY, f64::min);
    let mut keyed: Vec<(f64, f64, EosPoint)> = pts.iter().map(|&(l, p)| (rep(p.phi), l, p)).collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let pts: Vec<(f64, EosPoint)> = keyed.into_iter().map(|(_, l, p)| (l, p)).collect();
    let mut out = Vec::new();
    for &(l, p) in &pts {
        let big = pts
            .iter()
            .filter(|(_, q)| (q.phi - p.phi).abs() <= 0.02 * p.phi)
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|x| x.1)
            .expect("p itself");
        let r = p.p / big.p;
        let err = r * ((p.p_err / p.p).powi(2) + if big.p == p.p { 0.0 } else { (big.p_err / big.p).powi(2) }).sqrt();
        out.push(SizePoint { l_d: l, point: p, rel_to_largest: r - 1.0, rel_to_largest_err: err, x_contrast: f64::NAN, n_separated: 0 });
    }
    out
}

pub const COLUMNS: [&str; 9] = ["l_d", "v", "phi", "p_pa", "p_err_pa", "n_runs", "periods", "rel_to_largest", "rel_to_largest_err"];

pub fn to_table(pts: &[SizePoint]) -> Table {
    let mut t = Table::new(&COLUMNS);
    for s in pts {
        let p = &s.point;
        t.push(vec![s.l_d, p.v, p.phi, p.p, p.p_err, p.n_runs as f64, p.periods, s.rel_to_largest, s.rel_to_largest_err]);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_x_contrast_separates_a_slab_from_a_homogeneous_cell() {
        // Twenty windows of an 8-bin profile: uniform with ±3 % noise, and a
        // slab (φ 0.2 in 3 bins, 0.016 elsewhere) with the same noise.
        let noise = |k: usize, i: usize| 1.0 + 0.03 * (((k * 7 + i * 13) % 11) as f64 / 5.0 - 1.0);
        let flat: Vec<Vec<f64>> = (0..20).map(|k| (0..8).map(|i| 0.05 * noise(k, i)).collect()).collect();
        let slab: Vec<Vec<f64>> = (0..20).map(|k| (0..8).map(|i| if (2..5).contains(&i) { 0.2 } else { 0.016 } * noise(k, i)).collect()).collect();
        let (c_flat, c_slab) = (contrast_of(&flat), contrast_of(&slab));
        assert!(c_flat < 1.1, "{c_flat}");
        assert!(c_slab > 10.0, "{c_slab}");
        // Fewer windows than one average: not measured.
        assert!(contrast_of(&flat[..5]).is_nan());
    }
}
