//! Builds the [`Summary`] of a collected sweep from the analyzers' typed
//! results (DIR/collect) and the manifest, in the order the physics reads:
//! small cells and equal areas, t_c → 0, the phase diagram, long cells and
//! P*, restitution, sizes, fluctuations, bookkeeping.

use super::inputs::{self, Finite, Maxwell, finite_value as num, read};
use super::types::*;
use super::{Sig, Start, close, line, sig, start, weighted};
use crate::check::State;
use crate::collect::{Collected, Curve};
use crate::manifest::{Role, Sweep};
use granlog_analysis::stats;

/// A small-cell curve with its equal-areas result (None: not whole, or no loop).
pub(super) struct EosCurve {
    pub sig: Sig,
    pub maxwell: Option<Maxwell>,
    pub id: String,
    /// A whole curve whose smoothed P(v) is monotonic (`maxwell` found no loop).
    pub monotonic: bool,
    /// A whole curve whose P(v) has a loop but no equal-areas construction
    /// inside the sampled densities: `maxwell`'s reason.
    pub loop_without_construction: Option<String>,
}

impl EosCurve {
    /// Whether P(v) has a loop: None while the curve is not whole (or its
    /// `maxwell` step failed for another reason).
    pub fn has_loop(&self) -> Option<bool> {
        if self.maxwell.is_some() || self.loop_without_construction.is_some() {
            Some(true)
        } else if self.monotonic {
            Some(false)
        } else {
            None
        }
    }
}

/// `maxwell`'s errors that come after it found the loop's spinodals: the
/// loop is there, the tie line's ends are not inside the sampled range.
const AFTER_THE_LOOP: [&str; 3] = ["no balancing pressure inside the sampled range", "does not extend far enough past the loop", "does not meet the outer branches"];

/// The small cells: every EOS curve, and those not whole or with unstable runs.
struct SmallCells {
    curves: Vec<EosCurve>,
    partial: Vec<PartialCurve>,
    unstable: Vec<UnstableCurve>,
}

/// Whether task `t` has ended: complete, or unstable (rerunning gives the same).
fn ended(c: &Collected, t: usize) -> bool {
    matches!(c.rows[t].state, State::Complete | State::Unstable)
}

fn params_text(cv: &Curve) -> String {
    serde_json::to_string(&cv.parameters).unwrap_or_default()
}

/// One EOS curve: whether it is whole, its unstable runs, its equal areas.
fn small_cell(sweep: &Sweep, c: &Collected, cv: &Curve, s: Sig, out: &mut SmallCells, missing: &mut Vec<String>) {
    let is_refinement = |t: usize| sweep.manifest.group(&sweep.manifest.tasks[t].group).is_some_and(|g| g.refines.is_some());
    // Refinement runs only add points to a finished grid, so the grid alone
    // decides whether the curve is whole; a loop from part of its densities
    // is not the curve's.
    let grid: Vec<usize> = cv.tasks.iter().copied().filter(|&t| !is_refinement(t)).collect();
    let whole = grid.iter().filter(|&&t| ended(c, t)).count() == grid.len();
    if !whole {
        out.partial.push(PartialCurve { curve: cv.id.clone(), parameters: cv.parameters.clone(), runs_complete: cv.complete.len(), runs: cv.tasks.len() });
        missing.push(format!("curve {} {}: {} of {} runs complete, no equal areas yet", cv.id, params_text(cv), cv.complete.len(), cv.tasks.len()));
    }
    let unstable = cv.tasks.iter().filter(|&&t| c.rows[t].state == State::Unstable).count();
    let mx: Option<Maxwell> = if whole { read(&sweep.dir, &format!("maxwell-{}.json", cv.id)) } else { None };
    if unstable > 0 {
        out.unstable.push(UnstableCurve { curve: cv.id.clone(), parameters: cv.parameters.clone(), unstable, runs: cv.tasks.len() });
        if whole && mx.is_none() {
            missing.push(format!(
                "curve {} {}: no equal areas: {unstable} of {} runs stopped as numerically unstable (overlap past integration.abort_overlap_d), too few densities left",
                cv.id,
                params_text(cv),
                cv.tasks.len()
            ));
        }
    }
    // A whole curve whose P(v) has no loop is a result, not a gap.
    let monotonic = whole
        && mx.is_none()
        && c.steps.iter().any(|st| st.id == format!("maxwell:{}", cv.id) && st.message.as_deref().is_some_and(|m| m.contains("no van der Waals loop")));
    let step_message = c.steps.iter().find(|st| st.id == format!("maxwell:{}", cv.id)).and_then(|st| st.message.as_deref());
    let loop_without_construction = (whole && mx.is_none())
        .then(|| step_message.and_then(|m| AFTER_THE_LOOP.iter().find(|r| m.contains(*r))))
        .flatten()
        .map(|r| format!("no equal areas: {r}"));
    out.curves.push(EosCurve { sig: s, maxwell: mx, id: cv.id.clone(), monotonic, loop_without_construction });
}

