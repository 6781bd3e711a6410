//! Long-cell coexistence: binodals (plateaus and tanh fit), P*, interface
//! position, liquid fraction, flatness of P_xx(x); the lever rule over runs.
//!
//! Every run is classified `separated` or `homogeneous` before anything is
//! pooled ([`Classify`]): a run that never formed one clean interface, or
//! whose "liquid" and "gas" plateaus are about equally dense, has no binodals
//! to contribute, and its f_l is noise that would bend the lever rule.

use super::long::{BulkRegions, InterfaceFrame, LongRun};
use super::maxwell::{finite_or_null, num};
use crate::math::numeric::{LineFit, line_fit};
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
    pub diameter_m: f64,
    pub phi_mean: f64,
    pub placement: String,
    pub phi_liquid_plateau: Estimate,
    pub phi_gas_plateau: Estimate,
    /// Region-choice systematic of the plateaus: the largest shift of the
    /// window mean under the other thermal tolerances (NaN where the phase
    /// has no thermal plateau and the fixed margin is used).
    pub phi_liquid_plateau_sys: f64,
    pub phi_gas_plateau_sys: f64,
    /// Whether each phase's plateau is bounded by its flat temperature
    /// (false: the phase is too short to reach one, or a fixed margin was asked for).
    pub liquid_thermal_plateau: bool,
    pub gas_thermal_plateau: bool,
    pub bulk: BulkRegions,
    pub interface_frame: InterfaceFrame,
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
    /// Windows with one converged tanh interface / windows after the cut.
    pub single_interface_fraction: f64,
    /// φ_l,plateau / φ_g,plateau (time means).
    pub plateau_contrast: f64,
    pub separated: bool,
    pub classification_reason: String,
}

/// The criterion that calls a long-cell run phase-separated.
#[derive(Debug, Clone, Copy)]
pub struct Classify {
    /// Least fraction of windows (after the transient) with a single
    /// converged tanh interface.
    pub min_single_interface_fraction: f64,
    /// Least φ_l,plateau / φ_g,plateau.
    pub min_plateau_contrast: f64,
}

/// Defaults. Contrast 2.5: at the paper's parameters the binodals are near
/// φ_g ≈ 0.02–0.03 and φ_l ≈ 0.19 (contrast 6–10), while a homogeneous run
/// has contrast 1 plus the noise of window plateaus (a few tens of percent at
/// most, and the "liquid" side is by construction the denser one, so its
/// contrast sits slightly above 1): 2.5 lies well between the two. Fraction
/// 0.7: a run with two liquid layers, a breathing slab or no interface loses
/// most of its windows to "no single interface"; a settled slab keeps nearly
/// all, so losing more than 30% marks a run whose f_l and plateaus are not
/// those of one interface.
impl Default for Classify {
    fn default() -> Self {
        Classify { min_single_interface_fraction: 0.7, min_plateau_contrast: 2.5 }
    }
}

