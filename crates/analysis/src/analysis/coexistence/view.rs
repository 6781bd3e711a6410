//! The `analyze coexistence --json` objects by named fields: one run
//! ([`CoexistenceJson`], how a [`Coexistence`] serialises) and the report
//! of several with their pooled values ([`CoexistenceReport`]). Fields in
//! the sorted order of their keys ([`crate::analysis::json`]); an estimate
//! X is written as X and X_err.

use super::{Coexistence, DomainResult, PooledCoexistence};
use crate::analysis::json::Finite;
use crate::analysis::long::{BulkRegions, BulkRule, CountChange, InterfaceFrame, Phase, ThermalSide};

/// One long-cell run. Lengths of the bulk regions are in diameters. A key
/// an older granlog did not write reads as its default (numbers as NaN).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct CoexistenceJson {
    pub bulk_regions: BulkJson,
    pub classification_reason: String,
    pub domains: Vec<DomainJson>,
    pub f_liquid: Finite,
    pub f_liquid_dividing_sys: Finite,
    pub f_liquid_equimolar: Finite,
    pub f_liquid_equimolar_err: Finite,
    pub f_liquid_err: Finite,
    pub f_liquid_lever: Finite,
    pub f_shortfall_gas: Finite,
    pub f_shortfall_gas_share: Finite,
    pub f_shortfall_liquid: Finite,
    pub f_shortfall_liquid_share: Finite,
    pub fit_windows: usize,
    pub gas_thermal_plateau: bool,
    pub geometry: String,
    pub geometry_fraction: Finite,
    pub interface_changes: Vec<CountChange>,
    pub interface_frame: InterfaceFrame,
    pub interface_mean_m: Finite,
    pub interface_std_m: Finite,
    pub interface_width_m: Finite,
    pub liquid_thermal_plateau: bool,
    pub n_interfaces: usize,
    pub n_interfaces_windows: Vec<usize>,
    pub n_liquid: Finite,
    pub n_liquid_err: Finite,
    pub p_cell_autocorrelation_lag1: Finite,
    pub p_cell_autocorrelation_lag2: Finite,
    pub p_gas_err_pa: Finite,
    pub p_gas_pa: Finite,
    pub p_liquid_err_pa: Finite,
    pub p_liquid_pa: Finite,
    /// (`p_star_err` before docs/glossary.md's names, read still.)
    #[serde(alias = "p_star_err")]
    pub p_star_err_pa: Finite,
    #[serde(alias = "p_star")]
    pub p_star_pa: Finite,
    pub p_star_sys_pa: Finite,
    pub p_xx_err_pa: Finite,
    pub p_xx_pa: Finite,
    pub path: String,
    pub phi_gas_plateau: Finite,
    pub phi_gas_plateau_err: Finite,
    pub phi_gas_plateau_sys: Finite,
    pub phi_gas_tanh: Finite,
    pub phi_gas_tanh_err: Finite,
    pub phi_liquid_plateau: Finite,
    pub phi_liquid_plateau_err: Finite,
    pub phi_liquid_plateau_sys: Finite,
    pub phi_liquid_tanh: Finite,
    pub phi_liquid_tanh_err: Finite,
    pub phi_mean: Finite,
    pub placement: String,
    pub plateau_contrast: Finite,
    pub pxx_bin_rel_err: Finite,
    pub pxx_max_rel_dev: Finite,
    pub separated: bool,
    pub single_interface_fraction: Finite,
    pub span_start_s: Finite,
    pub windows: usize,
    pub windows_without_single_interface: usize,
}

/// One domain, its edges in diameters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DomainJson {
    pub bulk: BulkRule,
    pub from_d: Finite,
    pub phase: Phase,
    pub phi_plateau: Finite,
    pub phi_plateau_err: Finite,
    pub plateau: Option<SideJson>,
    pub to_d: Finite,
    pub used: bool,
}

impl DomainJson {
    fn new(x: &DomainResult, d: f64) -> Self {
        DomainJson {
            bulk: x.bulk,
            from_d: Finite(x.from_m / d),
            phase: x.phase,
            phi_plateau: Finite(x.phi_plateau.value),
            phi_plateau_err: Finite(x.phi_plateau.err),
            plateau: x.plateau.as_ref().map(|t| SideJson::new(t, d)),
            to_d: Finite(x.to_m / d),
            used: x.used,
        }
    }
}

/// [`BulkRegions`] with its lengths in diameters.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct BulkJson {
    pub gas: Option<SideJson>,
    pub liquid: Option<SideJson>,
    pub rule: String,
    pub tolerance: Finite,
}

/// [`ThermalSide`] with its lengths in diameters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SideJson {
    pub from_interface_d: Finite,
    pub from_wall_d: Finite,
    pub gradient_err_per_d: Finite,
    pub gradient_max_per_d: Finite,
    pub length_d: Finite,
    pub reached: bool,
    pub t_x_j: Finite,
}

impl SideJson {
    fn new(t: &ThermalSide, d: f64) -> Self {
        SideJson {
            from_interface_d: Finite(t.from_interface_m / d),
            from_wall_d: Finite(t.from_wall_m / d),
            gradient_err_per_d: Finite(t.gradient_err_per_d),
            gradient_max_per_d: Finite(t.gradient_max_per_d),
            length_d: Finite(t.length_m / d),
            reached: t.reached,
            t_x_j: Finite(t.t_x_j),
        }
    }
}

