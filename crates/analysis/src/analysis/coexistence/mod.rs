//! Long-cell coexistence: binodals (plateaus and tanh fit), P*, interface
//! position, liquid fraction, flatness of P_xx(x); the lever rule over runs.
//!
//! Every run is classified `separated` or `homogeneous` before anything is
//! pooled ([`Classify`]) by the structure of its profiles: how many
//! interfaces its windows show after the last change of that number, how
//! steadily, and how much denser its liquid domains are than its gas. A run
//! without a steady layout, or whose "liquid" and "gas" plateaus are about
//! equally dense, has no binodals to contribute, and its f_l is noise that
//! would bend the lever rule.

mod lever;
mod view;

pub use lever::{LEVER_MIN_RUNS, Lever, LeverJson, LeverPoint, lever, lever_dividing, lever_runs};
pub use view::{BulkJson, CoexistenceJson, CoexistenceReport, SideJson};

use super::long::{BulkRegions, BulkRule, CountChange, InterfaceFrame, LongRun, Phase, ThermalSide, geometry_name};
use crate::stats::{block_error, detrended_autocorrelation, mean, std_dev};

/// Mean and Flyvbjerg–Petersen error of the finite values of a series.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub value: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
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

/// One long-cell run. Serialises as [`CoexistenceJson`], the run's object
/// in `analyze coexistence --json`.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(into = "CoexistenceJson")]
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
    /// P_xx over the same bulk bins as P*, beside ½(P_xx + P_yy).
    pub p_xx: Estimate,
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
    /// The run's interface count (most common over the averaged span) and its layout
    /// ("G-L", "L-G-L", "G-L-G", ..., "homogeneous").
    pub n_interfaces: usize,
    pub geometry: String,
    /// Windows after the transient by their interface count (index = count).
    pub n_interfaces_windows: Vec<usize>,
    /// Fraction of the span's windows with the run's layout.
    pub geometry_fraction: f64,
    pub interface_changes: Vec<CountChange>,
    pub span_start_s: f64,
    /// Each domain of the layout, low x first.
    pub domains: Vec<DomainResult>,
    /// Region-choice systematic of P*: the largest shift under the other thermal tolerances, Pa.
    pub p_star_sys: f64,
    /// Autocorrelation of the whole-cell pressure's window values over the
    /// span at lags of one and two drive periods, a 41-period running mean
    /// removed ([`period_lag_autocorrelations`]): a bed bouncing at half the
    /// drive frequency has lag 2 near +1 and above lag 1; in a bed that
    /// repeats every period, lag 2 is below lag 1.
    pub p_cell_autocorrelation_lag1: f64,
    pub p_cell_autocorrelation_lag2: f64,
    /// f_l with each interface at its equimolar surface, and |that − f_l| (the dividing-surface systematic).
    pub f_liquid_equimolar: Estimate,
    pub f_liquid_dividing_sys: f64,
    /// The lever rule's f_l from this run's own plateaus, (φ̄ − φ_g)/(φ_l − φ_g).
    pub f_liquid_lever: f64,
    /// f_l − f_liquid_lever = −[f (φ̄_l − φ_l) + (1 − f)(φ̄_g − φ_g)]/(φ_l − φ_g), with φ̄_l,
    /// φ̄_g the mean densities of the liquid and gas domains: the share of the
    /// liquid's term and the gas's term in it (they sum to 1).
    pub f_shortfall_liquid_share: f64,
    pub f_shortfall_gas_share: f64,
    /// The two terms themselves, −f (φ̄_l − φ_l)/(φ_l − φ_g) and
    /// −(1 − f)(φ̄_g − φ_g)/(φ_l − φ_g), which sum to f_l − f_liquid_lever:
    /// well defined where the shares are not (when the terms nearly cancel).
    pub f_shortfall_liquid: f64,
    pub f_shortfall_gas: f64,
}

