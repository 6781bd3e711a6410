//! One streaming pass over a long-cell log (end walls in x, one interface):
//! per-window phase observables, time-averaged profiles, and per-phase
//! block averages. Everything the long-cell analyzers need comes from here.
//!
//! Phase regions: the interface centre x0 and width w come from the
//! window's /interface message (its tanh fit when converged, otherwise its
//! single threshold crossing), or, for logs without /interface, from the
//! same fit done here on the /density fine profile (also when the recorded
//! profile had several threshold crossings: smoothed more here). The bulk liquid and
//! bulk gas are the parts of the cell farther than a margin from x0
//! (default max(2 w, 10 d), or 20 d without a fit) and farther than 5 d from
//! the end walls, where layering distorts the density.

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
}

impl Default for LongOptions {
    fn default() -> Self {
        LongOptions { skip: None, margin_d: None, wall_margin_d: 5.0, block_windows: 5, keep_without_interface: false }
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
    /// (liquid lo, hi), (gas lo, hi) bulk ranges along x.
    fn regions(&self, f: &Iface) -> ((f64, f64), (f64, f64)) {
        let m = match self.margin_d {
            Some(m) => m * self.d,
            None if f.w.is_finite() => (2.0 * f.w).max(10.0 * self.d),
            None => 20.0 * self.d,
        };
        let low = (self.wall, f.x0 - m);
        let high = (f.x0 + m, self.length - self.wall);
        if f.low { (low, high) } else { (high, low) }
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
        skip_s: cut,
        windows_skipped: 0,
        windows_without_single_interface: 0,
    };
    let mut sums = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new());
    let mut block = Block::default();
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
        let fc = centers(&fine.bin_edges_m);
        let cc = centers(&pr.bin_edges_m);
        // The recorded interface first; else (no /interface, or noise gave
        // several threshold crossings) a fit here, smoothing over ±5 bins.
        let f = match ifc.as_ref().and_then(iface_from_message) {
            Some(f) => Some(f),
            None if ifc.is_none() => iface_from_profile(&fc, &fine.phi, geo.d, 2),
            None => iface_from_profile(&fc, &fine.phi, geo.d, 5),
        };
        let Some(f) = f else {
            run.windows_without_single_interface += 1;
            return Ok(());
        };
        let ((l0, l1), (g0, g1)) = geo.regions(&f);
        let phi_l = region_mean(&fc, &fine.phi, l0, l1);
        let phi_g = region_mean(&fc, &fine.phi, g0, g1);
        let p_l = region_mean(&cc, &pr.p_bin_pa, l0, l1);
        let p_g = region_mean(&cc, &pr.p_bin_pa, g0, g1);
        let (mut s, mut n) = (0.0, 0usize);
        for (x, p) in cc.iter().zip(&pr.p_bin_pa) {
            if (*x >= l0 && *x <= l1) || (*x >= g0 && *x <= g1) {
                s += p;
                n += 1;
            }
        }
        let x0 = f.x0.clamp(0.0, geo.length);
        let liquid_len = if f.low { x0 } else { geo.length - x0 };
        // Particles on the liquid side of x0, partial bin by its fraction.
        let mut n_liq = 0.0;
        for (k, phi) in fine.phi.iter().enumerate() {
            let (a, b) = (fine.bin_edges_m[k], fine.bin_edges_m[k + 1]);
            let inside = if f.low { (x0.min(b) - a).max(0.0) } else { (b - x0.max(a)).max(0.0) };
            n_liq += phi * inside * geo.cross_section / geo.vp;
        }
        run.windows.push(WindowObs {
            t_s: pr.time_s,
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
            p_cell_pa: pr.p_pa,
            f_liquid: liquid_len / geo.length,
            n_liquid: n_liq,
        });
        // Time-averaged profiles.
        let (fphi, pxx, pxx2, pb, pb2) = &mut sums;
        if fphi.is_empty() {
            fphi.resize(fine.phi.len(), 0.0);
            for v in [&mut *pxx, &mut *pxx2, &mut *pb, &mut *pb2] {
                v.resize(pr.p_bin_pa.len(), 0.0);
            }
            run.profiles.fine_centers_m = fc.clone();
            run.profiles.coarse_centers_m = cc.clone();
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
        // Per-phase blocks.
        if block.phi.len() != fine.phi.len() || block.p.len() != pr.p_bin_pa.len() {
            block = Block { phi: vec![0.0; fine.phi.len()], p: vec![0.0; pr.p_bin_pa.len()], ..Block::default() };
        }
        for (a, b) in block.phi.iter_mut().zip(&fine.phi) {
            *a += b;
        }
        for (a, b) in block.p.iter_mut().zip(&pr.p_bin_pa) {
            *a += b;
        }
        block.n += 1;
        block.t += pr.time_s;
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
            let ((l0, l1), (g0, g1)) = geo.regions(&bf);
            run.blocks.push(PhaseBlock {
                t_s: block.t / k,
                v_liquid: 1.0 / region_mean(&fc, &phi, l0, l1),
                p_liquid_pa: region_mean(&cc, &p, l0, l1),
                v_gas: 1.0 / region_mean(&fc, &phi, g0, g1),
                p_gas_pa: region_mean(&cc, &p, g0, g1),
            });
            block.phi.iter_mut().for_each(|x| *x = 0.0);
            block.p.iter_mut().for_each(|x| *x = 0.0);
            block.n = 0;
            block.t = 0.0;
            block.x0 = 0.0;
            block.w = 0.0;
            block.w_n = 0;
            block.low = 0;
        }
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
    if run.windows.is_empty() && run.windows_without_single_interface > 0 && opts.keep_without_interface {
        return Ok(run);
    }
    if run.windows.is_empty() || n == 0.0 {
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
    Ok(run)
}