fn small_cells(sweep: &Sweep, c: &Collected, missing: &mut Vec<String>) -> SmallCells {
    let mut out = SmallCells { curves: Vec::new(), partial: Vec::new(), unstable: Vec::new() };
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Eos) {
        if let Some(s) = cv.tasks.first().and_then(|&t| sig(c, t)) {
            small_cell(sweep, c, cv, s, &mut out, missing);
        }
    }
    out
}

/// (t_c, value, error) of one equal-areas quantity on the A 2.1 d, ε 0.8 curves.
pub(super) fn tc_points(eos: &[EosCurve], q: impl Fn(&Maxwell) -> Option<(f64, f64)>) -> Vec<(f64, f64, f64)> {
    eos.iter()
        .filter(|e| !e.sig.event && close(e.sig.amplitude_d, 2.1) && close(e.sig.restitution, 0.8))
        .filter_map(|e| {
            let (v, err) = q(e.maxwell.as_ref()?)?;
            Some((e.sig.contact_time_s, v, err))
        })
        .collect()
}

pub(super) fn p_ea(m: &Maxwell) -> Option<(f64, f64)> {
    Some((m.p_ea_pa.get()?, m.p_ea_err_pa.get()?))
}

/// t_c → 0: P_EA and the binodals linear in t_c, from ≥ 3 contact times.
fn tc_limit(eos: &[EosCurve], missing: &mut Vec<String>) -> (Vec<ContactTime>, TcLimit) {
    let series = tc_points(eos, p_ea);
    let fit = |pts: Vec<(f64, f64, f64)>| line(&pts).filter(|_| pts.len() >= 3);
    let p = fit(series.clone());
    if p.is_none() {
        missing.push(format!("p_ea_tc0_pa: equal areas at {} of the 3 contact times", series.len()));
    }
    let g = fit(tc_points(eos, |m| inputs::binodal(m, "phi_gas")));
    let l = fit(tc_points(eos, |m| inputs::binodal(m, "phi_liquid")));
    let limit = TcLimit {
        p_ea_tc0_pa: p.map(|l| l.0),
        p_ea_tc0_err_pa: p.map(|l| l.1),
        p_ea_tc_slope_pa_per_s: p.map(|l| l.2),
        p_ea_tc_slope_err_pa_per_s: p.map(|l| l.3),
        p_ea_tc_fit_chi2_per_dof: p.map(|l| l.4),
        phi_gas_tc0: g.map(|l| l.0),
        phi_gas_tc0_err: g.map(|l| l.1),
        phi_liquid_tc0: l.map(|l| l.0),
        phi_liquid_tc0_err: l.map(|l| l.1),
    };
    let series = series.into_iter().map(|(t, p, e)| ContactTime { contact_time_s: t, p_ea_pa: p, p_ea_err_pa: e }).collect();
    (series, limit)
}