/// One domain of a run's layout.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DomainResult {
    pub phase: Phase,
    pub from_m: f64,
    pub to_m: f64,
    pub phi_plateau: Estimate,
    pub plateau: Option<ThermalSide>,
    /// Whether its bulk enters its phase's plateau and P* (its plateau is reached, or none of the phase's is).
    pub used: bool,
    /// Where its bulk was read.
    pub bulk: BulkRule,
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
    /// Sets `separated` and `classification_reason` by the criterion `k`:
    /// a layout with at least one interface, held by at least
    /// `min_single_interface_fraction` of the span's windows (with one
    /// interface: windows with one converged tanh, as before several could
    /// be told apart), and liquid plateaus at least `min_plateau_contrast`
    /// times denser than the gas's.
    pub fn classify(&mut self, k: &Classify) {
        let one = self.n_interfaces == 1;
        let f = if one { self.single_interface_fraction } else { self.geometry_fraction };
        let c = self.plateau_contrast;
        let f_ok = f >= k.min_single_interface_fraction;
        let c_ok = c >= k.min_plateau_contrast;
        self.separated = f_ok && c_ok && self.windows > 0;
        let what = if one { "one converged interface".to_string() } else { format!("{} interfaces ({})", self.n_interfaces, self.geometry) };
        let fs = format!("{f:.3} of windows with {what} ({} {:.2})", if f_ok { ">=" } else { "<" }, k.min_single_interface_fraction);
        let cs = format!("plateau contrast phi_l/phi_g {c:.3} ({} {:.2})", if c_ok { ">=" } else { "<" }, k.min_plateau_contrast);
        if self.windows == 0 {
            self.classification_reason = format!(
                "homogeneous: none of the {} windows after the transient had an interface",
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
        if !self.separated {
            self.geometry = "homogeneous".into();
        }
    }
}

pub fn coexistence(r: &LongRun, wall_margin_d: f64) -> Coexistence {
    let w = &r.windows;
    let x0: Vec<f64> = w.iter().map(|o| o.x0_m).collect();
    let widths: Vec<f64> = w.iter().map(|o| o.width_m).filter(|x| x.is_finite()).collect();
    let (pxx_max_rel_dev, pxx_bin_rel_err) = pxx_flatness(r, wall_margin_d);
    let phi_liquid_plateau = estimate(w.iter().map(|o| o.phi_liquid_plateau));
    let phi_gas_plateau = estimate(w.iter().map(|o| o.phi_gas_plateau));
    let fit_windows = w.iter().filter(|o| o.fit_converged).count();
    let all = r.span_windows;
    let lag_ac = period_lag_autocorrelations(r);
    let sys = |pick: fn(&super::long::PlateauVariant) -> f64, at: f64| -> f64 {
        if r.plateau_variants.is_empty() { f64::NAN } else { r.plateau_variants.iter().map(|v| (pick(v) - at).abs()).fold(0.0, f64::max) }
    };
    let reached = |s: &Option<super::long::ThermalSide>| s.is_some_and(|t| t.reached);
    // A gas read at its middle has the systematic of halving that stretch (the stricter variant).
    let gas_middle = r.domains.iter().any(|d| d.used && d.phase == Phase::Gas && d.bulk == BulkRule::Middle);
    let mut c = Coexistence {
        path: r.path.display().to_string(),
        diameter_m: r.meta.diameter_m,
        phi_mean: r.meta.volume_fraction,
        placement: r.meta.placement.map_or_else(String::new, |p| p.name().to_string()),
        phi_liquid_plateau,
        phi_gas_plateau,
        // The tolerance moves only a thermal plateau; a fixed margin has no such systematic to state.
        phi_liquid_plateau_sys: if reached(&r.bulk.liquid) { sys(|v| v.phi_liquid, phi_liquid_plateau.value) } else { f64::NAN },
        phi_gas_plateau_sys: if reached(&r.bulk.gas) || gas_middle { sys(|v| v.phi_gas, phi_gas_plateau.value) } else { f64::NAN },
        liquid_thermal_plateau: reached(&r.bulk.liquid),
        gas_thermal_plateau: reached(&r.bulk.gas),
        bulk: r.bulk.clone(),
        interface_frame: r.interface_frame.clone(),
        phi_liquid_tanh: estimate(w.iter().map(|o| o.phi_liquid_fit)),
        phi_gas_tanh: estimate(w.iter().map(|o| o.phi_gas_fit)),
        p_star: estimate(w.iter().map(|o| o.p_bulk_pa)),
        p_xx: estimate(w.iter().map(|o| o.p_xx_pa)),
        p_liquid: estimate(w.iter().map(|o| o.p_liquid_pa)),
        p_gas: estimate(w.iter().map(|o| o.p_gas_pa)),
        interface_mean_m: mean(&x0),
        interface_std_m: std_dev(&x0),
        interface_width_m: if widths.is_empty() { f64::NAN } else { mean(&widths) },
        f_liquid: estimate(w.iter().map(|o| o.f_liquid)),
        n_liquid: estimate(w.iter().map(|o| o.n_liquid)),
        pxx_max_rel_dev,
        pxx_bin_rel_err,
        windows: w.len(),
        fit_windows,
        windows_without_single_interface: r.windows_without_single_interface,
        single_interface_fraction: if all > 0 { r.single_fit_windows as f64 / all as f64 } else { f64::NAN },
        plateau_contrast: phi_liquid_plateau.value / phi_gas_plateau.value,
        separated: false,
        classification_reason: String::new(),
        n_interfaces: r.n_interfaces,
        geometry: geometry_name(r.n_interfaces, r.first_phase),
        n_interfaces_windows: r.n_interfaces_windows.clone(),
        geometry_fraction: if all > 0 { w.len() as f64 / all as f64 } else { f64::NAN },
        interface_changes: r.interface_changes.clone(),
        span_start_s: r.span_start_s,
        domains: domains(r),
        p_star_sys: f64::NAN,
        p_cell_autocorrelation_lag1: lag_ac[0],
        p_cell_autocorrelation_lag2: lag_ac[1],
        f_liquid_equimolar: estimate(w.iter().map(|o| o.f_liquid_equimolar)),
        f_liquid_dividing_sys: f64::NAN,
        f_liquid_lever: f64::NAN,
        f_shortfall_liquid_share: f64::NAN,
        f_shortfall_gas_share: f64::NAN,
        f_shortfall_liquid: f64::NAN,
        f_shortfall_gas: f64::NAN,
    };
    let p_sys = if reached(&r.bulk.liquid) || reached(&r.bulk.gas) || gas_middle { sys(|v| v.p_star_pa, c.p_star.value) } else { f64::NAN };
    c.p_star_sys = p_sys;
    c.f_liquid_dividing_sys = (c.f_liquid_equimolar.value - c.f_liquid.value).abs();
    shortfall(&mut c, r);
    c.classify(&Classify::default());
    c
}

/// Half-width, in drive periods, of the running mean taken out of the
/// window pressure before its lag autocorrelations: 41 periods keeps the
/// breathing modes of the 460 d cells (0.5–5 s, 30–300 periods) mostly out
/// and the period-to-period motion in.
const LAG_DETREND_HALF_PERIODS: i64 = 20;

/// The whole-cell pressure's window values' autocorrelation at lags of one
/// and two drive periods over the run's span, slow motion removed
/// ([`detrended_autocorrelation`]); gaps in the span (windows left out for
/// their layout) are not bridged. NaN for undriven runs, or where a drive
/// period is not a whole number of windows.
fn period_lag_autocorrelations(r: &LongRun) -> [f64; 2] {
    let (Some(period), w) = (r.meta.drive_period_s(), r.meta.window_s) else { return [f64::NAN; 2] };
    let per = period / w;
    let m = per.round();
    if m < 1.0 || (per - m).abs() > 1e-6 * per {
        return [f64::NAN; 2];
    }
    let m = m as i64;
    let at: Vec<i64> = r.windows.iter().map(|o| (o.t_s / w).round() as i64).collect();
    let p: Vec<f64> = r.windows.iter().map(|o| o.p_cell_pa).collect();
    [1, 2].map(|k| detrended_autocorrelation(&at, &p, LAG_DETREND_HALF_PERIODS * m, k * m))
}

/// How flat P_xx is along the cell away from the walls (`wall_margin_d`
/// diameters): its largest relative departure from the mean over the coarse
/// bins, and the median bin's relative error (NaN without bins).
fn pxx_flatness(r: &LongRun, wall_margin_d: f64) -> (f64, f64) {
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
    (if pxx.is_empty() { f64::NAN } else { dev }, if rel.is_empty() { f64::NAN } else { rel[rel.len() / 2] })
}

/// Each domain of the run with its plateau density's estimate.
fn domains(r: &LongRun) -> Vec<DomainResult> {
    r.domains
        .iter()
        .map(|d| DomainResult {
            phase: d.phase,
            from_m: d.from_m,
            to_m: d.to_m,
            phi_plateau: estimate(d.phi_plateau.iter().copied()),
            plateau: d.plateau,
            used: d.used,
            bulk: d.bulk,
        })
        .collect()
}

/// The lever rule's f_l from the run's own plateaus, and how its shortfall
/// splits between the liquid and the gas domains' departures from them.
fn shortfall(c: &mut Coexistence, r: &LongRun) {
    let (pl, pg, f) = (c.phi_liquid_plateau.value, c.phi_gas_plateau.value, c.f_liquid.value);
    let len = r.meta.box_m[0] * r.meta.box_m[1] * r.meta.box_m[2];
    let vp = r.meta.particle_volume_m3();
    let n_total = c.phi_mean * len / vp;
    // Mean densities of the liquid and gas domains, from N_l and f_l.
    let mean_l = c.n_liquid.value * vp / (f * len);
    let mean_g = (n_total - c.n_liquid.value) * vp / ((1.0 - f) * len);
    c.f_liquid_lever = (c.phi_mean - pg) / (pl - pg);
    let (tl, tg) = (f * (mean_l - pl), (1.0 - f) * (mean_g - pg));
    c.f_shortfall_liquid = -tl / (pl - pg);
    c.f_shortfall_gas = -tg / (pl - pg);
    if (tl + tg).abs() > 0.0 {
        c.f_shortfall_liquid_share = tl / (tl + tg);
        c.f_shortfall_gas_share = tg / (tl + tg);
    }
}

/// A long-cell run left out of the pooled values, and why. The fields are
/// in the sorted order of their keys, so serialising it directly (as
/// `compare` does) and by the sorting serialiser give the same bytes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ExcludedRun {
    pub path: String,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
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

/// Values pooled over the separated runs (binodals are intensive: they
/// should not depend on φ̄); `runs` counts the runs pooled, `excluded_runs`
/// lists the others with their reasons. Fields in the sorted order of their
/// JSON keys ([`super::json`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PooledCoexistence {
    pub excluded_runs: Vec<ExcludedRun>,
    #[serde(rename = "p_star_err_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star_err: f64,
    #[serde(rename = "p_star_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_star: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_plateau: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_plateau_err: f64,
    /// Runs whose gas plateau was pooled.
    pub phi_gas_plateau_runs: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_tanh: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_gas_tanh_err: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_plateau: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_plateau_err: f64,
    /// Runs whose liquid plateau was pooled.
    pub phi_liquid_plateau_runs: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_tanh: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi_liquid_tanh_err: f64,
    pub runs: usize,
}

