//! The interface frame and the thermal bulk regions: profiles averaged
//! along the distance from the interfaces, and each domain's bulk as the
//! longest stretch where its kinetic temperature is flat.

use super::domains::{Layout, Phase};
use crate::stats::run_error;

/// Default tolerance on the relative gradient |d ln T_x / dx|, per d (see [`BulkRegions`]).
pub const THERMAL_TOLERANCE: f64 = 5e-4;
/// How many standard errors of the local slope the flatness test allows beyond the tolerance.
pub const THERMAL_SIGMAS: f64 = 2.0;
/// The (tolerance, standard errors) pairs, a stricter and a looser test than
/// the default, whose spread is the region-choice systematic of the plateaus.
pub const THERMAL_TOLERANCE_RANGE: [(f64, f64); 2] = [(2.5e-4, 1.0), (1e-3, 3.0)];
/// Shortest thermal plateau that counts as a bulk, in d. The cold layers
/// by the interfaces and the end walls are some 30 d long (T_x covers
/// 1 − 1/e of its rise within ~30 d); in the 160 d cells of the quick
/// protocol the gas between two such layers had a smooth top 9–12 % colder
/// than the 460 d cells' bulk gas. 50 d is well beyond one layer.
pub const THERMAL_MIN_LENGTH_D: f64 = 50.0;
/// Bins each side of the local straight line whose slope is T_x's gradient (5 bins, 25 d).
const SLOPE_HALF_BINS: usize = 2;

/// One domain's bulk as the stretch where its kinetic temperature is flat.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct ThermalSide {
    /// Start of the plateau, counted from the (nearest) interface into the domain, m.
    pub from_interface_m: f64,
    /// Distance from the plateau's end to the domain's end wall (mean interface
    /// position), m; NaN for a domain between two interfaces.
    pub from_wall_m: f64,
    /// Length of the plateau in the cell, m (between two interfaces: both halves).
    pub length_m: f64,
    /// Mean temperature over the plateau, J.
    pub t_x_j: f64,
    /// Largest |d ln T_x/dx| over the plateau's bins, per d, and its standard error there.
    pub gradient_max_per_d: f64,
    pub gradient_err_per_d: f64,
    /// The plateau is at least [`THERMAL_MIN_LENGTH_D`] long; otherwise the margin rule is used.
    pub reached: bool,
    /// Distance of the plateau's far end from the interface, m.
    #[serde(skip)]
    pub far_s_m: f64,
}

/// How the bulk phases were chosen. With `rule = "thermal"` (the default,
/// no `--margin`), each domain's bulk is the longest stretch, away from its
/// interfaces and its end wall, where the time-averaged kinetic temperature
/// T_x = P_xx,kin v_p / φ is flat: the local slope of ln T_x (a straight line
/// over 5 coarse bins) is within `tolerance` per d of zero, or within twice
/// its standard error of it. The gas is cooled by the liquid it borders and
/// by the end walls over some 100 d, and there it is denser than its bulk at
/// the same pressure; the liquid has a cold layer at an inelastic wall.
/// `liquid` and `gas` are the longest reached domain of each phase (the
/// first one where none is reached). With `rule = "margin"` the fixed margin
/// is used everywhere.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct BulkRegions {
    pub rule: String,
    pub tolerance: f64,
    pub liquid: Option<ThermalSide>,
    pub gas: Option<ThermalSide>,
}

/// Profiles averaged in the frame of the interfaces: s is the distance from
/// the nearest interface, positive into the gas, over the windows kept (so
/// each interface of a liquid–gas–liquid cell is folded onto one with the
/// liquid at s < 0). T_x is the kinetic temperature of the 5 d bins, J.
/// Fields in the sorted order of their JSON keys (`crate::analysis::json`).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct InterfaceFrame {
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub phi: Vec<f64>,
    pub phi_windows: Vec<usize>,
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub s_coarse_d: Vec<f64>,
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub s_fine_d: Vec<f64>,
    pub t_windows: Vec<usize>,
    #[serde(with = "crate::analysis::json::finite_vec")]
    pub t_x_j: Vec<f64>,
}

/// The bulk plateaus and P*, as window means, under one flatness test.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct PlateauVariant {
    pub tolerance: f64,
    pub sigmas: f64,
    pub phi_liquid: f64,
    pub phi_gas: f64,
    pub p_star_pa: f64,
}

/// Accumulates a profile along s in bins of `width` (index 0 at s = −len).
pub(super) struct FrameSum {
    pub(super) width: f64,
    offset: usize,
    sum: Vec<f64>,
    pub(super) n: Vec<usize>,
    /// Each bin's time series: (window, sum, count) of the values each window added.
    series: Vec<Vec<(usize, f64, usize)>>,
    window: usize,
}