/// Binodals and spinodals against amplitude, at ε 0.8 and the protocol's t_c.
fn phase_diagram(eos: &[EosCurve], contact_time_s: f64) -> Vec<PhasePoint> {
    let mut pd: Vec<PhasePoint> = eos
        .iter()
        .filter(|e| close(e.sig.restitution, 0.8) && close(e.sig.contact_time_s, contact_time_s))
        .filter_map(|e| {
            let m = e.maxwell.as_ref()?;
            let inv = |v: Finite| v.get().map(|v| 1.0 / v);
            let inv_err = |v: Finite, err: Finite| Some(err.get()? / v.get()?.powi(2));
            Some(PhasePoint {
                amplitude_d: e.sig.amplitude_d,
                phi_gas: m.phi_gas.get(),
                phi_gas_err: m.phi_gas_err.get(),
                phi_liquid: m.phi_liquid.get(),
                phi_liquid_err: m.phi_liquid_err.get(),
                phi_spinodal_gas: inv(m.v_spinodal_gas),
                phi_spinodal_gas_err: inv_err(m.v_spinodal_gas, m.v_spinodal_gas_err),
                phi_spinodal_liquid: inv(m.v_spinodal_liquid),
                phi_spinodal_liquid_err: inv_err(m.v_spinodal_liquid, m.v_spinodal_liquid_err),
                p_ea_pa: m.p_ea_pa.get(),
                p_ea_err_pa: m.p_ea_err_pa.get(),
            })
        })
        .collect();
    pd.sort_by(|a, b| a.amplitude_d.total_cmp(&b.amplitude_d));
    pd
}

/// A separated long cell at A 2.1 d: its P* and what it was run at.
#[derive(Debug, Clone, Copy)]
struct Separated {
    p: f64,
    err: f64,
    sig: Sig,
}

/// The long cells: every run, the separated ones at A 2.1 d, and the lever
/// rule over the reference drive's longest cells.
struct LongCells {
    runs: Vec<LongRun>,
    separated: Vec<Separated>,
    lever: Option<LeverSummary>,
}

/// The equal-areas liquid binodal at amplitude `a` (ε 0.8, any engine).
fn liquid_binodal(eos: &[EosCurve], a: f64) -> Option<f64> {
    eos.iter().filter(|e| close(e.sig.amplitude_d, a) && close(e.sig.restitution, 0.8)).find_map(|e| e.maxwell.as_ref()?.phi_liquid.get())
}

/// "random"; a slab "slab-near" when its liquid is within 20 % of the
/// equal-areas liquid binodal (the liquid holds most of the particles),
/// else "slab-off"; None without a binodal or for another placement.
pub(super) fn start_kind(placement: &str, slab_phi_liquid: f64, binodal: Option<f64>) -> Option<String> {
    match placement {
        "random" => Some("random".into()),
        "slab" => binodal.map(|b| if (slab_phi_liquid / b - 1.0).abs() <= 0.2 { "slab-near" } else { "slab-off" }.into()),
        _ => None,
    }
}

fn long_run(task: usize, s: Sig, st: &Start, binodal: Option<f64>, r: &inputs::CoexistenceRun, ph: Option<&inputs::Phases>) -> LongRun {
    LongRun {
        task,
        seed: st.seed,
        start: start_kind(&st.placement, st.slab_phi_liquid, binodal),
        length_d: s.length_d,
        width_d: s.width_d,
        restitution: s.restitution,
        amplitude_d: s.amplitude_d,
        contact_time_s: s.contact_time_s,
        relax_s: st.skip_s,
        average_s: st.skip_s.map(|k| st.duration_s - k),
        span_start_s: r.span_start_s.get(),
        phi_mean: r.phi_mean.get(),
        separated: r.separated,
        classification_reason: Some(r.classification_reason.clone()),
        p_star_pa: r.p_star_pa.get(),
        p_star_err_pa: r.p_star_err_pa.get(),
        p_star_sys_pa: r.p_star_sys_pa.get(),
        phi_gas: r.phi_gas_plateau.get(),
        phi_gas_err: r.phi_gas_plateau_err.get(),
        phi_liquid: r.phi_liquid_plateau.get(),
        phi_liquid_err: r.phi_liquid_plateau_err.get(),
        phi_gas_sys: r.phi_gas_plateau_sys.get(),
        phi_liquid_sys: r.phi_liquid_plateau_sys.get(),
        gas_thermal_plateau: Some(r.gas_thermal_plateau),
        liquid_thermal_plateau: Some(r.liquid_thermal_plateau),
        liquid_fraction: r.f_liquid.get(),
        liquid_fraction_err: r.f_liquid_err.get(),
        liquid_fraction_equimolar: r.f_liquid_equimolar.get(),
        liquid_fraction_dividing_sys: r.f_liquid_dividing_sys.get(),
        liquid_fraction_lever: r.f_liquid_lever.get(),
        liquid_fraction_shortfall_liquid: r.f_shortfall_liquid.get(),
        liquid_fraction_shortfall_gas: r.f_shortfall_gas.get(),
        p_xx_pa: r.p_xx_pa.get(),
        p_xx_err_pa: r.p_xx_err_pa.get(),
        p_cell_autocorrelation_lag1: r.p_cell_autocorrelation_lag1.get(),
        p_cell_autocorrelation_lag2: r.p_cell_autocorrelation_lag2.get(),
        breathing_period_s: ph.and_then(|p| num(p.breathing.breathing_period_s)),
        breathing_period_predicted_s: ph.and_then(|p| num(p.breathing.breathing_period_predicted_s)),
        breathing_period_err_s: ph.and_then(|p| num(p.breathing.breathing_period_err_s)),
        breathing_period_predicted_err_s: ph.and_then(|p| num(p.breathing.breathing_period_predicted_err_s)),
        p_liquid_minus_gas_pa: ph.and_then(|p| num(p.p_liquid_minus_gas_pa)),
        p_liquid_minus_gas_err_pa: ph.and_then(|p| num(p.p_liquid_minus_gas_err_pa)),
        p_star_err_breathing_pa: ph.and_then(|p| num(p.p_star_err_breathing_pa)),
        p_liquid_minus_gas_blocks: ph.map(|p| p.p_liquid_minus_gas_blocks.clone()).unwrap_or_default(),
    }
}

