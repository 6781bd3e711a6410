//! One streaming pass over a long-cell log (end walls in x): per-window
//! phase observables, time-averaged profiles, and per-phase block averages.
//! Everything the long-cell analyzers need comes from here.
//!
//! Domains: each window's interfaces are found by the hysteresis rule of
//! [`domains`] (every interface, each with its own tanh). Where that finds
//! fewer than two and the window's /interface message (its tanh fit when
//! converged, otherwise its single threshold crossing) or, for logs without
//! /interface, a single tanh fitted here gives one interface, that one is
//! used, as for a cell with one interface. The run's layout is the most
//! common interface count and orientation of the windows after the last
//! change of the count ([`CountChange`]; all windows with `all_spans`);
//! only windows of that layout are averaged.
//!
//! Bulk phases: by default each domain's bulk is the longest stretch where
//! its time-averaged kinetic temperature, seen from its interface, is flat
//! ([`BulkRegions`]): the gas next to the liquid and next to the end walls
//! is colder, and so denser, for some 100 d. A domain too short to reach
//! such a plateau, or a log without kinetic profiles, falls back to the
//! fixed margin: farther than max(2 w, 10 d) from its interfaces (20 d
//! without a fit); a gas between two interfaces to its central half
//! ([`MIDDLE_CUT`]), where it is least cooled. `--margin` imposes the
//! fixed margin everywhere. Either way the bulk stays 5 d (or the user's
//! wall margin) from the end walls, where layering distorts the density.

use super::eos::{check_whole_periods, skip_s};
use crate::error::{Error, Result};
use crate::replay::typed::{Log, RunMeta, Topic};
use crate::schema::v1;
use std::path::{Path, PathBuf};

mod domains;
mod iface;
mod obs;
mod read;
mod thermal;

pub use domains::{COUNT_BLOCK_WINDOWS, CountChange, MIN_DOMAIN_D, Phase, geometry_name};
pub use obs::{BulkRule, MIDDLE_CUT, MIDDLE_CUT_STRICT};
use domains::{Layout, detect};
use iface::{Iface, iface_from_message, iface_from_profile};
pub use thermal::{BulkRegions, InterfaceFrame, PlateauVariant, THERMAL_MIN_LENGTH_D, THERMAL_SIGMAS, THERMAL_TOLERANCE, THERMAL_TOLERANCE_RANGE, ThermalSide};

#[derive(Debug, Clone, Copy)]
pub struct LongOptions {
    /// Transient to skip, s (default 10 drive periods).
    pub skip: Option<f64>,
    /// Distance from the interface excluded from the bulk phases, in d (default: from the fit width).
    pub margin_d: Option<f64>,
    /// Distance from the end walls excluded from the bulk phases, in d.
    pub wall_margin_d: f64,
    /// Windows (drive periods) per block of the per-phase series.
    pub block_windows: usize,
    /// Return a run none of whose windows had an interface (no windows,
    /// empty profiles) instead of failing, so that analyzers that classify
    /// runs before pooling can list it as homogeneous.
    pub keep_without_interface: bool,
    /// Tolerance on |d ln T_x/dx| per d of the thermal plateau that bounds
    /// each bulk domain when no margin is given ([`BulkRegions`]).
    pub thermal_tolerance: f64,
    /// Average over every window after the transient, not only those after
    /// the last change of the interface count.
    pub all_spans: bool,
}

impl Default for LongOptions {
    fn default() -> Self {
        LongOptions {
            skip: None,
            margin_d: None,
            wall_margin_d: 5.0,
            block_windows: 5,
            keep_without_interface: false,
            thermal_tolerance: THERMAL_TOLERANCE,
            all_spans: false,
        }
    }
}

