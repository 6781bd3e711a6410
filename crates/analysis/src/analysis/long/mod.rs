//! One streaming pass over a long-cell log (end walls in x, one interface):
//! per-window phase observables, time-averaged profiles, and per-phase
//! block averages. Everything the long-cell analyzers need comes from here.
//!
//! Phase regions: the interface centre x0 and width w come from the
//! window's /interface message (its tanh fit when converged, otherwise its
//! single threshold crossing), or, for logs without /interface, from the
//! same fit done here on the /density fine profile (also when the recorded
//! profile had several threshold crossings: smoothed more here).
//!
//! Bulk phases: by default each is the stretch where its time-averaged
//! kinetic temperature, seen from the interface, is flat ([`BulkRegions`]):
//! the gas next to the liquid and next to the end walls is colder, and so
//! denser, for some 100 d. A phase too short to reach such a plateau, or a
//! log without kinetic profiles, falls back to the fixed margin: farther
//! than max(2 w, 10 d) from x0 (20 d without a fit). `--margin` imposes the
//! fixed margin on both sides. Either way the bulk stays 5 d (or the
//! user's wall margin) from the end walls, where layering distorts the density.

use super::eos::{check_whole_periods, skip_s};
use crate::error::{Error, Result};
use crate::math::fit::{fit_tanh, interface_guess};
use crate::replay::typed::{Log, Message, RunMeta, Topic};
use crate::schema::v1;
use std::path::{Path, PathBuf};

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
    /// Return a run none of whose windows had a single interface (no
    /// windows, empty profiles) instead of failing, so that analyzers that
    /// classify runs before pooling can list it as homogeneous.
    pub keep_without_interface: bool,
    /// Tolerance of the thermal plateau that bounds each bulk phase when
    /// no margin is given ([`BulkRegions`]).
    pub thermal_tolerance: f64,
}

impl Default for LongOptions {
    fn default() -> Self {
        LongOptions { skip: None, margin_d: None, wall_margin_d: 5.0, block_windows: 5, keep_without_interface: false, thermal_tolerance: THERMAL_TOLERANCE }
    }
}

/// Observables of one window.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct WindowObs {
    pub t_s: f64,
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
    /// Whole-cell P, Pa.
    pub p_cell_pa: f64,
    pub f_liquid: f64,
    pub n_liquid: f64,
}

/// Per-phase averages over a block of windows.
#[derive(Debug, Clone, Copy, serde::Serialize)]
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

#[derive(Debug, Clone)]
pub struct LongRun {
    pub path: PathBuf,
    pub meta: RunMeta,
    pub windows: Vec<WindowObs>,
    pub blocks: Vec<PhaseBlock>,
    pub profiles: Profiles,
    /// How the bulk phases were bounded.
    pub bulk: BulkRegions,
    /// φ and T_x averaged in the frame of the interface.
    pub interface_frame: InterfaceFrame,
    /// The plateaus under the other tolerances of [`THERMAL_TOLERANCE_RANGE`] (thermal rule only).
    pub plateau_variants: Vec<PlateauVariant>,
    pub skip_s: f64,
    pub windows_skipped: usize,
    /// Windows left out because the profile had no single interface.
    pub windows_without_single_interface: usize,
}

fn centers(edges: &[f64]) -> Vec<f64> {
    edges.windows(2).map(|e| 0.5 * (e[0] + e[1])).collect()
}

fn region_mean(c: &[f64], vals: &[f64], lo: f64, hi: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, v) in c.iter().zip(vals) {
        if *x >= lo && *x <= hi {
            s += v;
            n += 1;
        }
    }
    if n >= 1 { s / n as f64 } else { f64::NAN }
}

/// Where the interface is in one profile, when there is a single one.
#[derive(Debug, Clone, Copy)]
struct Iface {
    x0: f64,
    w: f64,
    low: bool,
    fit: Option<(f64, f64)>,
}

fn iface_from_message(i: &v1::Interface) -> Option<Iface> {
    if i.fit_converged && i.center_m.is_finite() && i.width_m > 0.0 {
        Some(Iface { x0: i.center_m, w: i.width_m, low: i.liquid_at_low_x, fit: Some((i.phi_liquid, i.phi_gas)) })
    } else if i.position_m.len() == 1 {
        Some(Iface { x0: i.position_m[0], w: f64::NAN, low: i.liquid_at_low_x, fit: None })
    } else {
        None
    }
}

