//! The interface frame and the thermal bulk regions: profiles averaged
//! along the distance from the interface, and each phase's bulk as the
//! stretch where its kinetic temperature is flat.

use super::{Iface, RawWindow};
use crate::analysis::json::finite_seq;

/// Default tolerance of the thermal plateau (see [`BulkRegions`]).
pub const THERMAL_TOLERANCE: f64 = 0.02;
/// The tolerances whose spread is the region-choice systematic of the plateaus.
pub const THERMAL_TOLERANCE_RANGE: [f64; 2] = [0.01, 0.05];
/// Shortest thermal plateau that counts as a bulk, in d. Between two cold
/// layers any smooth maximum of T_x is flat to 2 % over a few bins, so a
/// short one is the top of a curve, not a bulk: in the 160 d cells of the
/// quick protocol the gas "plateaus" were 25 d long and 9–12 % colder than
/// the 460 d cells' bulk gas, whose plateaus are 95–240 d long. The layers'
/// length is some 30 d (T_x covers 1 − 1/e of its rise within ~30 d of the
/// interface); 50 d is well beyond it.
pub const THERMAL_MIN_LENGTH_D: f64 = 50.0;

/// One phase's bulk as the stretch where its kinetic temperature is flat.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ThermalSide {
    /// Start of the plateau, counted from the interface into the phase, m.
    pub from_interface_m: f64,
    /// Distance from the plateau's end to the phase's end wall (mean interface position), m.
    pub from_wall_m: f64,
    /// Length of the plateau, m.
    pub length_m: f64,
    /// Its extreme temperature (the gas's maximum, the liquid's minimum), J.
    pub t_x_j: f64,
    /// The plateau is at least [`THERMAL_MIN_LENGTH_D`] long; otherwise the margin rule is used.
    pub reached: bool,
}

/// How the bulk phases were chosen. With `rule = "thermal"` (the default,
/// no `--margin`), each phase's bulk is the stretch where the time-averaged
/// kinetic temperature T_x = P_xx,kin v_p / φ, in the frame of the
/// interface, stays within `tolerance` of its extreme: the gas is cooled by
/// the liquid it borders and by the end walls over some 100 d, and there it
/// is denser than its bulk at the same pressure. With `rule = "margin"`
/// the fixed margin is used on both sides.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BulkRegions {
    pub rule: &'static str,
    pub tolerance: f64,
    pub liquid: Option<ThermalSide>,
    pub gas: Option<ThermalSide>,
}

/// Profiles averaged in the frame of the interface: s is the distance from
/// the interface, positive into the gas, over the windows with a single
/// interface. T_x is the kinetic temperature of the 5 d bins, J. Fields
/// in the sorted order of their JSON keys (`crate::analysis::json`).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct InterfaceFrame {
    #[serde(serialize_with = "finite_seq")]
    pub phi: Vec<f64>,
    pub phi_windows: Vec<usize>,
    #[serde(serialize_with = "finite_seq")]
    pub s_coarse_d: Vec<f64>,
    #[serde(serialize_with = "finite_seq")]
    pub s_fine_d: Vec<f64>,
    pub t_windows: Vec<usize>,
    #[serde(serialize_with = "finite_seq")]
    pub t_x_j: Vec<f64>,
}

/// The bulk plateaus, as window means, under one tolerance.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PlateauVariant {
    pub tolerance: f64,
    pub phi_liquid: f64,
    pub phi_gas: f64,
}

/// Accumulates a profile along s in bins of `width` (index 0 at s = −len).
pub(super) struct FrameSum {
    pub(super) width: f64,
    offset: usize,
    sum: Vec<f64>,
    pub(super) n: Vec<usize>,
}