fn lever_of(cv: &Curve, s: Sig, l: inputs::Lever) -> LeverSummary {
    LeverSummary {
        curve: cv.id.clone(),
        length_d: s.length_d,
        n_runs: Some(l.n_runs as u64),
        phi_gas: l.phi_gas.get(),
        phi_gas_err: l.phi_gas_err.get(),
        phi_liquid: l.phi_liquid.get(),
        phi_liquid_err: l.phi_liquid_err.get(),
        chi2_per_dof: l.chi2_per_dof.get(),
        r_squared: l.r_squared.get(),
    }
}

fn long_cells(sweep: &Sweep, c: &Collected, eos: &[EosCurve], contact_time_s: f64) -> LongCells {
    let mut out = LongCells { runs: Vec::new(), separated: Vec::new(), lever: None };
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Coexistence) {
        let first = cv.tasks.first().and_then(|&t| sig(c, t));
        if let (Some(s), Some(l)) = (first, read::<inputs::Lever>(&sweep.dir, &format!("lever-{}.json", cv.id)))
            && s.is_reference_drive(contact_time_s)
            && l.slope.get().is_some()
            && out.lever.as_ref().is_none_or(|x| s.length_d > x.length_d)
        {
            out.lever = Some(lever_of(cv, s, l));
        }
        let Some(js) = read::<inputs::Coexistence>(&sweep.dir, &format!("coexistence-{}.json", cv.id)) else { continue };
        for r in &js.runs {
            let Some(task) = cv.tasks.iter().copied().find(|&t| r.path.ends_with(&sweep.manifest.tasks[t].output)) else { continue };
            let (Some(s), Some(st)) = (sig(c, task), start(sweep, c, task)) else { continue };
            // `analyze phases --json`, where collect kept it.
            let ph: Option<inputs::Phases> = read(&sweep.dir, &format!("phases-{task}.json"));
            out.runs.push(long_run(task, s, &st, liquid_binodal(eos, s.amplitude_d), r, ph.as_ref()));
            if let (true, Some(p), Some(err)) = (r.separated, r.p_star_pa.get(), r.p_star_err_pa.get())
                && close(s.amplitude_d, 2.1)
            {
                out.separated.push(Separated { p, err, sig: s });
            }
        }
    }
    out
}

/// P* and the fluctuations come from the protocol's longest cells (460 d
/// in standard and paper, 160 d in quick): shorter ones are the size series.
fn reference_length(runs: &[LongRun]) -> f64 {
    runs.iter().map(|r| r.length_d).fold(f64::NAN, f64::max)
}