fn iface_from_profile(c: &[f64], phi: &[f64], d: f64, half: usize) -> Option<Iface> {
    let (mut smooth, mut cross) = (Vec::new(), Vec::new());
    let (_, guess) = interface_guess(c, phi, half, 5.0 * d, 0.0, &mut smooth, &mut cross);
    if cross.len() != 1 || !(guess.phi_liquid > guess.phi_gas) {
        return None;
    }
    let low = guess.liquid_at_low_x;
    match fit_tanh(c, phi, guess) {
        Some(f) => Some(Iface { x0: f.center, w: f.width, low, fit: Some((f.phi_liquid, f.phi_gas)) }),
        None => Some(Iface { x0: cross[0], w: f64::NAN, low, fit: None }),
    }
}

struct Geometry {
    length: f64,
    d: f64,
    cross_section: f64,
    vp: f64,
    wall: f64,
    margin_d: Option<f64>,
}

impl Geometry {
    /// The fixed-margin rule: max(2 w, 10 d) from the interface (20 d
    /// without a fit), or the user's margin.
    fn margin(&self, f: &Iface) -> f64 {
        match self.margin_d {
            Some(m) => m * self.d,
            None if f.w.is_finite() => (2.0 * f.w).max(10.0 * self.d),
            None => 20.0 * self.d,
        }
    }

    /// (liquid lo, hi), (gas lo, hi) bulk ranges along x. A side with a
    /// thermal plateau keeps to it; the other side uses the margin rule.
    /// The end-wall margin is a floor in both cases.
    fn regions(&self, f: &Iface, thermal: &BulkRegions) -> ((f64, f64), (f64, f64)) {
        let m = self.margin(f);
        let side = |s: &Option<ThermalSide>| match s {
            Some(t) if t.reached => (t.from_interface_m, t.from_wall_m.max(self.wall)),
            _ => (m, self.wall),
        };
        let (li, lw) = side(&thermal.liquid);
        let (gi, gw) = side(&thermal.gas);
        if f.low {
            ((lw, f.x0 - li), (f.x0 + gi, self.length - gw))
        } else {
            ((f.x0 + li, self.length - lw), (gw, f.x0 - gi))
        }
    }
}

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
/// interface. T_x is the kinetic temperature of the 5 d bins, J.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct InterfaceFrame {
    pub s_fine_d: Vec<f64>,
    pub phi: Vec<f64>,
    pub phi_windows: Vec<usize>,
    pub s_coarse_d: Vec<f64>,
    pub t_x_j: Vec<f64>,
    pub t_windows: Vec<usize>,
}

/// The bulk plateaus, as window means, under one tolerance.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PlateauVariant {
    pub tolerance: f64,
    pub phi_liquid: f64,
    pub phi_gas: f64,
}

/// One window as read, before the bulk regions are known.
struct RawWindow {
    t_s: f64,
    f: Iface,
    phi: Vec<f64>,
    p_bin: Vec<f64>,
    p_cell: f64,
    t_x: Vec<f64>,
}

/// Accumulates a profile along s in bins of `width` (index 0 at s = −len).
struct FrameSum {
    width: f64,
    offset: usize,
    sum: Vec<f64>,
    n: Vec<usize>,
}

