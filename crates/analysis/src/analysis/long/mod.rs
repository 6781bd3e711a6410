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
use crate::replay::typed::{Log, Message, RunMeta, Topic};
use crate::schema::v1;
use std::path::{Path, PathBuf};

mod iface;
mod thermal;

use iface::{Iface, iface_from_message, iface_from_profile};
use thermal::{FrameSum, bulk_regions, frame_s};
pub use thermal::{BulkRegions, InterfaceFrame, PlateauVariant, THERMAL_MIN_LENGTH_D, THERMAL_TOLERANCE, THERMAL_TOLERANCE_RANGE, ThermalSide};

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

/// One window as read, before the bulk regions are known.
struct RawWindow {
    t_s: f64,
    f: Iface,
    phi: Vec<f64>,
    p_bin: Vec<f64>,
    p_cell: f64,
    t_x: Vec<f64>,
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