/// (P*, error) of the separated longest cells at ε `e` and contact time `tc`.
fn p_star_at(sep: &[Separated], length_ref: f64, e: f64, tc: f64) -> Vec<(f64, f64)> {
    sep.iter()
        .filter(|x| close(x.sig.length_d, length_ref) && close(x.sig.restitution, e) && close(x.sig.contact_time_s, tc))
        .map(|x| (x.p, x.err))
        .collect()
}

/// P_EA on the first A 2.1 d curve at (ε, t_c).
fn eos_at(eos: &[EosCurve], e: f64, tc: f64) -> Option<&EosCurve> {
    eos.iter().find(|x| close(x.sig.amplitude_d, 2.1) && close(x.sig.contact_time_s, tc) && close(x.sig.restitution, e))
}

/// The (ε, t_c) rows at A = 2.1 d: every ε at the protocol's t_c, and ε ≠
/// 0.8 at any other (a stage that had to run stiffer), each beside ε = 0.8
/// at its own t_c, so that the softness does not pass for a restitution effect.
fn restitution_keys(eos: &[EosCurve], sep: &[Separated], contact_time_s: f64) -> Vec<(f64, f64)> {
    let mut keys: Vec<(f64, f64)> = eos.iter().filter(|e| close(e.sig.amplitude_d, 2.1)).map(|e| (e.sig.restitution, e.sig.contact_time_s)).collect();
    keys.extend(sep.iter().map(|x| (x.sig.restitution, x.sig.contact_time_s)));
    keys.retain(|&(e, tc)| close(tc, contact_time_s) || !close(e, 0.8));
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
    keys.dedup_by(|a, b| close(a.0, b.0) && close(a.1, b.1));
    keys
}

fn restitution_row(eos: &[EosCurve], sep: &[Separated], length_ref: f64, e: f64, tc: f64) -> RestitutionRow {
    let curve = eos_at(eos, e, tc);
    let m = curve.and_then(|x| x.maxwell.as_ref());
    let reference = eos_at(eos, 0.8, tc).and_then(|x| x.maxwell.as_ref());
    let ps = weighted(&p_star_at(sep, length_ref, e, tc));
    let (p, pe) = (m.and_then(|m| m.p_ea_pa.get()), m.and_then(|m| m.p_ea_err_pa.get()));
    let (r, re) = (reference.and_then(|m| m.p_ea_pa.get()), reference.and_then(|m| m.p_ea_err_pa.get()));
    // Against itself (ε = 0.8) the ratio is 1 by definition: none.
    let ratio = match (p, pe, r, re) {
        (Some(p), Some(pe), Some(r), Some(re)) if r > 0.0 && !close(e, 0.8) => Some((p / r, p / r * ((pe / p).powi(2) + (re / r).powi(2)).sqrt())),
        _ => None,
    };
    RestitutionRow {
        restitution: e,
        contact_time_s: tc,
        has_loop: curve.and_then(EosCurve::has_loop),
        eos_curve: curve.map(|x| x.id.clone()),
        p_ea_pa: p,
        p_ea_err_pa: pe,
        p_star_pa: ps.map(|x| x.0),
        p_star_err_pa: ps.map(|x| x.1),
        p_ea_eps_0p8_same_tc_pa: r,
        p_ea_eps_0p8_same_tc_err_pa: re,
        p_ea_over_eps_0p8: ratio.map(|x| x.0),
        p_ea_over_eps_0p8_err: ratio.map(|x| x.1),
    }
}

fn sizes(sweep: &Sweep, c: &Collected) -> Vec<SizeRow> {
    let mut rows = Vec::new();
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Sizes) {
        let Some(js) = read::<Vec<inputs::SizesEntry>>(&sweep.dir, &format!("sizes-{}.json", cv.id)) else { continue };
        rows.extend(js.into_iter().map(|p| SizeRow {
            length_d: num(p.l_d),
            phi_mean: num(p.point.phi),
            p_pa: num(p.point.p),
            p_err_pa: num(p.point.p_err),
            rel_to_largest: num(p.rel_to_largest),
            rel_to_largest_err: num(p.rel_to_largest_err),
            n_runs: num(p.x_contrast).map(|_| p.point.n_runs),
            n_separated: num(p.x_contrast).map(|_| p.n_separated),
            x_contrast: num(p.x_contrast),
        }));
    }
    rows
}

