//! The two halves of [`super::read_long`]: the streaming pass that reads
//! each window's profiles and layout, and the assembly of the kept windows
//! into profiles, bulk regions, observables and blocks.

use super::domains::{count_changes, modal_key};
use super::obs::{MIDDLE_CUT, MIDDLE_CUT_STRICT, Regions, regions, variant_means, window_obs};
use super::thermal::{FrameSum, domain_frames, domain_sides, frame_s, nearest, phase_sides};
use super::{BulkRegions, Domain, Geometry, InterfaceFrame, LongOptions, LongRun, PhaseBlock, PlateauVariant, RawWindow};
use super::{THERMAL_SIGMAS, THERMAL_TOLERANCE_RANGE, centers, window_layout};
use crate::error::{Error, Result};
use crate::replay::typed::{Log, Message};
use crate::schema::v1;

/// Bin centres of the fine and coarse profiles, and the fine edges.
pub(super) struct Bins {
    fc: Vec<f64>,
    cc: Vec<f64>,
    fe: Vec<f64>,
}

type Cur = (u64, Option<v1::Pressure>, Option<v1::Density>, Option<v1::Interface>);

/// Reads every window after the cut.
pub(super) fn stream(log: &mut Log, run: &mut LongRun, geo: &Geometry, cut: f64) -> Result<(Vec<RawWindow>, Bins)> {
    let tol = 1e-9 + 1e-6 * run.meta.window_s;
    let mut raws: Vec<RawWindow> = Vec::new();
    let mut bins = Bins { fc: Vec::new(), cc: Vec::new(), fe: Vec::new() };
    let mut process = |c: Cur, run: &mut LongRun| -> Result<()> {
        let (_, Some(pr), Some(de), ifc) = c else { return Ok(()) };
        if pr.time_s - pr.window_s < cut - tol {
            run.windows_skipped += 1;
            return Ok(());
        }
        let Some(fine) = de.fine.as_ref() else { return Ok(()) };
        if fine.bin_edges_m.len() != fine.phi.len() + 1 || pr.bin_edges_m.len() != pr.p_bin_pa.len() + 1 || pr.pxx_pa.len() != pr.p_bin_pa.len() {
            return Err(Error::BadLog { path: run.path.clone(), message: format!("malformed profile at t = {} s", pr.time_s) });
        }
        let this_fc = centers(&fine.bin_edges_m);
        let this_cc = centers(&pr.bin_edges_m);
        if raws.is_empty() {
            bins = Bins { fc: this_fc.clone(), cc: this_cc.clone(), fe: fine.bin_edges_m.clone() };
        } else if this_fc.len() != bins.fc.len() || this_cc.len() != bins.cc.len() {
            return Err(Error::BadLog { path: run.path.clone(), message: format!("the profile bins change at t = {} s", pr.time_s) });
        }
        let layout = window_layout(ifc.as_ref(), &this_fc, &fine.phi, geo.d);
        // Kinetic temperature of the coarse bins, where the log has it.
        let coarse_phi = de.coarse.as_ref().map(|c| &c.phi[..]).unwrap_or(&[]);
        let t_x: Vec<f64> = if coarse_phi.len() == pr.pxx_kinetic_pa.len() && coarse_phi.len() == this_cc.len() {
            pr.pxx_kinetic_pa.iter().zip(coarse_phi).map(|(p, phi)| if *phi > 0.0 { p * geo.vp / phi } else { f64::NAN }).collect()
        } else {
            Vec::new()
        };
        raws.push(RawWindow { t_s: pr.time_s, layout, phi: fine.phi.clone(), p_bin: pr.p_bin_pa.clone(), pxx: pr.pxx_pa.clone(), p_cell: pr.p_pa, t_x });
        Ok(())
    };
    let mut cur: Option<Cur> = None;
    while let Some(m) = log.next_message()? {
        let t = m.log_time_ns;
        if cur.as_ref().is_some_and(|c| c.0 != t) {
            process(cur.take().expect("checked"), run)?;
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
        process(c, run)?;
    }
    Ok((raws, bins))
}

/// The kept windows (the run's layout in the averaged span) and the count bookkeeping.
fn select(run: &mut LongRun, raws: Vec<RawWindow>, opts: &LongOptions) -> Vec<RawWindow> {
    // Each window by its start time: a change dates from the start of its first block.
    let series: Vec<(f64, usize)> = raws.iter().map(|w| (w.t_s - run.meta.window_s, w.layout.ifaces.len())).collect();
    for &(_, n) in &series {
        if run.n_interfaces_windows.len() <= n {
            run.n_interfaces_windows.resize(n + 1, 0);
        }
        run.n_interfaces_windows[n] += 1;
    }
    let (changes, start) = count_changes(&series);
    let start = if opts.all_spans { 0 } else { start };
    run.interface_changes = changes;
    if let Some(w) = series.get(start) {
        run.span_start_s = w.0;
    }
    let span: Vec<RawWindow> = raws.into_iter().skip(start).collect();
    run.span_windows = span.len();
    run.windows_without_single_interface = span.iter().filter(|w| w.layout.ifaces.len() != 1).count();
    run.single_fit_windows = span.iter().filter(|w| w.layout.ifaces.len() == 1 && w.layout.ifaces[0].fit.is_some()).count();
    let with: Vec<&super::Layout> = span.iter().map(|w| &w.layout).filter(|l| !l.ifaces.is_empty()).collect();
    let Some((n, first)) = modal_key(&with) else { return Vec::new() };
    run.n_interfaces = n;
    run.first_phase = first;
    span.into_iter().filter(|w| w.layout.ifaces.len() == n && w.layout.first == first).collect()
}

/// Time-averaged profiles of the kept windows.
fn profiles(run: &mut LongRun, kept: &[RawWindow], bins: &Bins) {
    let n = kept.len() as f64;
    let pr = &mut run.profiles;
    pr.fine_centers_m = bins.fc.clone();
    pr.coarse_centers_m = bins.cc.clone();
    pr.windows = kept.len();
    let mean_se = |get: &dyn Fn(&RawWindow) -> &[f64], len: usize| -> (Vec<f64>, Vec<f64>) {
        let (mut s, mut s2) = (vec![0.0; len], vec![0.0; len]);
        for w in kept {
            for (k, v) in get(w).iter().enumerate() {
                s[k] += v;
                s2[k] += v * v;
            }
        }
        let m: Vec<f64> = s.iter().map(|x| x / n).collect();
        let se = m.iter().zip(&s2).map(|(m, b)| if n > 1.0 { ((b / n - m * m).max(0.0) / (n - 1.0)).sqrt() } else { f64::NAN }).collect();
        (m, se)
    };
    pr.fine_phi = mean_se(&|w| &w.phi, bins.fc.len()).0;
    (pr.pxx_pa, pr.pxx_err_pa) = mean_se(&|w| &w.pxx, bins.cc.len());
    (pr.p_pa, pr.p_err_pa) = mean_se(&|w| &w.p_bin, bins.cc.len());
}

/// φ and T_x in the frame of each window's nearest interface.
fn interface_frame(kept: &[RawWindow], bins: &Bins, geo: &Geometry) -> InterfaceFrame {
    let width = |c: &[f64]| if c.len() >= 2 { (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64 } else { geo.length };
    let mut phi_frame = FrameSum::new(width(&bins.fc), geo.length);
    let mut t_frame = FrameSum::new(width(&bins.cc), geo.length);
    for w in kept {
        for (x, v) in bins.fc.iter().zip(&w.phi) {
            if let Some(f) = nearest(&w.layout, *x) {
                phi_frame.add(frame_s(f, *x), *v);
            }
        }
        for (x, v) in bins.cc.iter().zip(&w.t_x) {
            if let Some(f) = nearest(&w.layout, *x) {
                t_frame.add(frame_s(f, *x), *v);
            }
        }
        phi_frame.next_window();
        t_frame.next_window();
    }
    let axis = |s: &FrameSum| -> (Vec<f64>, Vec<f64>, Vec<usize>) {
        let m = s.means();
        let keep: Vec<usize> = (0..m.len()).filter(|&j| s.n[j] > 0).collect();
        (keep.iter().map(|&j| s.mid(j) / geo.d).collect(), keep.iter().map(|&j| m[j]).collect(), keep.iter().map(|&j| s.n[j]).collect())
    };
    let (s_fine_d, phi, phi_windows) = axis(&phi_frame);
    let (s_coarse_d, t_x_j, t_windows) = axis(&t_frame);
    InterfaceFrame { s_fine_d, phi, phi_windows, s_coarse_d, t_x_j, t_windows }
}

pub(super) fn assemble(mut run: LongRun, raws: Vec<RawWindow>, bins: Bins, geo: &Geometry, opts: &LongOptions) -> Result<LongRun> {
    let all = raws.len();
    let kept = select(&mut run, raws, opts);
    if kept.is_empty() {
        if all > 0 && opts.keep_without_interface {
            return Ok(run);
        }
        return Err(Error::BadLog {
            path: run.path.clone(),
            message: format!(
                "no window after the transient cut at {:.4} s with a liquid-gas interface ({} skipped before the cut, {} without one)",
                run.skip_s,
                run.windows_skipped,
                run.n_interfaces_windows.first().copied().unwrap_or(0)
            ),
        });
    }
    profiles(&mut run, &kept, &bins);
    run.interface_frame = interface_frame(&kept, &bins, geo);
    let frames = domain_frames(&kept.iter().map(|w| (&w.layout, &w.t_x[..])).collect::<Vec<_>>(), &bins.cc, geo.length);
    let sides_at = |tol: (f64, f64)| match opts.margin_d {
        None => domain_sides(&frames, kept.len(), tol, geo.wall, geo.d),
        Some(_) => vec![None; frames.frames.len()],
    };
    // The middle of a plateau-less gas between two interfaces is a thermal-rule choice; `--margin` imposes the margin.
    let middle = |q: f64| opts.margin_d.is_none().then_some(q);
    let regions_at = |sides: &[Option<super::ThermalSide>], q: Option<f64>| -> Vec<Regions> {
        kept.iter().map(|w| regions(&w.layout, &frames.edges, sides, geo, q)).collect()
    };
    let sides = sides_at((opts.thermal_tolerance, THERMAL_SIGMAS));
    let (liquid, gas) = phase_sides(&sides, run.first_phase);
    run.bulk = match opts.margin_d {
        None => BulkRegions { rule: "thermal".into(), tolerance: opts.thermal_tolerance, liquid, gas },
        Some(_) => BulkRegions { rule: "margin".into(), tolerance: f64::NAN, liquid: None, gas: None },
    };
    if opts.margin_d.is_none() {
        // The stricter test also halves the middle stretch of a plateau-less gas.
        for ((tolerance, sigmas), q) in THERMAL_TOLERANCE_RANGE.into_iter().zip([MIDDLE_CUT_STRICT, MIDDLE_CUT]) {
            let (phi_liquid, phi_gas, p_star_pa) = variant_means(&kept, &regions_at(&sides_at((tolerance, sigmas)), middle(q)), &bins.fc, &bins.cc);
            run.plateau_variants.push(PlateauVariant { tolerance, sigmas, phi_liquid, phi_gas, p_star_pa });
        }
    }
    let rs = regions_at(&sides, middle(MIDDLE_CUT));
    let layout = &kept[0].layout;
    run.domains = (0..frames.frames.len())
        .map(|k| Domain {
            phase: layout.phase(k),
            from_m: frames.edges[k],
            to_m: frames.edges[k + 1],
            plateau: sides[k],
            used: rs[0].used[k],
            bulk: rs[0].rules[k],
            phi_plateau: Vec::with_capacity(kept.len()),
        })
        .collect();
    for (w, r) in kept.iter().zip(&rs) {
        let (o, per_domain) = window_obs(w, r, geo, &bins.fc, &bins.cc, &bins.fe);
        run.windows.push(o);
        for (d, v) in run.domains.iter_mut().zip(per_domain) {
            d.phi_plateau.push(v);
        }
    }
    run.blocks = blocks(&run.windows, opts.block_windows.max(1));
    Ok(run)
}

/// Per-phase block means of the windows' plateaus and pressures (v = 1/φ of the block's mean φ).
fn blocks(ws: &[super::WindowObs], b: usize) -> Vec<PhaseBlock> {
    ws.chunks_exact(b)
        .map(|ch| {
            let m = |f: fn(&super::WindowObs) -> f64| -> f64 {
                let v: Vec<f64> = ch.iter().map(f).filter(|x| x.is_finite()).collect();
                if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
            };
            PhaseBlock {
                t_s: m(|w| w.t_s),
                v_liquid: 1.0 / m(|w| w.phi_liquid_plateau),
                p_liquid_pa: m(|w| w.p_liquid_pa),
                v_gas: 1.0 / m(|w| w.phi_gas_plateau),
                p_gas_pa: m(|w| w.p_gas_pa),
            }
        })
        .collect()
}
