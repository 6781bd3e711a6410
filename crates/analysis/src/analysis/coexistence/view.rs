//! The `analyze coexistence --json` objects by named fields: one run
//! ([`CoexistenceJson`], how a [`Coexistence`] serialises) and the report
//! of several with their pooled values ([`CoexistenceReport`]). Fields in
//! the sorted order of their keys ([`crate::analysis::json`]); an estimate
//! X is written as X and X_err.

use super::{Coexistence, PooledCoexistence};
use crate::analysis::json::Finite;
use crate::analysis::long::{BulkRegions, InterfaceFrame, ThermalSide};

/// One long-cell run. Lengths of the bulk regions are in diameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CoexistenceJson {
    pub bulk_regions: BulkJson,
    pub classification_reason: String,
    pub f_liquid: Finite,
    pub f_liquid_err: Finite,
    pub fit_windows: usize,
    pub gas_thermal_plateau: bool,
    pub interface_frame: InterfaceFrame,
    pub interface_mean_m: Finite,
    pub interface_std_m: Finite,
    pub interface_width_m: Finite,
    pub liquid_thermal_plateau: bool,
    pub n_liquid: Finite,
    pub n_liquid_err: Finite,
    pub p_gas_err_pa: Finite,
    pub p_gas_pa: Finite,
    pub p_liquid_err_pa: Finite,
    pub p_liquid_pa: Finite,
    pub p_star_err_pa: Finite,
    pub p_star_pa: Finite,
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
    pub windows: usize,
    pub windows_without_single_interface: usize,
}

/// [`BulkRegions`] with its lengths in diameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BulkJson {
    pub gas: Option<SideJson>,
    pub liquid: Option<SideJson>,
    pub rule: &'static str,
    pub tolerance: Finite,
}

/// [`ThermalSide`] with its lengths in diameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SideJson {
    pub from_interface_d: Finite,
    pub from_wall_d: Finite,
    pub length_d: Finite,
    pub reached: bool,
    pub t_x_j: Finite,
}

impl BulkJson {
    fn new(b: &BulkRegions, d: f64) -> Self {
        let side = |t: &ThermalSide| SideJson {
            from_interface_d: Finite(t.from_interface_m / d),
            from_wall_d: Finite(t.from_wall_m / d),
            length_d: Finite(t.length_m / d),
            reached: t.reached,
            t_x_j: Finite(t.t_x_j),
        };
        BulkJson { gas: b.gas.as_ref().map(side), liquid: b.liquid.as_ref().map(side), rule: b.rule, tolerance: Finite(b.tolerance) }
    }
}

impl From<Coexistence> for CoexistenceJson {
    fn from(c: Coexistence) -> Self {
        CoexistenceJson {
            bulk_regions: BulkJson::new(&c.bulk, c.diameter_m),
            classification_reason: c.classification_reason,
            f_liquid: Finite(c.f_liquid.value),
            f_liquid_err: Finite(c.f_liquid.err),
            fit_windows: c.fit_windows,
            gas_thermal_plateau: c.gas_thermal_plateau,
            interface_frame: c.interface_frame,
            interface_mean_m: Finite(c.interface_mean_m),
            interface_std_m: Finite(c.interface_std_m),
            interface_width_m: Finite(c.interface_width_m),
            liquid_thermal_plateau: c.liquid_thermal_plateau,
            n_liquid: Finite(c.n_liquid.value),
            n_liquid_err: Finite(c.n_liquid.err),
            p_gas_err_pa: Finite(c.p_gas.err),
            p_gas_pa: Finite(c.p_gas.value),
            p_liquid_err_pa: Finite(c.p_liquid.err),
            p_liquid_pa: Finite(c.p_liquid.value),
            p_star_err_pa: Finite(c.p_star.err),
            p_star_pa: Finite(c.p_star.value),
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
            windows: c.windows,
            windows_without_single_interface: c.windows_without_single_interface,
        }
    }
}

/// The `analyze coexistence --json` object: the pooled values and every run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CoexistenceReport<'a> {
    pub pooled: PooledCoexistence,
    pub runs: &'a [Coexistence],
}

impl<'a> CoexistenceReport<'a> {
    pub fn new(runs: &'a [Coexistence]) -> Self {
        CoexistenceReport { pooled: PooledCoexistence::of(runs), runs }
    }
}