/// The correlation p-values and work slopes of the separated ε 0.8 long
/// cells of the reference length.
/// The correlation and work results of the separated ε 0.8 cells of the
/// reference length at the protocol's contact time `contact_time_s`.
fn fluctuations(sweep: &Sweep, runs: &[LongRun], length_ref: f64, contact_time_s: f64) -> (Vec<TaskPValue>, Vec<WorkSlope>) {
    let (mut corr, mut work) = (Vec::new(), Vec::new());
    for r in runs.iter().filter(|r| r.separated && close(r.restitution, 0.8) && close(r.length_d, length_ref) && close(r.contact_time_s, contact_time_s)) {
        let t = r.task;
        if let Some(j) = read::<inputs::Correlation>(&sweep.dir, &format!("corr-{t}.json"))
            && let Some(p) = num(j.p_value)
        {
            corr.push(TaskPValue {
                task: t,
                p_value: p,
                zero_lag_p_value: num(j.correlation_zero_lag_p_value),
                correlation_zero_lag: num(j.correlation_zero_lag),
                coherence_low: num(j.coherence_low),
                coherence_low_p_value: num(j.coherence_low_p_value),
            });
        }
        if let Some(w) = read::<inputs::Work>(&sweep.dir, &format!("work-{t}.json"))
            && let (Some(a), Some(b), Some(e)) = (num(w.work_slope_predicted), num(w.work_slope_measured), num(w.work_slope_err))
        {
            let (ratio, ratio_err, ratio_eos_err) = (num(w.work_ratio), num(w.work_ratio_err), num(w.work_ratio_eos_err));
            let eos_err_undetermined = ratio_eos_err.is_none() && num(w.work_slope_predicted_fit_err).is_some();
            work.push(WorkSlope { task: t, predicted: a, measured: b, err: e, blocks: Some(w.work_slope_blocks), ratio, ratio_err, ratio_eos_err, eos_err_undetermined });
        }
    }
    (corr, work)
}

fn particle_steps(sweep: &Sweep, c: &Collected) -> f64 {
    c.rows
        .iter()
        .filter(|r| r.state == State::Complete)
        .map(|r| {
            let t = &sweep.manifest.tasks[r.index];
            t.n_particles as f64 * t.steps as f64
        })
        .sum()
}

/// Adaptive sampling: σ(P_EA) before the refinement runs, as predicted, and as found.
fn refinement(sweep: &Sweep, c: &Collected) -> Vec<RefinementRow> {
    let Ok(Some(plan)) = crate::refine::RefinePlan::read(&sweep.dir) else { return Vec::new() };
    plan.curves
        .iter()
        .map(|r| {
            let cv = c.curves.iter().find(|cv| cv.id == r.curve);
            // "After" only once every run of the curve has ended.
            let finished = cv.is_some_and(|cv| cv.tasks.iter().all(|&t| ended(c, t)));
            let after: Option<Maxwell> = if finished { read(&sweep.dir, &format!("maxwell-{}.json", r.curve)) } else { None };
            RefinementRow {
                curve: r.curve.clone(),
                parameters: r.parameters.clone(),
                phi_added: r.suggest_phi.clone(),
                seeds: r.seeds.clone(),
                p_ea_pa_before: r.p_coex_pa_before,
                p_ea_err_pa_before: r.p_coex_err_pa_before,
                p_ea_err_pa_expected: r.expected_p_coex_err_pa_after,
                p_ea_pa_after: after.as_ref().and_then(|m| m.p_ea_pa.get()),
                p_ea_err_pa_after: after.as_ref().and_then(|m| m.p_ea_err_pa.get()),
                runs_complete: cv.map(|cv| cv.complete.len()),
                runs: cv.map(|cv| cv.tasks.len()),
                finished,
            }
        })
        .collect()
}