impl FrameSum {
    fn new(width: f64, length: f64) -> Self {
        let offset = (length / width).ceil() as usize + 1;
        FrameSum { width, offset, sum: vec![0.0; 2 * offset], n: vec![0; 2 * offset] }
    }
    fn add(&mut self, s: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        let j = (s / self.width).floor() as isize + self.offset as isize;
        if j >= 0 && (j as usize) < self.sum.len() {
            self.sum[j as usize] += v;
            self.n[j as usize] += 1;
        }
    }
    fn lower_edge(&self, j: usize) -> f64 {
        (j as f64 - self.offset as f64) * self.width
    }
    fn means(&self) -> Vec<f64> {
        self.sum.iter().zip(&self.n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect()
    }
}

fn frame_s(f: &Iface, x: f64) -> f64 {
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

fn bulk_regions(t: &FrameSum, windows: &[RawWindow], length: f64, tol: f64, d: f64) -> BulkRegions {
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

#[derive(Default)]
struct Block {
    n: usize,
    t: f64,
    phi: Vec<f64>,
    p: Vec<f64>,
    x0: f64,
    w: f64,
    w_n: usize,
    low: usize,
}

/// Reads one long-cell log.
pub fn read_long(path: &Path, opts: &LongOptions) -> Result<LongRun> {
    let mut log = Log::open(path)?.topics(&[Topic::Pressure, Topic::Density, Topic::Interface]);
    let meta = log.meta().clone();
    if !meta.has_end_walls() {
        return Err(Error::BadLog {
            path: path.to_path_buf(),
            message: format!("not a long-cell log: boundaries are '{}', the x ends need walls", meta.boundaries.join(",")),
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
        interface_frame: InterfaceFrame::default(),
        plateau_variants: Vec::new(),
        skip_s: cut,
        windows_skipped: 0,
        windows_without_single_interface: 0,
    };
    let mut sums = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new());
    let mut raws: Vec<RawWindow> = Vec::new();
    let (mut fc, mut cc, mut fe) = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new());
    type Cur = (u64, Option<v1::Pressure>, Option<v1::Density>, Option<v1::Interface>);
    let mut cur: Option<Cur> = None;
    let tol = 1e-9 + 1e-6 * meta.window_s;

    let mut process = |c: Cur, run: &mut LongRun| -> Result<()> {
        let (_, Some(pr), Some(de), ifc) = c else { return Ok(()) };
        if pr.time_s - pr.window_s < cut - tol {
            run.windows_skipped += 1;
            return Ok(());
        }
        let Some(fine) = de.fine.as_ref() else { return Ok(()) };
        if fine.bin_edges_m.len() != fine.phi.len() + 1 || pr.bin_edges_m.len() != pr.p_bin_pa.len() + 1 {
            return Err(Error::BadLog { path: run.path.clone(), message: format!("malformed profile at t = {} s", pr.time_s) });
        }
        let this_fc = centers(&fine.bin_edges_m);
        let this_cc = centers(&pr.bin_edges_m);
        if raws.is_empty() {
            fc = this_fc.clone();
            cc = this_cc.clone();
            fe = fine.bin_edges_m.clone();
        } else if this_fc.len() != fc.len() || this_cc.len() != cc.len() {
            return Err(Error::BadLog { path: run.path.clone(), message: format!("the profile bins change at t = {} s", pr.time_s) });
        }
        // The recorded interface first; else (no /interface, or noise gave
        // several threshold crossings) a fit here, smoothing over ±5 bins.
        let f = match ifc.as_ref().and_then(iface_from_message) {
            Some(f) => Some(f),
            None if ifc.is_none() => iface_from_profile(&this_fc, &fine.phi, geo.d, 2),
            None => iface_from_profile(&this_fc, &fine.phi, geo.d, 5),
        };
        let Some(f) = f else {
            run.windows_without_single_interface += 1;
            return Ok(());
        };
        // Kinetic temperature of the coarse bins, where the log has it.
        let coarse_phi = de.coarse.as_ref().map(|c| &c.phi[..]).unwrap_or(&[]);
        let t_x: Vec<f64> = if coarse_phi.len() == pr.pxx_kinetic_pa.len() && coarse_phi.len() == this_cc.len() {
            pr.pxx_kinetic_pa.iter().zip(coarse_phi).map(|(p, phi)| if *phi > 0.0 { p * geo.vp / phi } else { f64::NAN }).collect()
        } else {
            Vec::new()
        };
        // Time-averaged profiles.
        let (fphi, pxx, pxx2, pb, pb2) = &mut sums;
        if fphi.is_empty() {
            fphi.resize(fine.phi.len(), 0.0);
            for v in [&mut *pxx, &mut *pxx2, &mut *pb, &mut *pb2] {
                v.resize(pr.p_bin_pa.len(), 0.0);
            }
            run.profiles.fine_centers_m = this_fc.clone();
            run.profiles.coarse_centers_m = this_cc.clone();
        }
        if fphi.len() == fine.phi.len() && pb.len() == pr.p_bin_pa.len() && pr.pxx_pa.len() == pb.len() {
            for (a, b) in fphi.iter_mut().zip(&fine.phi) {
                *a += b;
            }
            for k in 0..pb.len() {
                pxx[k] += pr.pxx_pa[k];
                pxx2[k] += pr.pxx_pa[k] * pr.pxx_pa[k];
                pb[k] += pr.p_bin_pa[k];
                pb2[k] += pr.p_bin_pa[k] * pr.p_bin_pa[k];
            }
            run.profiles.windows += 1;
        }
        raws.push(RawWindow { t_s: pr.time_s, f, phi: fine.phi.clone(), p_bin: pr.p_bin_pa.clone(), p_cell: pr.p_pa, t_x });
        Ok(())
    };

    while let Some(m) = log.next_message()? {
        let t = m.log_time_ns;
        if cur.as_ref().is_some_and(|c| c.0 != t) {
            process(cur.take().expect("checked"), &mut run)?;
        }
        let c = cur.get_or_insert((t, None, None, None));
        match m.message {
            Message::Pressure(p) => c.1 = Some(p),
            Message::Density(d) => c.2 = Some(d),
            Message::Interface(i) => c.3 = Some(i),
            _ => {}
        }
    }
    if let Some(c) = cur.take() {
        process(c, &mut run)?;
    }
    let (fphi, pxx, pxx2, pb, pb2) = sums;
    let n = run.profiles.windows as f64;
    if raws.is_empty() && run.windows_without_single_interface > 0 && opts.keep_without_interface {
        return Ok(run);
    }
    if raws.is_empty() || n == 0.0 {
        return Err(Error::BadLog {
            path: path.to_path_buf(),
            message: format!(
                "no window after the transient cut at {cut:.4} s with a single liquid-gas interface \
                 ({} skipped before the cut, {} without a single interface)",
                run.windows_skipped, run.windows_without_single_interface
            ),
        });
    }
    let pr = &mut run.profiles;
    pr.fine_phi = fphi.iter().map(|s| s / n).collect();
    let se = |s: &f64, s2: &f64| {
        let m = s / n;
        if n > 1.0 { ((s2 / n - m * m).max(0.0) / (n - 1.0)).sqrt() } else { f64::NAN }
    };
    pr.pxx_pa = pxx.iter().map(|s| s / n).collect();
    pr.pxx_err_pa = pxx.iter().zip(&pxx2).map(|(a, b)| se(a, b)).collect();
    pr.p_pa = pb.iter().map(|s| s / n).collect();
    pr.p_err_pa = pb.iter().zip(&pb2).map(|(a, b)| se(a, b)).collect();

    // The interface frame, then the bulk regions it implies.
    let width = |c: &[f64]| if c.len() >= 2 { (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64 } else { geo.length };
    let mut phi_frame = FrameSum::new(width(&fc), geo.length);
    let mut t_frame = FrameSum::new(width(&cc), geo.length);
    for w in &raws {
        for (x, v) in fc.iter().zip(&w.phi) {
            phi_frame.add(frame_s(&w.f, *x), *v);
        }
        for (x, v) in cc.iter().zip(&w.t_x) {
            t_frame.add(frame_s(&w.f, *x), *v);
        }
    }
    let frame_axis = |s: &FrameSum| -> (Vec<f64>, Vec<f64>, Vec<usize>) {
        let m = s.means();
        let keep: Vec<usize> = (0..m.len()).filter(|&j| s.n[j] > 0).collect();
        (
            keep.iter().map(|&j| (s.lower_edge(j) + 0.5 * s.width) / geo.d).collect(),
            keep.iter().map(|&j| m[j]).collect(),
            keep.iter().map(|&j| s.n[j]).collect(),
        )
    };
    let (s_fine_d, phi, phi_windows) = frame_axis(&phi_frame);
    let (s_coarse_d, t_x_j, t_windows) = frame_axis(&t_frame);
    run.interface_frame = InterfaceFrame { s_fine_d, phi, phi_windows, s_coarse_d, t_x_j, t_windows };
    let thermal = |tol: f64| match opts.margin_d {
        None => bulk_regions(&t_frame, &raws, geo.length, tol, geo.d),
        Some(_) => BulkRegions { rule: "margin", tolerance: f64::NAN, liquid: None, gas: None },
    };
    run.bulk = thermal(opts.thermal_tolerance);
    if opts.margin_d.is_none() {
        for tol in THERMAL_TOLERANCE_RANGE {
            let b = thermal(tol);
            let (mut sl, mut sg, mut k) = (0.0, 0.0, 0usize);
            for w in &raws {
                let ((l0, l1), (g0, g1)) = geo.regions(&w.f, &b);
                let (l, g) = (region_mean(&fc, &w.phi, l0, l1), region_mean(&fc, &w.phi, g0, g1));
                if l.is_finite() && g.is_finite() {
                    sl += l;
                    sg += g;
                    k += 1;
                }
            }
            let kf = k as f64;
            run.plateau_variants.push(PlateauVariant { tolerance: tol, phi_liquid: sl / kf, phi_gas: sg / kf });
        }
    }

    let bulk = run.bulk.clone();
    let mut block = Block::default();
    for w in &raws {
        let f = w.f;
        let ((l0, l1), (g0, g1)) = geo.regions(&f, &bulk);
        let phi_l = region_mean(&fc, &w.phi, l0, l1);
        let phi_g = region_mean(&fc, &w.phi, g0, g1);
        let p_l = region_mean(&cc, &w.p_bin, l0, l1);
        let p_g = region_mean(&cc, &w.p_bin, g0, g1);
        let (mut s, mut n) = (0.0, 0usize);
        for (x, p) in cc.iter().zip(&w.p_bin) {
            if (*x >= l0 && *x <= l1) || (*x >= g0 && *x <= g1) {
                s += p;
                n += 1;
            }
        }
        let x0 = f.x0.clamp(0.0, geo.length);
        let liquid_len = if f.low { x0 } else { geo.length - x0 };
        // Particles on the liquid side of x0, partial bin by its fraction.
        let mut n_liq = 0.0;
        for (k, phi) in w.phi.iter().enumerate() {
            let (a, b) = (fe[k], fe[k + 1]);
            let inside = if f.low { (x0.min(b) - a).max(0.0) } else { (b - x0.max(a)).max(0.0) };
            n_liq += phi * inside * geo.cross_section / geo.vp;
        }
        run.windows.push(WindowObs {
            t_s: w.t_s,
            x0_m: x0,
            width_m: f.w,
            liquid_at_low_x: f.low,
            fit_converged: f.fit.is_some(),
            phi_liquid_plateau: phi_l,
            phi_gas_plateau: phi_g,
            phi_liquid_fit: f.fit.map_or(f64::NAN, |x| x.0),
            phi_gas_fit: f.fit.map_or(f64::NAN, |x| x.1),
            p_liquid_pa: p_l,
            p_gas_pa: p_g,
            p_bulk_pa: if n > 0 { s / n as f64 } else { f64::NAN },
            p_cell_pa: w.p_cell,
            f_liquid: liquid_len / geo.length,
            n_liquid: n_liq,
        });
        // Per-phase blocks.
        if block.phi.len() != w.phi.len() || block.p.len() != w.p_bin.len() {
            block = Block { phi: vec![0.0; w.phi.len()], p: vec![0.0; w.p_bin.len()], ..Block::default() };
        }
        for (a, b) in block.phi.iter_mut().zip(&w.phi) {
            *a += b;
        }
        for (a, b) in block.p.iter_mut().zip(&w.p_bin) {
            *a += b;
        }
        block.n += 1;
        block.t += w.t_s;
        block.x0 += x0;
        if f.w.is_finite() {
            block.w += f.w;
            block.w_n += 1;
        }
        block.low += f.low as usize;
        if block.n >= opts.block_windows.max(1) {
            let k = block.n as f64;
            let bf = Iface {
                x0: block.x0 / k,
                w: if block.w_n > 0 { block.w / block.w_n as f64 } else { f64::NAN },
                low: 2 * block.low >= block.n,
                fit: None,
            };
            let phi: Vec<f64> = block.phi.iter().map(|x| x / k).collect();
            let p: Vec<f64> = block.p.iter().map(|x| x / k).collect();
            let ((l0, l1), (g0, g1)) = geo.regions(&bf, &bulk);
            run.blocks.push(PhaseBlock {
                t_s: block.t / k,
                v_liquid: 1.0 / region_mean(&fc, &phi, l0, l1),
                p_liquid_pa: region_mean(&cc, &p, l0, l1),
                v_gas: 1.0 / region_mean(&fc, &phi, g0, g1),
                p_gas_pa: region_mean(&cc, &p, g0, g1),
            });
            block = Block { phi: vec![0.0; w.phi.len()], p: vec![0.0; w.p_bin.len()], ..Block::default() };
        }
    }
    Ok(run)
}