/// What pooling reads of one run: from the analysis, or from its JSON (a
/// report merged from an earlier collect's runs and new ones).
struct PoolRow {
    separated: bool,
    thermal: bool,
    liquid_thermal_plateau: bool,
    gas_thermal_plateau: bool,
    phi_liquid_plateau: Estimate,
    phi_gas_plateau: Estimate,
    phi_liquid_tanh: Estimate,
    phi_gas_tanh: Estimate,
    p_star: Estimate,
    excluded: ExcludedRun,
}

impl From<&Coexistence> for PoolRow {
    fn from(c: &Coexistence) -> Self {
        PoolRow {
            separated: c.separated,
            thermal: c.bulk.rule == "thermal",
            liquid_thermal_plateau: c.liquid_thermal_plateau,
            gas_thermal_plateau: c.gas_thermal_plateau,
            phi_liquid_plateau: c.phi_liquid_plateau,
            phi_gas_plateau: c.phi_gas_plateau,
            phi_liquid_tanh: c.phi_liquid_tanh,
            phi_gas_tanh: c.phi_gas_tanh,
            p_star: c.p_star,
            excluded: ExcludedRun { path: c.path.clone(), phi_mean: c.phi_mean, reason: c.classification_reason.clone() },
        }
    }
}

impl From<&CoexistenceJson> for PoolRow {
    fn from(c: &CoexistenceJson) -> Self {
        let e = |v: &crate::analysis::json::Finite, err: &crate::analysis::json::Finite| Estimate { value: v.0, err: err.0 };
        PoolRow {
            separated: c.separated,
            thermal: c.bulk_regions.rule == "thermal",
            liquid_thermal_plateau: c.liquid_thermal_plateau,
            gas_thermal_plateau: c.gas_thermal_plateau,
            phi_liquid_plateau: e(&c.phi_liquid_plateau, &c.phi_liquid_plateau_err),
            phi_gas_plateau: e(&c.phi_gas_plateau, &c.phi_gas_plateau_err),
            phi_liquid_tanh: e(&c.phi_liquid_tanh, &c.phi_liquid_tanh_err),
            phi_gas_tanh: e(&c.phi_gas_tanh, &c.phi_gas_tanh_err),
            p_star: e(&c.p_star_pa, &c.p_star_err_pa),
            excluded: ExcludedRun { path: c.path.clone(), phi_mean: c.phi_mean.0, reason: c.classification_reason.clone() },
        }
    }
}