impl BulkJson {
    fn new(b: &BulkRegions, d: f64) -> Self {
        let side = |t: &ThermalSide| SideJson::new(t, d);
        BulkJson { gas: b.gas.as_ref().map(side), liquid: b.liquid.as_ref().map(side), rule: b.rule.clone(), tolerance: Finite(b.tolerance) }
    }
}

impl From<Coexistence> for CoexistenceJson {
    fn from(c: Coexistence) -> Self {
        CoexistenceJson {
            bulk_regions: BulkJson::new(&c.bulk, c.diameter_m),
            classification_reason: c.classification_reason,
            domains: c.domains.iter().map(|x| DomainJson::new(x, c.diameter_m)).collect(),
            f_liquid: Finite(c.f_liquid.value),
            f_liquid_dividing_sys: Finite(c.f_liquid_dividing_sys),
            f_liquid_equimolar: Finite(c.f_liquid_equimolar.value),
            f_liquid_equimolar_err: Finite(c.f_liquid_equimolar.err),
            f_liquid_err: Finite(c.f_liquid.err),
            f_liquid_lever: Finite(c.f_liquid_lever),
            f_shortfall_gas: Finite(c.f_shortfall_gas),
            f_shortfall_gas_share: Finite(c.f_shortfall_gas_share),
            f_shortfall_liquid: Finite(c.f_shortfall_liquid),
            f_shortfall_liquid_share: Finite(c.f_shortfall_liquid_share),
            fit_windows: c.fit_windows,
            gas_thermal_plateau: c.gas_thermal_plateau,
            geometry: c.geometry,
            geometry_fraction: Finite(c.geometry_fraction),
            interface_changes: c.interface_changes,
            interface_frame: c.interface_frame,
            interface_mean_m: Finite(c.interface_mean_m),
            interface_std_m: Finite(c.interface_std_m),
            interface_width_m: Finite(c.interface_width_m),
            liquid_thermal_plateau: c.liquid_thermal_plateau,
            n_interfaces: c.n_interfaces,
            n_interfaces_windows: c.n_interfaces_windows,
            n_liquid: Finite(c.n_liquid.value),
            n_liquid_err: Finite(c.n_liquid.err),
            p_cell_autocorrelation_lag1: Finite(c.p_cell_autocorrelation_lag1),
            p_cell_autocorrelation_lag2: Finite(c.p_cell_autocorrelation_lag2),
            p_gas_err_pa: Finite(c.p_gas.err),
            p_gas_pa: Finite(c.p_gas.value),
            p_liquid_err_pa: Finite(c.p_liquid.err),
            p_liquid_pa: Finite(c.p_liquid.value),
            p_star_err_pa: Finite(c.p_star.err),
            p_xx_err_pa: Finite(c.p_xx.err),
            p_xx_pa: Finite(c.p_xx.value),
            p_star_pa: Finite(c.p_star.value),
            p_star_sys_pa: Finite(c.p_star_sys),
            path: c.path,
            phi_gas_plateau: Finite(c.phi_gas_plateau.value),
            phi_gas_plateau_err: Finite(c.phi_gas_plateau.err),
            phi_gas_plateau_sys: Finite(c.phi_gas_plateau_sys),
            phi_gas_tanh: Finite(c.phi_gas_tanh.value),
            phi_gas_tanh_err: Finite(c.phi_gas_tanh.err),
            phi_liquid_plateau: Finite(c.phi_liquid_plateau.value),
            phi_liquid_plateau_err: Finite(c.phi_liquid_plateau.err),
            phi_liquid_plateau_sys: Finite(c.phi_liquid_plateau_sys),
            phi_liquid_tanh: Finite(c.phi_liquid_tanh.value),
            phi_liquid_tanh_err: Finite(c.phi_liquid_tanh.err),
            phi_mean: Finite(c.phi_mean),
            placement: c.placement,
            plateau_contrast: Finite(c.plateau_contrast),
            pxx_bin_rel_err: Finite(c.pxx_bin_rel_err),
            pxx_max_rel_dev: Finite(c.pxx_max_rel_dev),
            separated: c.separated,
            single_interface_fraction: Finite(c.single_interface_fraction),
            span_start_s: Finite(c.span_start_s),
            windows: c.windows,
            windows_without_single_interface: c.windows_without_single_interface,
        }
    }
}

/// The `analyze coexistence --json` object: the pooled values and every run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CoexistenceReport {
    pub pooled: PooledCoexistence,
    pub runs: Vec<CoexistenceJson>,
}

impl CoexistenceReport {
    pub fn new(runs: &[Coexistence]) -> Self {
        CoexistenceReport { pooled: PooledCoexistence::of(runs), runs: runs.iter().cloned().map(CoexistenceJson::from).collect() }
    }

    /// A report of runs read back from reports (an earlier collect's runs
    /// whose logs are gone beside runs analysed now), pooled again.
    pub fn merged(runs: Vec<CoexistenceJson>) -> Self {
        CoexistenceReport { pooled: PooledCoexistence::of_json(&runs), runs }
    }
}