/// Observables of one window. With several interfaces, `x0_m`, `width_m`
/// and `liquid_at_low_x` describe the first (lowest-x) interface and the
/// mean width; the plateaus and pressures are over the bulk of every domain
/// of the phase, `f_liquid` sums the liquid domains.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct WindowObs {
    pub t_s: f64,
    pub n_interfaces: usize,
    pub x0_m: f64,
    pub width_m: f64,
    pub liquid_at_low_x: bool,
    pub fit_converged: bool,
    pub phi_liquid_plateau: f64,
    pub phi_gas_plateau: f64,
    pub phi_liquid_fit: f64,
    pub phi_gas_fit: f64,
    pub p_liquid_pa: f64,
    pub p_gas_pa: f64,
    /// Mean P over the bulk bins of both phases, Pa.
    pub p_bulk_pa: f64,
    /// Mean P_xx over the same bins, Pa: the component the momentum balance
    /// along x holds uniform, so both phases share it at equilibrium.
    pub p_xx_pa: f64,
    /// Whole-cell P, Pa.
    pub p_cell_pa: f64,
    /// Liquid fraction with the interfaces at their tanh midpoints (threshold crossings without a fit).
    pub f_liquid: f64,
    /// The same with each interface at its equimolar surface.
    pub f_liquid_equimolar: f64,
    pub n_liquid: f64,
}

/// Per-phase averages over a block of windows.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct PhaseBlock {
    pub t_s: f64,
    pub v_liquid: f64,
    pub p_liquid_pa: f64,
    pub v_gas: f64,
    pub p_gas_pa: f64,
}

/// Time-averaged profiles over the kept windows.
#[derive(Debug, Clone, Default)]
pub struct Profiles {
    pub fine_centers_m: Vec<f64>,
    pub fine_phi: Vec<f64>,
    pub coarse_centers_m: Vec<f64>,
    pub pxx_pa: Vec<f64>,
    pub pxx_err_pa: Vec<f64>,
    pub p_pa: Vec<f64>,
    pub p_err_pa: Vec<f64>,
    pub windows: usize,
}

/// One domain of the run's layout, low x first.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Domain {
    pub phase: Phase,
    /// Mean edges over the kept windows, m.
    pub from_m: f64,
    pub to_m: f64,
    /// Its thermal plateau (None under `--margin`).
    pub plateau: Option<ThermalSide>,
    /// Whether its bulk enters its phase's plateau and P*.
    pub used: bool,
    /// Mean φ of its bulk bins, one value per kept window.
    #[serde(skip)]
    pub phi_plateau: Vec<f64>,
    /// Where its bulk was read: its plateau, the middle of a gas between two interfaces, or the margin.
    pub bulk: BulkRule,
}

#[derive(Debug, Clone)]
pub struct LongRun {
    pub path: PathBuf,
    pub meta: RunMeta,
    pub windows: Vec<WindowObs>,
    pub blocks: Vec<PhaseBlock>,
    pub profiles: Profiles,
    /// How the bulk phases were bounded.
    pub bulk: BulkRegions,
    /// The domains of the run's layout.
    pub domains: Vec<Domain>,
    /// φ and T_x averaged in the frame of the interfaces.
    pub interface_frame: InterfaceFrame,
    /// The plateaus and P* under the other tolerances of [`THERMAL_TOLERANCE_RANGE`] (thermal rule only).
    pub plateau_variants: Vec<PlateauVariant>,
    pub skip_s: f64,
    pub windows_skipped: usize,
    /// Windows left out because the profile had no single interface (of
    /// those after the last change of the interface count).
    pub windows_without_single_interface: usize,
    /// Windows of the span with one interface whose tanh fit converged.
    pub single_fit_windows: usize,
    /// Windows after the transient by their number of interfaces (index = count).
    pub n_interfaces_windows: Vec<usize>,
    /// The run's interface count (most common after the last change) and the phase at the low-x wall.
    pub n_interfaces: usize,
    pub first_phase: Phase,
    /// Changes of the interface count, in time order.
    pub interface_changes: Vec<CountChange>,
    /// Start of the averaged span (the last change, or the transient cut), s.
    pub span_start_s: f64,
    /// Windows in the averaged span, of any layout.
    pub span_windows: usize,
}