impl Coexistence {
    /// Sets `separated` and `classification_reason` by the criterion `k`.
    pub fn classify(&mut self, k: &Classify) {
        let (f, c) = (self.single_interface_fraction, self.plateau_contrast);
        let f_ok = f >= k.min_single_interface_fraction;
        let c_ok = c >= k.min_plateau_contrast;
        self.separated = f_ok && c_ok;
        let fs = format!(
            "{f:.3} of windows with one converged interface ({} {:.2})",
            if f_ok { ">=" } else { "<" },
            k.min_single_interface_fraction
        );
        let cs = format!("plateau contrast phi_l/phi_g {c:.3} ({} {:.2})", if c_ok { ">=" } else { "<" }, k.min_plateau_contrast);
        if self.windows == 0 {
            self.classification_reason = format!(
                "homogeneous: none of the {} windows after the transient had a single interface",
                self.windows_without_single_interface
            );
            return;
        }
        self.classification_reason = match (f_ok, c_ok) {
            (true, true) => format!("separated: {fs}, {cs}"),
            (false, true) => format!("homogeneous: {fs}"),
            (true, false) => format!("homogeneous: {cs}"),
            (false, false) => format!("homogeneous: {fs}; {cs}"),
        };
    }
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
    let phi_liquid_plateau = estimate(w.iter().map(|o| o.phi_liquid_plateau));
    let phi_gas_plateau = estimate(w.iter().map(|o| o.phi_gas_plateau));
    let fit_windows = w.iter().filter(|o| o.fit_converged).count();
    let all = w.len() + r.windows_without_single_interface;
    let sys = |pick: fn(&super::long::PlateauVariant) -> f64, at: f64| -> f64 {
        if r.plateau_variants.is_empty() { f64::NAN } else { r.plateau_variants.iter().map(|v| (pick(v) - at).abs()).fold(0.0, f64::max) }
    };
    let reached = |s: &Option<super::long::ThermalSide>| s.is_some_and(|t| t.reached);
    let mut c = Coexistence {
        path: r.path.display().to_string(),
        diameter_m: r.meta.diameter_m,
        phi_mean: r.meta.volume_fraction,
        placement: r.meta.placement.clone(),
        phi_liquid_plateau,
        phi_gas_plateau,
        // The tolerance moves only a thermal plateau; a fixed margin has no such systematic to state.
        phi_liquid_plateau_sys: if reached(&r.bulk.liquid) { sys(|v| v.phi_liquid, phi_liquid_plateau.value) } else { f64::NAN },
        phi_gas_plateau_sys: if reached(&r.bulk.gas) { sys(|v| v.phi_gas, phi_gas_plateau.value) } else { f64::NAN },
        liquid_thermal_plateau: reached(&r.bulk.liquid),
        gas_thermal_plateau: reached(&r.bulk.gas),
        bulk: r.bulk.clone(),
        interface_frame: r.interface_frame.clone(),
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
        fit_windows,
        windows_without_single_interface: r.windows_without_single_interface,
        single_interface_fraction: if all > 0 { fit_windows as f64 / all as f64 } else { f64::NAN },
        plateau_contrast: phi_liquid_plateau.value / phi_gas_plateau.value,
        separated: false,
        classification_reason: String::new(),
    };
    c.classify(&Classify::default());
    c
}

/// A long-cell run left out of the pooled values, and why. The fields are
/// in the sorted order of their keys, so serialising it directly (as
/// `compare` does) and through a `serde_json::Value` give the same bytes.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ExcludedRun {
    pub path: String,
    #[serde(serialize_with = "finite_or_null")]
    pub phi_mean: f64,
    pub reason: String,
}

/// The runs of `cs` that were not separated, with their reasons.
pub fn excluded_runs(cs: &[Coexistence]) -> Vec<ExcludedRun> {
    cs.iter()
        .filter(|c| !c.separated)
        .map(|c| ExcludedRun { path: c.path.clone(), phi_mean: c.phi_mean, reason: c.classification_reason.clone() })
        .collect()
}

/// [`excluded_runs`] as JSON.
pub fn excluded_json(cs: &[Coexistence]) -> serde_json::Value {
    serde_json::to_value(excluded_runs(cs)).unwrap_or_default()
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
        m.insert("phi_liquid_plateau_sys".into(), num(self.phi_liquid_plateau_sys));
        m.insert("phi_gas_plateau_sys".into(), num(self.phi_gas_plateau_sys));
        m.insert("liquid_thermal_plateau".into(), self.liquid_thermal_plateau.into());
        m.insert("gas_thermal_plateau".into(), self.gas_thermal_plateau.into());
        m.insert("bulk_regions".into(), bulk_json(&self.bulk, self.diameter_m));
        m.insert("interface_frame".into(), frame_json(&self.interface_frame));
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
        m.insert("separated".into(), self.separated.into());
        m.insert("classification_reason".into(), self.classification_reason.clone().into());
        m.insert("single_interface_fraction".into(), num(self.single_interface_fraction));
        m.insert("plateau_contrast".into(), num(self.plateau_contrast));
        serde_json::Value::Object(m)
    }
}

fn bulk_json(b: &BulkRegions, d: f64) -> serde_json::Value {
    let side = |s: &Option<super::long::ThermalSide>| match s {
        Some(t) => serde_json::json!({
            "from_interface_d": num(t.from_interface_m / d), "from_wall_d": num(t.from_wall_m / d),
            "length_d": num(t.length_m / d), "t_x_j": num(t.t_x_j), "reached": t.reached,
        }),
        None => serde_json::Value::Null,
    };
    serde_json::json!({"rule": b.rule, "tolerance": num(b.tolerance), "liquid": side(&b.liquid), "gas": side(&b.gas)})
}

