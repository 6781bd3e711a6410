//! Long-cell coexistence: binodals (plateaus and tanh fit), P*, interface
//! position, liquid fraction, flatness of P_xx(x); the lever rule over runs.

use super::long::LongRun;
use super::maxwell::num;
use super::numeric::{LineFit, line_fit};
use crate::error::{Error, Result};
use crate::math::stats::{block_error, mean, std_dev};

/// Mean and Flyvbjerg–Petersen error of the finite values of a series.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Estimate {
    pub value: f64,
    pub err: f64,
}

pub fn estimate(xs: impl Iterator<Item = f64>) -> Estimate {
    let v: Vec<f64> = xs.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Estimate { value: f64::NAN, err: f64::NAN };
    }
    let e = if v.len() >= 16 { block_error(&v) } else { std_dev(&v) / (v.len() as f64).sqrt() };
    Estimate { value: mean(&v), err: e }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Coexistence {
    pub path: String,
    pub phi_mean: f64,
    pub placement: String,
    pub phi_liquid_plateau: Estimate,
    pub phi_gas_plateau: Estimate,
    pub phi_liquid_tanh: Estimate,
    pub phi_gas_tanh: Estimate,
    pub p_star: Estimate,
    pub p_liquid: Estimate,
    pub p_gas: Estimate,
    pub interface_mean_m: f64,
    pub interface_std_m: f64,
    pub interface_width_m: f64,
    pub f_liquid: Estimate,
    pub n_liquid: Estimate,
    /// max |P_xx,k − ⟨P_xx⟩| / ⟨P_xx⟩ over the bins away from the end walls.
    pub pxx_max_rel_dev: f64,
    /// Median statistical relative error of one bin's P_xx (naive, windows taken as independent).
    pub pxx_bin_rel_err: f64,
    pub windows: usize,
    pub fit_windows: usize,
    pub windows_without_single_interface: usize,
}

pub fn coexistence(r: &LongRun, wall_margin_d: f64) -> Coexistence {
    let w = &r.windows;
    let x0: Vec<f64> = w.iter().map(|o| o.x0_m).collect();
    let widths: Vec<f64> = w.iter().map(|o| o.width_m).filter(|x| x.is_finite()).collect();
    let wall = wall_margin_d * r.meta.diameter_m;
    let len = r.meta.box_m[0];
    let pr = &r.profiles;
    let idx: Vec<usize> =
        (0..pr.coarse_centers_m.len()).filter(|&k| pr.coarse_centers_m[k] > wall && pr.coarse_centers_m[k] < len - wall).collect();
    let pxx: Vec<f64> = idx.iter().map(|&k| pr.pxx_pa[k]).collect();
    let m = mean(&pxx);
    let dev = pxx.iter().map(|p| (p - m).abs() / m).fold(0.0, f64::max);
    let mut rel: Vec<f64> = idx.iter().map(|&k| pr.pxx_err_pa[k] / m).filter(|x| x.is_finite()).collect();
    rel.sort_by(f64::total_cmp);
    Coexistence {
        path: r.path.display().to_string(),
        phi_mean: r.meta.volume_fraction,
        placement: r.meta.placement.clone(),
        phi_liquid_plateau: estimate(w.iter().map(|o| o.phi_liquid_plateau)),
        phi_gas_plateau: estimate(w.iter().map(|o| o.phi_gas_plateau)),
        phi_liquid_tanh: estimate(w.iter().map(|o| o.phi_liquid_fit)),
        phi_gas_tanh: estimate(w.iter().map(|o| o.phi_gas_fit)),
        p_star: estimate(w.iter().map(|o| o.p_bulk_pa)),
        p_liquid: estimate(w.iter().map(|o| o.p_liquid_pa)),
        p_gas: estimate(w.iter().map(|o| o.p_gas_pa)),
        interface_mean_m: mean(&x0),
        interface_std_m: std_dev(&x0),
        interface_width_m: if widths.is_empty() { f64::NAN } else { mean(&widths) },
        f_liquid: estimate(w.iter().map(|o| o.f_liquid)),
        n_liquid: estimate(w.iter().map(|o| o.n_liquid)),
        pxx_max_rel_dev: if pxx.is_empty() { f64::NAN } else { dev },
        pxx_bin_rel_err: if rel.is_empty() { f64::NAN } else { rel[rel.len() / 2] },
        windows: w.len(),
        fit_windows: w.iter().filter(|o| o.fit_converged).count(),
        windows_without_single_interface: r.windows_without_single_interface,
    }
}

/// Inverse-variance weighted mean of estimates (plain mean if errors are missing).
pub fn pooled(es: &[Estimate]) -> Estimate {
    let ok: Vec<&Estimate> = es.iter().filter(|e| e.value.is_finite()).collect();
    if ok.is_empty() {
        return Estimate { value: f64::NAN, err: f64::NAN };
    }
    if ok.iter().all(|e| e.err > 0.0 && e.err.is_finite()) {
        let wsum: f64 = ok.iter().map(|e| 1.0 / (e.err * e.err)).sum();
        let v = ok.iter().map(|e| e.value / (e.err * e.err)).sum::<f64>() / wsum;
        Estimate { value: v, err: (1.0 / wsum).sqrt() }
    } else {
        let v: Vec<f64> = ok.iter().map(|e| e.value).collect();
        Estimate { value: mean(&v), err: if v.len() > 1 { std_dev(&v) / (v.len() as f64).sqrt() } else { f64::NAN } }
    }
}