/// Builds the summary of a collected sweep. `contact_time_s` is the
/// protocol's reference contact time.
pub fn build(sweep: &Sweep, c: &Collected, contact_time_s: f64) -> Summary {
    let mut missing = Vec::new();
    let small = small_cells(sweep, c, &mut missing);
    let eos = &small.curves;
    let p_ea = eos.iter().find(|e| e.sig.is_reference_drive(contact_time_s)).and_then(|e| e.maxwell.as_ref()).and_then(p_ea);
    if p_ea.is_none() {
        missing.push("p_ea_pa: no equal-areas result for the A = 2.1 d, eps 0.8 small-cell curve".into());
    }
    let (contact_times, tc0) = tc_limit(eos, &mut missing);
    let long = long_cells(sweep, c, eos, contact_time_s);
    let length_ref = reference_length(&long.runs);
    let separated_ref = p_star_at(&long.separated, length_ref, 0.8, contact_time_s);
    let p_star = weighted(&separated_ref);
    if p_star.is_none() {
        missing.push(if length_ref.is_finite() {
            format!("p_star_pa: no separated {length_ref} d long cell at eps 0.8 has finished")
        } else {
            "p_star_pa: no long cell has finished".into()
        });
    }
    let restitution = restitution_keys(eos, &long.separated, contact_time_s)
        .into_iter()
        .map(|(e, tc)| restitution_row(eos, &long.separated, length_ref, e, tc))
        .collect();
    let (corr, work) = fluctuations(sweep, &long.runs, length_ref, contact_time_s);
    let correlation_p_value = (!corr.is_empty()).then(|| stats::fisher_combination(&corr.iter().map(|c| c.p_value).collect::<Vec<_>>()));
    if correlation_p_value.is_none() {
        missing.push("correlation_p_value: no correlate result from a separated long cell of the reference length".into());
    }
    let zero_lag: Vec<f64> = corr.iter().filter_map(|c| c.zero_lag_p_value).collect();
    let correlation_zero_lag_p_value = (!zero_lag.is_empty()).then(|| stats::fisher_combination(&zero_lag));
    let ratios: Vec<(f64, f64)> = work.iter().filter(|w| w.pooled()).filter_map(|w| Some((w.ratio?, w.ratio_err?))).collect();
    let work_ratio = weighted(&ratios);
    let work_ratio_eos_err = super::paper::correlated_share(&work);
    let forms = super::paper::tc_forms(eos);
    let best_work = work.iter().min_by(|a, b| (a.err / a.measured.abs()).total_cmp(&(b.err / b.measured.abs())));
    Summary {
        protocol: sweep.manifest.report.as_ref().map(|r| r.protocol.clone()),
        tasks: c.status.tasks,
        tasks_complete: c.status.complete,
        particle_steps: particle_steps(sweep, c),
        contact_time_s: Some(contact_time_s).filter(|t| t.is_finite()),
        p_ea_pa: p_ea.map(|p| p.0),
        p_ea_err_pa: p_ea.map(|p| p.1),
        contact_times,
        tc0,
        tc_forms: forms.forms,
        p_ea_event_pa: forms.event.map(|e| e.0),
        p_ea_event_err_pa: forms.event.map(|e| e.1),
        tc_form_selected: forms.selected,
        phase_diagram: phase_diagram(eos, contact_time_s),
        p_star_pa: p_star.map(|p| p.0),
        p_star_err_pa: p_star.map(|p| p.1),
        p_star_runs: separated_ref.len(),
        p_star_length_d: Some(length_ref).filter(|l| l.is_finite()),
        amplitudes: super::paper::amplitudes(eos, &long.runs, length_ref),
        lever: long.lever,
        levers: super::paper::levers(&long.runs, length_ref, contact_time_s),
        long_runs: long.runs,
        sizes: sizes(sweep, c),
        restitution,
        eps_map: super::paper::eps_map(eos),
        correlation_p_value,
        correlation_zero_lag_p_value,
        correlation_p_values: corr,
        work_slope_predicted: best_work.map(|w| w.predicted),
        work_slope_measured: best_work.map(|w| w.measured),
        work_slope_err: best_work.map(|w| w.err),
        work_slopes: work,
        work_ratio: work_ratio.map(|w| w.0),
        work_ratio_err: work_ratio.map(|w| w.1),
        work_ratio_eos_err,
        refinement: refinement(sweep, c),
        incomplete_curves: small.partial,
        unstable_runs: small.unstable,
        missing,
    }
}