impl FrameSum {
    pub(super) fn new(width: f64, length: f64) -> Self {
        let offset = (length / width).ceil() as usize + 1;
        FrameSum { width, offset, sum: vec![0.0; 2 * offset], n: vec![0; 2 * offset] }
    }
    pub(super) fn add(&mut self, s: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        let j = (s / self.width).floor() as isize + self.offset as isize;
        if j >= 0 && (j as usize) < self.sum.len() {
            self.sum[j as usize] += v;
            self.n[j as usize] += 1;
        }
    }
    pub(super) fn lower_edge(&self, j: usize) -> f64 {
        (j as f64 - self.offset as f64) * self.width
    }
    pub(super) fn means(&self) -> Vec<f64> {
        self.sum.iter().zip(&self.n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect()
    }
}

pub(super) fn frame_s(f: &Iface, x: f64) -> f64 {
    if f.low { x - f.x0 } else { f.x0 - x }
}

/// The plateau of one side of a time-averaged T(s): the bins around the
/// extreme (3-bin running mean) within `tol` of it. `gas` picks s > 0 and
/// the maximum, else s < 0 and the minimum. `wall_s` is the signed s of the
/// phase's end wall at the mean interface position.
fn thermal_side(t: &FrameSum, min_n: usize, tol: f64, gas: bool, wall_s: f64, min_length: f64) -> Option<ThermalSide> {
    let means = t.means();
    let ok: Vec<bool> = (0..means.len())
        .map(|j| {
            let mid = t.lower_edge(j) + 0.5 * t.width;
            t.n[j] >= min_n && means[j].is_finite() && means[j] > 0.0 && if gas { mid > 0.0 } else { mid < 0.0 }
        })
        .collect();
    let smooth: Vec<f64> = (0..means.len())
        .map(|j| {
            if !ok[j] {
                return f64::NAN;
            }
            let ks = [j.wrapping_sub(1), j, j + 1];
            let vs: Vec<f64> = ks.iter().filter(|&&k| k < means.len() && ok[k]).map(|&k| means[k]).collect();
            vs.iter().sum::<f64>() / vs.len() as f64
        })
        .collect();
    let pick = (0..means.len()).filter(|&j| ok[j]).reduce(|a, b| {
        let better = if gas { smooth[b] > smooth[a] } else { smooth[b] < smooth[a] };
        if better { b } else { a }
    })?;
    let ext = smooth[pick];
    let inside = |j: usize| ok[j] && if gas { smooth[j] >= (1.0 - tol) * ext } else { smooth[j] <= (1.0 + tol) * ext };
    let (mut lo, mut hi) = (pick, pick);
    while lo > 0 && inside(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < means.len() && inside(hi + 1) {
        hi += 1;
    }
    let (a, b) = (t.lower_edge(lo), t.lower_edge(hi) + t.width);
    // Into the phase: the gas runs to +s, the liquid to −s.
    let (near, far) = if gas { (a, b) } else { (-b, -a) };
    Some(ThermalSide {
        from_interface_m: near.max(0.0),
        from_wall_m: (wall_s.abs() - far).max(0.0),
        length_m: far - near,
        t_x_j: ext,
        reached: far - near >= min_length,
    })
}

pub(super) fn bulk_regions(t: &FrameSum, windows: &[RawWindow], length: f64, tol: f64, d: f64) -> BulkRegions {
    let n = windows.len().max(1) as f64;
    let x0 = windows.iter().map(|w| w.f.x0).sum::<f64>() / n;
    let low = 2 * windows.iter().filter(|w| w.f.low).count() >= windows.len();
    // Signed s of the end walls at the mean interface.
    let (liquid_wall, gas_wall) = if low { (-x0, length - x0) } else { (x0 - length, x0) };
    let min_n = (windows.len() / 2).max(1);
    BulkRegions {
        rule: "thermal",
        tolerance: tol,
        liquid: thermal_side(t, min_n, tol, false, liquid_wall, THERMAL_MIN_LENGTH_D * d),
        gas: thermal_side(t, min_n, tol, true, gas_wall, THERMAL_MIN_LENGTH_D * d),
    }
}