fn est_json(m: &mut serde_json::Map<String, serde_json::Value>, key: &str, e: &Estimate) {
    m.insert(key.into(), num(e.value));
    m.insert(format!("{key}_err"), num(e.err));
}

impl Coexistence {
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        m.insert("path".into(), self.path.clone().into());
        m.insert("phi_mean".into(), num(self.phi_mean));
        m.insert("placement".into(), self.placement.clone().into());
        est_json(&mut m, "phi_liquid_plateau", &self.phi_liquid_plateau);
        est_json(&mut m, "phi_gas_plateau", &self.phi_gas_plateau);
        est_json(&mut m, "phi_liquid_tanh", &self.phi_liquid_tanh);
        est_json(&mut m, "phi_gas_tanh", &self.phi_gas_tanh);
        est_json(&mut m, "p_star", &self.p_star);
        est_json(&mut m, "p_liquid", &self.p_liquid);
        est_json(&mut m, "p_gas", &self.p_gas);
        m.insert("interface_mean_m".into(), num(self.interface_mean_m));
        m.insert("interface_std_m".into(), num(self.interface_std_m));
        m.insert("interface_width_m".into(), num(self.interface_width_m));
        est_json(&mut m, "f_liquid", &self.f_liquid);
        est_json(&mut m, "n_liquid", &self.n_liquid);
        m.insert("pxx_max_rel_dev".into(), num(self.pxx_max_rel_dev));
        m.insert("pxx_bin_rel_err".into(), num(self.pxx_bin_rel_err));
        m.insert("windows".into(), self.windows.into());
        m.insert("fit_windows".into(), self.fit_windows.into());
        m.insert("windows_without_single_interface".into(), self.windows_without_single_interface.into());
        serde_json::Value::Object(m)
    }
}

/// Values pooled over several runs (binodals are intensive: they should not depend on φ̄).
pub fn pooled_json(cs: &[Coexistence]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    let pick = |f: fn(&Coexistence) -> Estimate| -> Estimate { pooled(&cs.iter().map(f).collect::<Vec<_>>()) };
    est_json(&mut m, "phi_liquid_plateau", &pick(|c| c.phi_liquid_plateau));
    est_json(&mut m, "phi_gas_plateau", &pick(|c| c.phi_gas_plateau));
    est_json(&mut m, "phi_liquid_tanh", &pick(|c| c.phi_liquid_tanh));
    est_json(&mut m, "phi_gas_tanh", &pick(|c| c.phi_gas_tanh));
    est_json(&mut m, "p_star", &pick(|c| c.p_star));
    m.insert("runs".into(), cs.len().into());
    serde_json::Value::Object(m)
}

/// Lever rule: linear fit of f_l against φ̄.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Lever {
    pub fit: LineFit,
    pub phi_gas: f64,
    pub phi_gas_err: f64,
    pub phi_liquid: f64,
    pub phi_liquid_err: f64,
    pub points: Vec<LeverPoint>,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct LeverPoint {
    pub phi_mean: f64,
    pub f_liquid: f64,
    pub f_liquid_err: f64,
    pub residual: f64,
}

pub fn lever(points: &[(f64, Estimate)]) -> Result<Lever> {
    let mut distinct: Vec<f64> = points.iter().map(|p| p.0).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if distinct.len() < 2 {
        return Err(Error::Analysis(format!(
            "the lever rule needs runs at two or more mean densities, got {} distinct",
            distinct.len()
        )));
    }
    let x: Vec<f64> = points.iter().map(|p| p.0).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1.value).collect();
    let fit = line_fit(&x, &y).ok_or_else(|| Error::Analysis("lever rule: degenerate fit".into()))?;
    let (a, b) = (fit.intercept, fit.slope);
    // φ at f = c is (c − a)/b; first-order propagation with the a–b covariance.
    let at = |c: f64| -> (f64, f64) {
        let phi = (c - a) / b;
        let (da, db) = (-1.0 / b, -(c - a) / (b * b));
        let var = da * da * fit.intercept_err.powi(2) + db * db * fit.slope_err.powi(2) + 2.0 * da * db * fit.cov;
        (phi, var.max(0.0).sqrt())
    };
    let (pg, pge) = at(0.0);
    let (pl, ple) = at(1.0);
    let pts = points
        .iter()
        .map(|(phi, f)| LeverPoint { phi_mean: *phi, f_liquid: f.value, f_liquid_err: f.err, residual: f.value - (a + b * phi) })
        .collect();
    Ok(Lever { fit, phi_gas: pg, phi_gas_err: pge, phi_liquid: pl, phi_liquid_err: ple, points: pts })
}

impl Lever {
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "slope": num(self.fit.slope), "slope_err": num(self.fit.slope_err),
            "intercept": num(self.fit.intercept), "intercept_err": num(self.fit.intercept_err),
            "phi_gas": num(self.phi_gas), "phi_gas_err": num(self.phi_gas_err),
            "phi_liquid": num(self.phi_liquid), "phi_liquid_err": num(self.phi_liquid_err),
            "r_squared": num(self.fit.r_squared),
            "points": self.points.iter().map(|p| serde_json::json!({
                "phi_mean": num(p.phi_mean), "f_liquid": num(p.f_liquid),
                "f_liquid_err": num(p.f_liquid_err), "residual": num(p.residual)})).collect::<Vec<_>>(),
        })
    }
}