impl FrameSum {
    pub(super) fn new(width: f64, length: f64) -> Self {
        let offset = (length / width).ceil() as usize + 1;
        FrameSum { width, offset, sum: vec![0.0; 2 * offset], n: vec![0; 2 * offset], series: vec![Vec::new(); 2 * offset], window: 0 }
    }
    /// Values added from now on belong to the next window.
    pub(super) fn next_window(&mut self) {
        self.window += 1;
    }
    pub(super) fn add(&mut self, s: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        let j = (s / self.width).floor() as isize + self.offset as isize;
        if j >= 0 && (j as usize) < self.sum.len() {
            let j = j as usize;
            self.sum[j] += v;
            self.n[j] += 1;
            match self.series[j].last_mut() {
                Some(last) if last.0 == self.window => {
                    last.1 += v;
                    last.2 += 1;
                }
                _ => self.series[j].push((self.window, v, 1)),
            }
        }
    }
    pub(super) fn lower_edge(&self, j: usize) -> f64 {
        (j as f64 - self.offset as f64) * self.width
    }
    pub(super) fn mid(&self, j: usize) -> f64 {
        self.lower_edge(j) + 0.5 * self.width
    }
    pub(super) fn means(&self) -> Vec<f64> {
        self.sum.iter().zip(&self.n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect()
    }
    /// Standard errors of the means from each bin's series of window means,
    /// blocked beyond 2τ_int ([`run_error`]): successive windows of a slowly
    /// breathing profile are correlated, and the naive error of independent
    /// windows understates the local slopes' errors.
    fn errs(&self) -> Vec<f64> {
        self.series
            .iter()
            .map(|ser| {
                if ser.len() < 2 {
                    return f64::NAN;
                }
                let m: Vec<f64> = ser.iter().map(|&(_, s, c)| s / c as f64).collect();
                run_error(&m).err
            })
            .collect()
    }
}

/// The nearest interface of `l` to x (None without one).
pub(super) fn nearest(l: &Layout, x: f64) -> Option<&super::Iface> {
    l.ifaces.iter().min_by(|a, b| (a.x0 - x).abs().total_cmp(&(b.x0 - x).abs()))
}

/// Signed distance of x from interface `f`, positive into the gas.
pub(super) fn frame_s(f: &super::Iface, x: f64) -> f64 {
    if f.low { x - f.x0 } else { f.x0 - x }
}

/// Slope of ln T against s (d) through the points (s, T, σ_T), and its standard error.
fn log_slope(pts: &[(f64, f64, f64)]) -> (f64, f64) {
    let xm = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - xm).powi(2)).sum();
    let slope = pts.iter().map(|p| (p.0 - xm) * p.1.ln()).sum::<f64>() / sxx;
    // σ(ln T) = σ_T / T; NaN errors (single windows) count as zero.
    let var: f64 = pts.iter().map(|p| (p.0 - xm).powi(2) * (p.2 / p.1).powi(2)).filter(|v| v.is_finite()).sum();
    (slope, var.sqrt() / sxx)
}

/// Where a domain's T(s) frame ends: at its end wall (`wall_len`, the mean
/// distance from its interface to the wall), or, between two interfaces, at
/// its middle, where T(s) is continued by reflection (s → 2 s_max − s) so
/// that the slope there is taken from both halves.
#[derive(Clone, Copy)]
pub(super) enum FrameEnd {
    Wall(f64),
    Middle,
}