impl PooledCoexistence {
    pub fn of(all: &[Coexistence]) -> Self {
        Self::of_rows(&all.iter().map(PoolRow::from).collect::<Vec<_>>())
    }

    /// The same pooling over runs read back from JSON.
    pub fn of_json(all: &[CoexistenceJson]) -> Self {
        Self::of_rows(&all.iter().map(PoolRow::from).collect::<Vec<_>>())
    }

    fn of_rows(all: &[PoolRow]) -> Self {
        let cs: Vec<&PoolRow> = all.iter().filter(|c| c.separated).collect();
        let pick = |f: fn(&PoolRow) -> Estimate| -> Estimate { pooled(&cs.iter().map(|c| f(c)).collect::<Vec<_>>()) };
        // Under the thermal rule, a phase too short for a flat temperature has
        // not reached its bulk density: its plateau is listed, not pooled.
        let plateau = |f: fn(&PoolRow) -> Estimate, thermal: fn(&PoolRow) -> bool| -> (Estimate, usize) {
            let any = cs.iter().any(|c| c.thermal);
            let use_: Vec<Estimate> = cs.iter().filter(|c| !any || !c.thermal || thermal(c)).map(|c| f(c)).collect();
            (pooled(&use_), use_.len())
        };
        let (l, nl) = plateau(|c| c.phi_liquid_plateau, |c| c.liquid_thermal_plateau);
        let (g, ng) = plateau(|c| c.phi_gas_plateau, |c| c.gas_thermal_plateau);
        let (lt, gt, ps) = (pick(|c| c.phi_liquid_tanh), pick(|c| c.phi_gas_tanh), pick(|c| c.p_star));
        PooledCoexistence {
            excluded_runs: all.iter().filter(|c| !c.separated).map(|c| c.excluded.clone()).collect(),
            p_star: ps.value,
            p_star_err: ps.err,
            phi_gas_plateau: g.value,
            phi_gas_plateau_err: g.err,
            phi_gas_plateau_runs: ng,
            phi_gas_tanh: gt.value,
            phi_gas_tanh_err: gt.err,
            phi_liquid_plateau: l.value,
            phi_liquid_plateau_err: l.err,
            phi_liquid_plateau_runs: nl,
            phi_liquid_tanh: lt.value,
            phi_liquid_tanh_err: lt.err,
            runs: cs.len(),
        }
    }
}