fn frame_json(f: &InterfaceFrame) -> serde_json::Value {
    let v = |x: &[f64]| x.iter().map(|&y| num(y)).collect::<Vec<_>>();
    serde_json::json!({
        "s_fine_d": v(&f.s_fine_d), "phi": v(&f.phi), "phi_windows": f.phi_windows,
        "s_coarse_d": v(&f.s_coarse_d), "t_x_j": v(&f.t_x_j), "t_windows": f.t_windows,
    })
}

/// Values pooled over the separated runs (binodals are intensive: they
/// should not depend on φ̄); `runs` counts the runs pooled, `excluded_runs`
/// lists the others with their reasons.
pub fn pooled_json(all: &[Coexistence]) -> serde_json::Value {
    let cs: Vec<&Coexistence> = all.iter().filter(|c| c.separated).collect();
    let mut m = serde_json::Map::new();
    let pick = |f: fn(&Coexistence) -> Estimate| -> Estimate { pooled(&cs.iter().map(|c| f(c)).collect::<Vec<_>>()) };
    // Under the thermal rule, a phase too short for a flat temperature has
    // not reached its bulk density: its plateau is listed, not pooled.
    let plateau = |f: fn(&Coexistence) -> Estimate, thermal: fn(&Coexistence) -> bool| -> (Estimate, usize) {
        let any = cs.iter().any(|c| c.bulk.rule == "thermal");
        let use_: Vec<Estimate> = cs.iter().filter(|c| !any || c.bulk.rule != "thermal" || thermal(c)).map(|c| f(c)).collect();
        (pooled(&use_), use_.len())
    };
    let (l, nl) = plateau(|c| c.phi_liquid_plateau, |c| c.liquid_thermal_plateau);
    let (g, ng) = plateau(|c| c.phi_gas_plateau, |c| c.gas_thermal_plateau);
    est_json(&mut m, "phi_liquid_plateau", &l);
    est_json(&mut m, "phi_gas_plateau", &g);
    m.insert("phi_liquid_plateau_runs".into(), nl.into());
    m.insert("phi_gas_plateau_runs".into(), ng.into());
    est_json(&mut m, "phi_liquid_tanh", &pick(|c| c.phi_liquid_tanh));
    est_json(&mut m, "phi_gas_tanh", &pick(|c| c.phi_gas_tanh));
    est_json(&mut m, "p_star", &pick(|c| c.p_star));
    m.insert("runs".into(), cs.len().into());
    m.insert("excluded_runs".into(), excluded_json(all));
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
    /// Weighted by 1/σ(f_l)² (all errors finite and positive), else unweighted.
    pub weighted: bool,
    /// χ²/(n − 2) of the weighted fit (NaN unweighted).
    pub chi2_per_dof: f64,
    /// Runs left out as not separated: (path, φ̄, reason).
    pub excluded: Vec<(String, f64, String)>,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct LeverPoint {
    pub phi_mean: f64,
    pub f_liquid: f64,
    pub f_liquid_err: f64,
    pub residual: f64,
}

/// Weighted least squares y = a + b x with weights 1/σ², parameter errors
/// scaled by sqrt(χ²/dof) when that exceeds 1 (the scatter between runs then
/// says more than the runs' own errors). Returns the fit and χ²/dof.
fn weighted_line_fit(x: &[f64], y: &[f64], s: &[f64]) -> Option<(LineFit, f64)> {
    let n = x.len();
    let w: Vec<f64> = s.iter().map(|e| 1.0 / (e * e)).collect();
    let (sw, sx, sy) = (w.iter().sum::<f64>(), (0..n).map(|i| w[i] * x[i]).sum::<f64>(), (0..n).map(|i| w[i] * y[i]).sum::<f64>());
    let sxx: f64 = (0..n).map(|i| w[i] * x[i] * x[i]).sum();
    let sxy: f64 = (0..n).map(|i| w[i] * x[i] * y[i]).sum();
    let det = sw * sxx - sx * sx;
    if !(det > 0.0) || n < 3 {
        return None;
    }
    let b = (sw * sxy - sx * sy) / det;
    let a = (sxx * sy - sx * sxy) / det;
    let chi2: f64 = (0..n).map(|i| w[i] * (y[i] - a - b * x[i]).powi(2)).sum();
    let dof = (n - 2) as f64;
    let scale = (chi2 / dof).max(1.0);
    let yw = sy / sw;
    let ss_tot: f64 = (0..n).map(|i| w[i] * (y[i] - yw).powi(2)).sum();
    let fit = LineFit {
        intercept: a,
        slope: b,
        intercept_err: (scale * sxx / det).sqrt(),
        slope_err: (scale * sw / det).sqrt(),
        cov: -scale * sx / det,
        r_squared: if ss_tot > 0.0 { 1.0 - chi2 / ss_tot } else { f64::NAN },
    };
    Some((fit, chi2 / dof))
}

/// Least separated runs the lever rule takes: two points fix a line, and a
/// third is the first that can test it.
pub const LEVER_MIN_RUNS: usize = 3;

/// The lever rule over the separated runs of `cs`; fails naming how many
/// were separated when fewer than [`LEVER_MIN_RUNS`].
pub fn lever_runs(cs: &[Coexistence]) -> Result<Lever> {
    let sep: Vec<&Coexistence> = cs.iter().filter(|c| c.separated).collect();
    let excluded: Vec<(String, f64, String)> =
        cs.iter().filter(|c| !c.separated).map(|c| (c.path.clone(), c.phi_mean, c.classification_reason.clone())).collect();
    if sep.len() < LEVER_MIN_RUNS {
        let why: Vec<String> = excluded.iter().map(|(p, _, r)| format!("{p}: {r}")).collect();
        return Err(Error::Analysis(format!(
            "the lever rule needs at least {LEVER_MIN_RUNS} separated runs, got {} separated of {}{}",
            sep.len(),
            cs.len(),
            if why.is_empty() { String::new() } else { format!(" (excluded: {})", why.join("; ")) }
        )));
    }
    let pts: Vec<(f64, Estimate)> = sep.iter().map(|c| (c.phi_mean, c.f_liquid)).collect();
    let mut l = lever(&pts)?;
    l.excluded = excluded;
    Ok(l)
}

pub fn lever(points: &[(f64, Estimate)]) -> Result<Lever> {
    let mut distinct: Vec<f64> = points.iter().map(|p| p.0).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if distinct.len() < 2 || points.len() < LEVER_MIN_RUNS {
        return Err(Error::Analysis(format!(
            "the lever rule needs at least {LEVER_MIN_RUNS} runs at two or more mean densities, got {} runs at {} distinct",
            points.len(),
            distinct.len()
        )));
    }
    let x: Vec<f64> = points.iter().map(|p| p.0).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1.value).collect();
    let s: Vec<f64> = points.iter().map(|p| p.1.err).collect();
    let weighted = s.iter().all(|e| e.is_finite() && *e > 0.0);
    let (fit, chi2_per_dof) = match weighted.then(|| weighted_line_fit(&x, &y, &s)).flatten() {
        Some(f) => f,
        None => (line_fit(&x, &y).ok_or_else(|| Error::Analysis("lever rule: degenerate fit".into()))?, f64::NAN),
    };
    let weighted = chi2_per_dof.is_finite();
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
    Ok(Lever { fit, phi_gas: pg, phi_gas_err: pge, phi_liquid: pl, phi_liquid_err: ple, points: pts, weighted, chi2_per_dof, excluded: Vec::new() })
}

impl Lever {
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "slope": num(self.fit.slope), "slope_err": num(self.fit.slope_err),
            "intercept": num(self.fit.intercept), "intercept_err": num(self.fit.intercept_err),
            "phi_gas": num(self.phi_gas), "phi_gas_err": num(self.phi_gas_err),
            "phi_liquid": num(self.phi_liquid), "phi_liquid_err": num(self.phi_liquid_err),
            "r_squared": num(self.fit.r_squared),
            "n_runs": self.points.len(),
            "weighted": self.weighted,
            "chi2_per_dof": num(self.chi2_per_dof),
            "points": self.points.iter().map(|p| serde_json::json!({
                "phi_mean": num(p.phi_mean), "f_liquid": num(p.f_liquid),
                "f_liquid_err": num(p.f_liquid_err), "residual": num(p.residual)})).collect::<Vec<_>>(),
            "excluded_runs": self.excluded.iter().map(|(p, phi, r)| serde_json::json!({
                "path": p, "phi_mean": num(*phi), "reason": r})).collect::<Vec<_>>(),
        })
    }
}