/// The plateau of one domain from its T(s), s ≥ 0 the distance into it:
/// the longest run of flat bins with s in [0, s_max].
pub(super) fn thermal_side(t: &FrameSum, min_n: usize, (tol, z): (f64, f64), s_max: f64, end: FrameEnd, d: f64) -> Option<ThermalSide> {
    let (means, errs) = (t.means(), t.errs());
    let ok: Vec<usize> = (0..means.len())
        .filter(|&j| t.n[j] >= min_n && means[j].is_finite() && means[j] > 0.0 && t.lower_edge(j) >= 0.0 && t.mid(j) <= s_max)
        .collect();
    let reach = (SLOPE_HALF_BINS as f64 + 0.5) * t.width;
    let mut flat: Vec<(usize, f64, f64)> = Vec::new();
    for &j in &ok {
        let x = t.mid(j);
        let mut pts: Vec<(f64, f64, f64)> = ok.iter().filter(|&&k| (t.mid(k) - x).abs() < reach).map(|&k| (t.mid(k) / d, means[k], errs[k])).collect();
        if matches!(end, FrameEnd::Middle) {
            pts.extend(ok.iter().map(|&k| (2.0 * s_max - t.mid(k), k)).filter(|(m, _)| (m - x).abs() < reach && *m > s_max).map(|(m, k)| (m / d, means[k], errs[k])));
        }
        if pts.len() < 3 {
            continue;
        }
        let (g, e) = log_slope(&pts);
        if g.abs() <= tol + z * if e.is_finite() { e } else { 0.0 } {
            flat.push((j, g.abs(), e));
        }
    }
    // The longest run of consecutive flat bins (first on ties: nearest the interface).
    let mut best: Option<(usize, usize)> = None;
    let mut i = 0;
    while i < flat.len() {
        let mut k = i;
        while k + 1 < flat.len() && flat[k + 1].0 == flat[k].0 + 1 {
            k += 1;
        }
        if best.is_none_or(|(a, b)| k - i > b - a) {
            best = Some((i, k));
        }
        i = k + 1;
    }
    let (a, b) = best?;
    let run = &flat[a..=b];
    let (near, far) = (t.lower_edge(run[0].0), (t.lower_edge(run[run.len() - 1].0) + t.width).min(s_max));
    // Between two interfaces a run up to the middle continues on the other half.
    let length = match end {
        FrameEnd::Middle if s_max - far < t.width => 2.0 * (s_max - near),
        _ => far - near,
    };
    let worst = run.iter().max_by(|x, y| x.1.total_cmp(&y.1)).expect("non-empty run");
    Some(ThermalSide {
        from_interface_m: near,
        from_wall_m: match end {
            FrameEnd::Wall(w) => (w - far).max(0.0),
            FrameEnd::Middle => f64::NAN,
        },
        length_m: length,
        t_x_j: run.iter().map(|r| means[r.0]).sum::<f64>() / run.len() as f64,
        gradient_max_per_d: worst.1,
        gradient_err_per_d: worst.2,
        reached: length >= THERMAL_MIN_LENGTH_D * d,
        far_s_m: far,
    })
}

/// Which phase each domain of a layout is, and its T(s) frame sum.
pub(super) struct DomainFrames {
    pub(super) frames: Vec<FrameSum>,
    /// Mean domain edges over the windows, m.
    pub(super) edges: Vec<f64>,
}

/// T_x of each domain against the distance from its nearest bounding
/// interface, over windows of one layout (`t_x` on the coarse centres `cc`).
pub(super) fn domain_frames(windows: &[(&Layout, &[f64])], cc: &[f64], length: f64) -> DomainFrames {
    let width = if cc.len() >= 2 { (cc[cc.len() - 1] - cc[0]) / (cc.len() - 1) as f64 } else { length };
    let nd = windows.first().map_or(0, |w| w.0.ifaces.len() + 1);
    let mut frames: Vec<FrameSum> = (0..nd).map(|_| FrameSum::new(width, length)).collect();
    let mut edges = vec![0.0; nd + 1];
    for (l, t_x) in windows {
        let e = l.edges(length);
        for (a, b) in edges.iter_mut().zip(&e) {
            *a += b / windows.len() as f64;
        }
        for (x, v) in cc.iter().zip(t_x.iter()) {
            let Some(k) = (0..nd).find(|&k| *x >= e[k] && *x < e[k + 1]) else { continue };
            let s = match (k, nd - 1 - k) {
                (0, _) => e[1] - x,
                (_, 0) => x - e[k],
                _ => (x - e[k]).min(e[k + 1] - x),
            };
            frames[k].add(s, *v);
        }
        frames.iter_mut().for_each(FrameSum::next_window);
    }
    DomainFrames { frames, edges }
}

/// Each domain's thermal side under tolerance `tol`.
pub(super) fn domain_sides(df: &DomainFrames, n_windows: usize, tol: (f64, f64), wall: f64, d: f64) -> Vec<Option<ThermalSide>> {
    let nd = df.frames.len();
    let min_n = (n_windows / 2).max(1);
    (0..nd)
        .map(|k| {
            let len = df.edges[k + 1] - df.edges[k];
            let at_wall = k == 0 || k == nd - 1;
            let (s_max, end) = if at_wall { (len - wall, FrameEnd::Wall(len)) } else { (0.5 * len, FrameEnd::Middle) };
            thermal_side(&df.frames[k], min_n, tol, s_max, end, d)
        })
        .collect()
}

/// The longest reached side of each phase (else the first of that phase).
pub(super) fn phase_sides(sides: &[Option<ThermalSide>], first: Phase) -> (Option<ThermalSide>, Option<ThermalSide>) {
    let pick = |p: Phase| -> Option<ThermalSide> {
        let of: Vec<&ThermalSide> = (0..sides.len()).filter(|k| (if k.is_multiple_of(2) { first } else { first.other() }) == p).filter_map(|k| sides[k].as_ref()).collect();
        of.iter().filter(|s| s.reached).max_by(|a, b| a.length_m.total_cmp(&b.length_m)).or(of.first()).map(|s| **s)
    };
    (pick(Phase::Liquid), pick(Phase::Gas))
}