fn centers(edges: &[f64]) -> Vec<f64> {
    edges.windows(2).map(|e| 0.5 * (e[0] + e[1])).collect()
}

pub(super) struct Geometry {
    pub(super) length: f64,
    pub(super) d: f64,
    pub(super) cross_section: f64,
    pub(super) vp: f64,
    pub(super) wall: f64,
    margin_d: Option<f64>,
}

impl Geometry {
    /// The fixed-margin rule: max(2 w, 10 d) from an interface (20 d
    /// without a fit), or the user's margin.
    pub(super) fn margin(&self, w: f64) -> f64 {
        match self.margin_d {
            Some(m) => m * self.d,
            None if w.is_finite() => (2.0 * w).max(10.0 * self.d),
            None => 20.0 * self.d,
        }
    }
}

/// One window as read, before the bulk regions are known.
pub(super) struct RawWindow {
    t_s: f64,
    layout: Layout,
    phi: Vec<f64>,
    p_bin: Vec<f64>,
    pxx: Vec<f64>,
    p_cell: f64,
    t_x: Vec<f64>,
}

/// Reads one long-cell log.
pub fn read_long(path: &Path, opts: &LongOptions) -> Result<LongRun> {
    let mut log = Log::open(path)?.topics(&[Topic::Pressure, Topic::Density, Topic::Interface]);
    let meta = log.meta().clone();
    if !meta.has_end_walls() {
        return Err(Error::BadLog {
            path: path.to_path_buf(),
            message: format!("not a long-cell log: boundaries are '{}', the x ends need walls", meta.boundaries.map(|b| b.name()).join(",")),
        });
    }
    check_whole_periods(path, &meta);
    let cut = skip_s(&meta, opts.skip);
    let geo = Geometry {
        length: meta.box_m[0],
        d: meta.diameter_m,
        cross_section: meta.box_m[1] * meta.box_m[2],
        vp: meta.particle_volume_m3(),
        wall: opts.wall_margin_d * meta.diameter_m,
        margin_d: opts.margin_d,
    };
    let mut run = LongRun {
        path: path.to_path_buf(),
        meta: meta.clone(),
        windows: Vec::new(),
        blocks: Vec::new(),
        profiles: Profiles::default(),
        bulk: BulkRegions::default(),
        domains: Vec::new(),
        interface_frame: InterfaceFrame::default(),
        plateau_variants: Vec::new(),
        skip_s: cut,
        windows_skipped: 0,
        windows_without_single_interface: 0,
        single_fit_windows: 0,
        n_interfaces_windows: Vec::new(),
        n_interfaces: 0,
        first_phase: Phase::Gas,
        interface_changes: Vec::new(),
        span_start_s: cut,
        span_windows: 0,
    };
    let (raws, bins) = read::stream(&mut log, &mut run, &geo, cut)?;
    read::assemble(run, raws, bins, &geo, opts)
}

/// The layout of one window: every interface by the hysteresis rule, or the
/// recorded (else fitted) single interface where that finds fewer than two.
fn window_layout(ifc: Option<&v1::Interface>, c: &[f64], phi: &[f64], d: f64) -> Layout {
    let det = detect(c, phi, d, MIN_WINDOW_CONTRAST);
    if det.ifaces.len() >= 2 {
        return det;
    }
    // The recorded interface first; else (no /interface, or noise gave
    // several threshold crossings) a fit here, smoothing over ±5 bins.
    let single = match ifc.and_then(iface_from_message) {
        Some(f) => Some(f),
        None if ifc.is_none() => iface_from_profile(c, phi, d, 2),
        None => iface_from_profile(c, phi, d, 5),
    };
    match single {
        Some(f) => Layout::single(f),
        None => det,
    }
}

/// Least max/min of a window's smoothed φ for it to have interfaces at all.
/// Below the run-level plateau contrast of 2.5: a window's extremes are
/// noisier than the time means, and the run is classified on those.
const MIN_WINDOW_CONTRAST: f64 = 2.0;
