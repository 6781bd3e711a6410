//! The verdict rules of docs/claims.md for the rows judged per amplitude
//! (P* against P_EA, the binodals), over the ε map, and on one estimator
//! each for the fluctuations (zero-lag correlation, the work ratio, P_l − P_g).
//! Each returns (scope, found, verdict) or the verdict alone; the words are
//! those of docs/claims.md: "confirmed at", "refuted at" (only where the
//! claim's own conditions were met), "not reproduced at", "untested at".

use super::close;
use super::rows::{list, runs_scope, tc_text};
use super::types::{AmplitudeRow, BedGroup, BedSplit, EpsCell, LeverAmplitude, LongRun, PhasePoint, SizeRow, TaskPValue};
use granlog_analysis::analysis::breathing::BalanceBlocks;
use granlog_analysis::stats;

/// The paper's bound on |P*/P_EA − 1|: "by less than 3 %".
pub(super) const P_STAR_TOLERANCE: f64 = 0.03;

/// Distinct seeds at one amplitude from which a failed rule reads
/// "refuted": the paper's error bars are standard errors over seeds, so a
/// rule failed on fewer seeds has not met the claim's conditions.
pub(super) const SEEDS_FOR_REFUTED: usize = 3;

/// "1 run, 1 seed" / "3 runs, 2 seeds".
fn counted(runs: usize, seeds: usize) -> String {
    let s = |n: usize, w: &str| if n == 1 { format!("1 {w}") } else { format!("{n} {w}s") };
    format!("{}, {}", s(runs, "run"), s(seeds, "seed"))
}

fn distinct_seeds(runs: &[&LongRun]) -> usize {
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds.len()
}

/// The word for a failed rule at a scope with `seeds` seeds.
fn failed(seeds: usize) -> &'static str {
    if seeds >= SEEDS_FOR_REFUTED { "refuted" } else { "not reproduced" }
}

/// P*/P_EA − 1 at one amplitude and its error (P*'s and P_EA's in quadrature).
pub(super) fn deviation(a: &AmplitudeRow) -> Option<(f64, f64)> {
    let (p, pe, q, qe) = (a.p_star_pa?, a.p_star_err_pa?, a.p_ea_pa?, a.p_ea_err_pa?);
    Some((p / q - 1.0, ((pe / q).powi(2) + (p * qe / (q * q)).powi(2)).sqrt()))
}

/// One amplitude against the paper's bound: confirmed where the 2σ interval
/// of P*/P_EA − 1 lies inside ±3 %, failed where it lies outside, undecided
/// where it reaches the bound; the deviation "resolved" where it is > 2σ
/// from 0 (the paper's "slightly but systematically").
fn p_star_at(a: &AmplitudeRow, name_tc: bool) -> String {
    let tc = if name_tc { format!(", t_c {} s", tc_text(a.contact_time_s)) } else { String::new() };
    let at = format!("A {} d{tc} ({})", a.amplitude_d, counted(a.n_separated, a.n_seeds));
    let Some((d, e)) = deviation(a) else {
        return if a.p_ea_pa.is_none() { format!("untested at {at}: no equal areas") } else { format!("untested at {at}: no separated run") };
    };
    let dev = format!("{:+.2} ± {:.2} %", 100.0 * d, 100.0 * e);
    let resolved = if d.abs() > 2.0 * e { ", deviation resolved" } else { ", deviation within 2σ of 0" };
    if d.abs() + 2.0 * e < P_STAR_TOLERANCE {
        format!("confirmed at {at}: {dev}{resolved}")
    } else if d.abs() - 2.0 * e > P_STAR_TOLERANCE {
        format!("{} at {at}: {dev}, beyond 3 % by more than 2σ", failed(a.n_seeds))
    } else {
        format!("undecided at {at}: {dev}, its 2σ interval reaches 3 %")
    }
}

/// The P* row's verdict, one clause per amplitude that has long cells.
pub(super) fn p_star_verdict(rows: &[AmplitudeRow]) -> String {
    if rows.is_empty() {
        return "untested: no long cell has finished (see `missing`)".into();
    }
    // Each clause names its contact time where the rows have more than one.
    let name_tc = rows.iter().any(|r| !close(r.contact_time_s, rows[0].contact_time_s));
    rows.iter().map(|r| p_star_at(r, name_tc)).collect::<Vec<_>>().join("; ")
}

/// One amplitude's separated runs by their bed (`amplitudes[].by_bed`),
/// printed beside the row and not used by it; empty where no run has the
/// lag keys.
pub(super) fn bed_found(b: &BedSplit) -> String {
    let tasks = |t: &[usize]| t.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ");
    let group = |name: &str, g: &BedGroup| match (g.p_star_pa, g.p_star_err_pa) {
        (Some(p), Some(e)) => Some(format!("{name} P* {p:.3} ± {e:.3} Pa (tasks {})", tasks(&g.tasks))),
        _ => None,
    };
    let parts: Vec<String> = [group("steady", &b.steady), group("bouncing", &b.bouncing)].into_iter().flatten().collect();
    if parts.is_empty() {
        return String::new();
    }
    let unknown = if b.unknown_tasks.is_empty() { String::new() } else { format!(", bed unknown in tasks {}", tasks(&b.unknown_tasks)) };
    format!(" [by bed, lag 2 above lag 1 bouncing, not used by the rule: {}{unknown}]", parts.join(", "))
}

/// Per separated run: P* = ½(P_xx + P_yy) with its block error (blocks
/// longer than the breathing period where `phases` gave it) and region
/// systematic, and P_xx, the mechanically conserved component, beside it;
/// where the run has them, the whole-cell pressure's autocorrelation at
/// lags of one and two drive periods (lag 2 above lag 1: the bed bounces at
/// half the drive frequency), which the rule does not use.
pub(super) fn p_star_runs_found(runs: &[&LongRun]) -> String {
    let per: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let (p, e) = (r.p_star_pa?, r.p_star_err_breathing_pa.or(r.p_star_err_pa)?);
            let sys = r.p_star_sys_pa.map_or(String::new(), |s| format!(" (region ± {s:.3})"));
            let xx = match (r.p_xx_pa, r.p_xx_err_pa) {
                (Some(x), Some(xe)) => format!(", P_xx {x:.3} ± {xe:.3}"),
                _ => String::new(),
            };
            let lag = match (r.p_cell_autocorrelation_lag1, r.p_cell_autocorrelation_lag2) {
                (Some(a), Some(b)) => format!(", P's autocorrelation at 1 and 2 periods {a:+.2}, {b:+.2}"),
                _ => String::new(),
            };
            Some(format!("task {} (A {} d, φ̄ {:.3}, {}): P* {p:.3} ± {e:.3}{sys}{xx} Pa{lag}", r.task, r.amplitude_d, r.phi_mean.unwrap_or(f64::NAN), r.start.as_deref().unwrap_or("?")))
        })
        .collect();
    if per.is_empty() { String::new() } else { format!("; per run: {}", per.join("; ")) }
}

/// One phase of the binodal row.
#[derive(Clone, Copy)]
pub(super) struct Phase {
    pub name: &'static str,
    gas: bool,
    pub digits: usize,
}

pub(super) const GAS: Phase = Phase { name: "φ_g", gas: true, digits: 5 };
pub(super) const LIQUID: Phase = Phase { name: "φ_l", gas: false, digits: 3 };

impl Phase {
    /// The run's plateau (value, error ⊕ region systematic) where its phase
    /// reached a flat kinetic temperature; None otherwise. A run without
    /// the flag predates the thermal rule and is counted.
    pub(super) fn plateau(&self, r: &LongRun) -> Option<(f64, f64)> {
        let (v, e, sys, flat) = if self.gas {
            (r.phi_gas, r.phi_gas_err, r.phi_gas_sys, r.gas_thermal_plateau)
        } else {
            (r.phi_liquid, r.phi_liquid_err, r.phi_liquid_sys, r.liquid_thermal_plateau)
        };
        if !flat.unwrap_or(true) {
            return None;
        }
        Some((v?, e?.hypot(sys.unwrap_or(0.0))))
    }
    pub(super) fn ea(&self, p: &PhasePoint) -> Option<(f64, f64)> {
        if self.gas { Some((p.phi_gas?, p.phi_gas_err?)) } else { Some((p.phi_liquid?, p.phi_liquid_err?)) }
    }
}

/// The inverse-variance mean of plateaus, its error scaled by √(χ²/dof)
/// where the runs scatter more than their errors (never scaled down).
pub(super) fn pooled(xs: &[(f64, f64)]) -> Option<(f64, f64)> {
    let m = stats::inverse_variance_mean(xs)?;
    let scale = if m.chi2_per_dof.is_finite() { m.chi2_per_dof.max(1.0).sqrt() } else { 1.0 };
    Some((m.value, m.err * scale))
}

/// One phase at one amplitude: the pooled plateau of the runs with a flat
/// bulk against equal areas; (found, verdict).
fn binodal_at(p: Phase, a: f64, runs: &[&LongRun], ea: Option<&PhasePoint>) -> (String, String) {
    let used: Vec<&LongRun> = runs.iter().copied().filter(|r| p.plateau(r).is_some()).collect();
    let unused: Vec<String> = runs.iter().filter(|r| p.plateau(r).is_none()).map(|r| r.task.to_string()).collect();
    let skipped = if unused.is_empty() { String::new() } else { format!(", no flat bulk in task(s) {}", unused.join(", ")) };
    let dg = p.digits;
    let at = format!("A {a} d ({})", counted(used.len(), distinct_seeds(&used)));
    let pts: Vec<(f64, f64)> = used.iter().filter_map(|r| p.plateau(r)).collect();
    let (Some((v, e)), Some((b, be))) = (pooled(&pts), ea.and_then(|x| p.ea(x))) else {
        let why = if pts.is_empty() { "no run's phase reached a flat temperature" } else { "no equal-areas binodal" };
        return (format!("{} at A {a} d: —{skipped}", p.name), format!("{} untested at A {a} d: {why}", p.name));
    };
    let z = (v - b) / e.hypot(be);
    let found = format!("{} at A {a} d: {v:.dg$} ± {e:.dg$} ({}) against equal areas {b:.dg$} ± {be:.dg$}, {z:+.1} σ{skipped}", p.name, counted(used.len(), distinct_seeds(&used)));
    let verdict = if z.abs() <= 2.0 { "confirmed" } else { failed(distinct_seeds(&used)) };
    (found, format!("{} {verdict} at {at}", p.name))
}

/// The separated ε 0.8 long cells of the reference length, by amplitude.
fn by_amplitude<'a>(runs: &[&'a LongRun]) -> Vec<(f64, Vec<&'a LongRun>)> {
    let mut amps: Vec<f64> = runs.iter().map(|r| r.amplitude_d).collect();
    amps.sort_by(f64::total_cmp);
    amps.dedup_by(|a, b| close(*a, *b));
    amps.into_iter().map(|a| (a, runs.iter().copied().filter(|r| close(r.amplitude_d, a)).collect())).collect()
}

/// The binodal row: (scope, found, verdict), per amplitude and phase.
pub(super) fn binodal_row(phase_diagram: &[PhasePoint], runs: &[&LongRun]) -> (String, String, String) {
    if runs.is_empty() {
        return (runs_scope(runs), "no separated long cell yet".into(), "untested: no separated long cell".into());
    }
    let (mut found, mut verdict) = (Vec::new(), Vec::new());
    for (a, at) in by_amplitude(runs) {
        let ea = phase_diagram.iter().find(|p| close(p.amplitude_d, a));
        for p in [GAS, LIQUID] {
            let (f, v) = binodal_at(p, a, &at, ea);
            found.push(f);
            verdict.push(v);
        }
    }
    let head = "long-cell plateaus, each read where its phase's kinetic temperature is flat (collect/interface-*.png), pooled per amplitude by inverse variance (error ⊕ region systematic, scaled by √(χ²/dof) where > 1)";
    (runs_scope(runs), format!("{head}: {}", found.join("; ")), verdict.join("; "))
}

/// Least runs on the lever line for its χ² to have 2 degrees of freedom.
const LEVER_MIN_RUNS_CHI2: usize = 4;
/// Least distinct mean densities for a line through f_l(φ̄) to be tested.
const LEVER_MIN_DENSITIES: usize = 3;

/// "A 2.1 d: 4 runs at 3 mean densities: χ²/dof 0.8, φ_g(f_l = 0) … ± …
/// (dividing surface ± …), φ_l(f_l = 1) …", or the counts where no line
/// was fitted.
pub(super) fn lever_found(l: &LeverAmplitude) -> String {
    let n = format!("A {} d: {} run(s) at {} mean densit{}", l.amplitude_d, l.n_runs, l.n_densities, if l.n_densities == 1 { "y" } else { "ies" });
    let (Some(g), Some(q)) = (l.phi_gas, l.phi_liquid) else { return n };
    let sys = |x: Option<f64>| x.map_or(String::new(), |x| format!(" (dividing surface ± {x:.5})"));
    format!(
        "{n}: χ²/dof {}, φ_g(f_l = 0) {g:.5} ± {:.5}{}, φ_l(f_l = 1) {q:.3} ± {:.3}{}",
        l.chi2_per_dof.map_or("—".into(), |c| format!("{c:.2}")),
        l.phi_gas_err.unwrap_or(f64::NAN),
        sys(l.phi_gas_dividing_sys),
        l.phi_liquid_err.unwrap_or(f64::NAN),
        sys(l.phi_liquid_dividing_sys)
    )
}

/// The lever row's clause at one amplitude (docs/claims.md): tested from 3
/// mean densities and 4 runs (χ² with 2 dof); linear where χ²/dof ≤ 2; the
/// end points (error ⊕ dividing-surface systematic) within 2σ of that
/// amplitude's equal-areas binodals. A failure is "refuted" only from 3 seeds.
pub(super) fn lever_verdict_at(l: &LeverAmplitude, ea: Option<&PhasePoint>) -> String {
    let a = l.amplitude_d;
    if l.n_densities < LEVER_MIN_DENSITIES {
        return format!("untested at A {a} d: separated cells at {} mean densit{}, a line needs {LEVER_MIN_DENSITIES}", l.n_densities, if l.n_densities == 1 { "y" } else { "ies" });
    }
    if l.n_runs < LEVER_MIN_RUNS_CHI2 {
        return format!("untested at A {a} d: {} runs leave χ² {} degree(s) of freedom, the rule needs 2", l.n_runs, l.n_runs.saturating_sub(2));
    }
    let Some(chi) = l.chi2_per_dof else {
        return format!("untested at A {a} d: the f_l have no errors to weight the fit");
    };
    let z = |v: Option<f64>, e: Option<f64>, sys: Option<f64>, b: Option<f64>, be: Option<f64>| Some((v? - b?) / e?.hypot(sys.unwrap_or(0.0)).hypot(be?));
    let zg = ea.and_then(|p| z(l.phi_gas, l.phi_gas_err, l.phi_gas_dividing_sys, p.phi_gas, p.phi_gas_err));
    let zl = ea.and_then(|p| z(l.phi_liquid, l.phi_liquid_err, l.phi_liquid_dividing_sys, p.phi_liquid, p.phi_liquid_err));
    let at = format!("A {a} d ({})", counted(l.n_runs, l.n_seeds));
    let ends = match (zg, zl) {
        (Some(g), Some(q)) => format!("end points against equal areas φ_g {g:+.1} σ, φ_l {q:+.1} σ"),
        _ => "no equal-areas binodals to compare the end points with".into(),
    };
    let agree = [zg, zl].iter().all(|v| v.is_some_and(|v| v.abs() <= 2.0));
    match (chi <= 2.0, agree) {
        (true, true) => format!("confirmed at {at}: linear (χ²/dof {chi:.2} ≤ 2), {ends}"),
        (true, false) => format!("{} at {at}: linear (χ²/dof {chi:.2} ≤ 2), but {ends}", failed(l.n_seeds)),
        _ => format!("{} at {at}: not linear (χ²/dof {chi:.2} > 2); {ends}", failed(l.n_seeds)),
    }
}

/// Per separated run, f_l against the lever rule on its own plateaus, the
/// difference split into the liquid's and the gas's terms, and the
/// dividing-surface systematic (tanh midpoint against equimolar surface);
/// empty where the runs' JSON predates these fields.
pub(super) fn lever_terms(runs: &[&LongRun]) -> String {
    let per: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let (f, lever, l, g, sys) = (r.liquid_fraction?, r.liquid_fraction_lever?, r.liquid_fraction_shortfall_liquid?, r.liquid_fraction_shortfall_gas?, r.liquid_fraction_dividing_sys?);
            Some(format!(
                "task {} (A {} d, φ̄ {:.3}): f_l {f:.4} − lever {lever:.4} = {:+.4}, liquid term {l:+.4}, gas term {g:+.4}; dividing surface ± {sys:.4}",
                r.task,
                r.amplitude_d,
                r.phi_mean.unwrap_or(f64::NAN),
                f - lever
            ))
        })
        .collect();
    if per.is_empty() { String::new() } else { format!("; f_l against the lever rule on each run's plateaus: {}", per.join("; ")) }
}

/// ", homogeneous (contrast 1.07, 2 runs)" / ", separated in 1 of 2 runs
/// (contrast 12.3)": the periodic size cell's classification by its
/// x-profile contrast (`analyze sizes`), empty where it was not measured.
pub(super) fn size_class(r: &SizeRow) -> String {
    let (Some(n), Some(k), Some(c)) = (r.n_runs, r.n_separated, r.x_contrast) else { return String::new() };
    let runs = if n == 1 { "1 run".to_string() } else { format!("{n} runs") };
    if k == 0 { format!(" (homogeneous: x-contrast ≤ {c:.2}, {runs})") } else { format!(" (separated in {k} of {runs}: x-contrast up to {c:.2})") }
}

/// The small cell's size independence: at each φ̄ run at both 20 d and
/// 40 d, P(40 d)/P(20 d) − 1 with its error; unchanged where within 2σ of 0.
/// (scope, found, verdict), None without such a pair.
pub(super) fn small_size_row(sizes: &[SizeRow]) -> Option<(String, String, String)> {
    let pairs: Vec<(f64, f64, f64)> = super::sizes_by_phi(sizes)
        .into_iter()
        .filter_map(|(phi, at)| {
            let (a, b) = (at.iter().find(|p| close(p.0, 20.0))?, at.iter().find(|p| close(p.0, 40.0))?);
            let d = b.1 / a.1 - 1.0;
            Some((phi, d, (b.1 / a.1) * ((a.2 / a.1).powi(2) + (b.2 / b.1).powi(2)).sqrt()))
        })
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let same = pairs.iter().filter(|(_, d, e)| d.abs() <= 2.0 * e).count();
    let largest = pairs.iter().map(|(_, d, _)| d.abs()).fold(0.0, f64::max);
    let found = pairs.iter().map(|(phi, d, e)| format!("φ̄ {phi:.3}: {:+.2} ± {:.2} %", 100.0 * d, 100.0 * e)).collect::<Vec<_>>().join("; ");
    let scope = format!("small cells 20 d and 40 d long; φ̄ {}", pairs.iter().map(|p| format!("{:.3}", p.0)).collect::<Vec<_>>().join(", "));
    let verdict = if same == pairs.len() {
        format!("confirmed at all {same} densities (within 2σ; the largest difference {:.2} %)", 100.0 * largest)
    } else {
        format!("P changes with length at {} of {} densities (> 2σ; largest {:.2} %)", pairs.len() - same, pairs.len(), 100.0 * largest)
    };
    Some((scope, found, verdict))
}

/// Distinct values as "a, b" ([`list`] with `{}`).
fn listed(xs: Vec<f64>) -> String {
    list(xs, |x| format!("{x}"))
}

/// The ε map's scope: its amplitudes, ε values and contact times.
pub(super) fn eps_map_scope(cells: &[EpsCell]) -> String {
    format!(
        "small cells; A {} d; ε {} (wall ε as configured); t_c {} s",
        listed(cells.iter().map(|c| c.amplitude_d).collect()),
        listed(cells.iter().map(|c| c.restitution).collect()),
        list(cells.iter().map(|c| c.contact_time_s).collect(), tc_text)
    )
}

/// The cells the ε row reads: at ε 0.8 only the protocol's reference
/// contact time (the others are the contact-time rows'), every cell elsewhere.
pub(super) fn eps_map_cells(cells: &[EpsCell], reference_tc: Option<f64>) -> Vec<EpsCell> {
    let keep = |c: &EpsCell| !close(c.restitution, 0.8) || reference_tc.is_none_or(|t| close(c.contact_time_s, t));
    cells.iter().filter(|c| keep(c)).cloned().collect()
}

/// "A 2.1 d", with the contact time where the cells have more than one.
fn cell_label(c: &EpsCell, cells: &[EpsCell]) -> String {
    if cells.iter().all(|x| close(x.contact_time_s, c.contact_time_s)) {
        format!("A {} d", c.amplitude_d)
    } else {
        format!("A {} d at t_c {} s", c.amplitude_d, tc_text(c.contact_time_s))
    }
}

/// The map by ε: loop or not at each mapped A, P_EA where there is a loop.
pub(super) fn eps_map_found(cells: &[EpsCell]) -> String {
    let mut eps: Vec<f64> = cells.iter().map(|c| c.restitution).collect();
    eps.sort_by(f64::total_cmp);
    eps.dedup_by(|a, b| close(*a, *b));
    eps.iter()
        .map(|&e| {
            let at: Vec<String> = cells
                .iter()
                .filter(|c| close(c.restitution, e))
                .map(|c| {
                    let at = cell_label(c, cells);
                    match (c.has_loop, c.p_ea_pa, c.p_ea_err_pa) {
                        (Some(true), Some(p), Some(pe)) => format!("{at} loop, P_EA {p:.2} ± {pe:.2} Pa"),
                        (Some(true), _, _) => match &c.no_equal_areas {
                            Some(why) => format!("{at} loop, {why}"),
                            None => format!("{at} loop"),
                        },
                        (Some(false), _, _) => format!("{at} no loop"),
                        (None, _, _) => format!("{at} incomplete"),
                    }
                })
                .collect();
            format!("ε {e}: {}", at.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The ε row's verdict from the map (ε ≠ 0.8): where P(v) has no loop the
/// claim is "not reproduced" there (the paper names no drive for its ε
/// range, so "refuted" is not used); where it has one, the claim needs a
/// long cell's P* (`restitution[]`), "untested" without; incomplete curves
/// are "untested".
pub(super) fn eps_map_verdict(cells: &[EpsCell], p_star_tested: &str) -> String {
    let others: Vec<&EpsCell> = cells.iter().filter(|c| !close(c.restitution, 0.8)).collect();
    if others.is_empty() {
        return "untested: no small-cell curve at ε ≠ 0.8".into();
    }
    let group = |want: Option<bool>| -> String {
        let mut eps: Vec<f64> = others.iter().filter(|c| c.has_loop == want).map(|c| c.restitution).collect();
        eps.sort_by(f64::total_cmp);
        eps.dedup_by(|a, b| close(*a, *b));
        eps.iter()
            .map(|&e| {
                let at: Vec<&&EpsCell> = others.iter().filter(|c| c.has_loop == want && close(c.restitution, e)).collect();
                if at.iter().all(|c| close(c.contact_time_s, at[0].contact_time_s)) && cells.iter().all(|c| close(c.contact_time_s, at[0].contact_time_s)) {
                    format!("ε {e} (A {} d)", listed(at.iter().map(|c| c.amplitude_d).collect()))
                } else {
                    format!("ε {e} ({})", at.iter().map(|c| cell_label(c, cells)).collect::<Vec<_>>().join(", "))
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut parts = Vec::new();
    let (no_loop, with_loop, open) = (group(Some(false)), group(Some(true)), group(None));
    if !no_loop.is_empty() {
        parts.push(format!("not reproduced at {no_loop}: P(v) monotonic, no phase separation there"));
    }
    if !with_loop.is_empty() {
        parts.push(format!("loop at {with_loop}; {p_star_tested}"));
    }
    if !open.is_empty() {
        parts.push(format!("untested at {open}: curves incomplete"));
    }
    parts.join("; ")
}

/// The long cells at ε ≠ 0.8, by (ε, A, t_c): the separated ones' mean P*
/// against the ε map's P_EA at the same (ε, A, t_c), within 2σ confirmed;
/// cells that did not separate are named (no coexistence to compare).
pub(super) fn eps_p_star(runs: &[LongRun], map: &[EpsCell]) -> String {
    let off: Vec<&LongRun> = runs.iter().filter(|r| !close(r.restitution, 0.8)).collect();
    let mut keys: Vec<(f64, f64, f64)> = off.iter().map(|r| (r.restitution, r.amplitude_d, r.contact_time_s)).collect();
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
    keys.dedup_by(|a, b| close(a.0, b.0) && close(a.1, b.1) && close(a.2, b.2));
    let parts: Vec<String> = keys
        .iter()
        .map(|&(e, a, tc)| {
            let at: Vec<&LongRun> = off.iter().copied().filter(|r| close(r.restitution, e) && close(r.amplitude_d, a) && close(r.contact_time_s, tc)).collect();
            let sep: Vec<&LongRun> = at.iter().copied().filter(|r| r.separated).collect();
            let scope = format!("ε {e}, A {a} d, t_c {} s", tc_text(tc));
            let ea = map.iter().find(|c| close(c.restitution, e) && close(c.amplitude_d, a) && close(c.contact_time_s, tc)).and_then(|c| Some((c.p_ea_pa?, c.p_ea_err_pa?)));
            if sep.is_empty() {
                let tasks = at.iter().map(|r| r.task.to_string()).collect::<Vec<_>>().join(", ");
                return format!("no long cell separated at {scope} (task(s) {tasks})");
            }
            match (super::paper::p_star_over_runs(&sep), ea) {
                (Some((p, pe)), Some((q, qe))) => {
                    let z = (p - q) / pe.hypot(qe);
                    let word = if z.abs() <= 2.0 { "confirmed" } else { failed(distinct_seeds(&sep)) };
                    format!("{word} at {scope} ({}): P* {p:.3} ± {pe:.3} against P_EA {q:.3} ± {qe:.3} Pa, {z:+.1} σ", counted(sep.len(), distinct_seeds(&sep)))
                }
                _ => format!("P* untested at {scope}: no equal areas on the map there"),
            }
        })
        .collect();
    if parts.is_empty() { "P* untested there (no long cell at ε ≠ 0.8)".into() } else { parts.join("; ") }
}

/// Per run: the zero-lag correlation of block means with its one-sided p,
/// and the low-frequency coherence with its p (beside the verdict, not in it).
pub(super) fn correlation_runs_found(runs: &[TaskPValue]) -> String {
    let per: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let (c, p) = (r.correlation_zero_lag?, r.zero_lag_p_value?);
            let coh = match (r.coherence_low, r.coherence_low_p_value) {
                (Some(h), Some(hp)) => format!(", low-frequency coherence {h:.2} (p {hp:.3})"),
                _ => String::new(),
            };
            Some(format!("task {}: C(0) {c:+.2} (one-sided p {p:.3}){coh}", r.task))
        })
        .collect();
    if per.is_empty() { String::new() } else { format!("; per run: {}", per.join("; ")) }
}

/// One-sided zero-lag test of the predicted sign, Fisher-combined over runs.
pub(super) fn correlation_verdict(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.05 => format!("confirmed: the predicted negative sign at zero lag, combined p = {p:.1e} < 0.05"),
        Some(p) => format!("not shown: combined zero-lag p = {p:.3} ≥ 0.05"),
        None => "untested: no zero-lag test in the runs' JSON".into(),
    }
}

/// The work ratio's 95 % interval against 1, over runs from `seeds`
/// distinct seeds ("refuted" from [`SEEDS_FOR_REFUTED`], else "not
/// reproduced"). The interval's error is the measured slopes' `err` ⊕ the
/// predictions' EOS error `eos_err` where the runs' JSON has it.
pub(super) fn work_verdict(ratio: Option<f64>, err: Option<f64>, eos_err: Option<f64>, runs: usize, seeds: usize) -> String {
    let (Some(r), Some(e)) = (ratio, err) else { return "untested: no errors-in-variables slope".into() };
    let total = eos_err.map_or(e, |s| e.hypot(s));
    let (lo, hi) = (r - 1.96 * total, r + 1.96 * total);
    let of = match eos_err {
        Some(s) => format!("measured/predicted {r:.2} ± {e:.2} (measured) ± {s:.2} (EOS), 95 % interval [{lo:.2}, {hi:.2}]"),
        None => format!("measured/predicted {r:.2} ± {e:.2}, 95 % interval [{lo:.2}, {hi:.2}]"),
    };
    // Without its EOS error the interval covers the measured slope only.
    let caveat = if eos_err.is_some() { "" } else { " (the prediction's EOS error is not in the interval)" };
    if (lo..=hi).contains(&1.0) {
        format!("confirmed ({}): {of} contains 1", counted(runs, seeds))
    } else {
        format!("{} ({}): {of} excludes 1{caveat}", failed(seeds), counted(runs, seeds))
    }
}

/// The distinct seeds among `runs`.
pub(super) fn seeds_of(runs: &[&LongRun]) -> usize {
    distinct_seeds(runs)
}

/// Why a run's P_l − P_g has no error (`stats::block_error_beyond` with the
/// breathing period as the shortest block).
const NO_BALANCE_ERROR: &str = "fewer than four blocks as long as the breathing period and 2τ";

/// P_l − P_g on 60-period blocks, within 2σ of 0 counted over the runs
/// that have an error; "refuted" from
/// [`SEEDS_FOR_REFUTED`] seeds, else "not reproduced"; the size against P*.
pub(super) fn balance_verdict(runs: &[&LongRun]) -> String {
    // A run without an error is untested: its coexistence spans fewer than
    // four blocks as long as its breathing period and 2τ.
    let tested: Vec<&LongRun> = runs.iter().copied().filter(|r| r.p_liquid_minus_gas_err_pa.is_some_and(f64::is_finite)).collect();
    let ok = tested.iter().filter(|r| matches!((r.p_liquid_minus_gas_pa, r.p_liquid_minus_gas_err_pa), (Some(d), Some(e)) if d.abs() <= 2.0 * e)).count();
    let largest = tested.iter().filter_map(|r| Some((r.p_liquid_minus_gas_pa? / r.p_star_pa?).abs())).fold(f64::NAN, f64::max);
    let size = if largest.is_finite() { format!("; the difference is at most {:.2} % of P* in every tested run", 100.0 * largest) } else { String::new() };
    let untested = match runs.len() - tested.len() {
        0 => String::new(),
        k => format!("; untested in {k} (no error: {NO_BALANCE_ERROR})"),
    };
    let seeds = distinct_seeds(&tested);
    if tested.is_empty() {
        format!("untested: no run has an error ({NO_BALANCE_ERROR})")
    } else if ok == tested.len() {
        format!("confirmed at 60-period blocks in all {ok} tested runs (within 2σ of 0){untested}{size}")
    } else {
        let n = tested.len();
        format!("{} in {} of {n} tested runs ({}; > 2σ from 0 at 60-period blocks){untested}{size}", failed(seeds), n - ok, counted(n, seeds))
    }
}

/// P_l − P_g per run: the verdict on 60-period blocks (within 2σ of 0),
/// with its size against P* and the block series at the drive period, 20
/// and 60 periods: their RMS (which falls with the block length as noise
/// does where the phases share one pressure at each time) and the blocks'
/// correlation of P_l with P_g.
pub(super) fn balance_found(r: &LongRun) -> String {
    let d = r.p_liquid_minus_gas_pa.unwrap_or(f64::NAN);
    let value = match r.p_liquid_minus_gas_err_pa.filter(|e| e.is_finite()) {
        Some(e) => format!("{d:.3} ± {e:.3} Pa"),
        None => format!("{d:.3} Pa (no error: {NO_BALANCE_ERROR}{})", r.breathing_period_s.map_or(String::new(), |t| format!(", {t:.2} s"))),
    };
    let rel = r.p_star_pa.map_or(String::new(), |p| format!(" ({:+.2} % of P*)", 100.0 * d / p));
    let blocks = r.p_liquid_minus_gas_blocks.iter().map(balance_blocks_found).collect::<Vec<_>>().join(", ");
    let blocks = if blocks.is_empty() { String::new() } else { format!("; {blocks}") };
    format!("task {} (A {} d, φ̄ {:.3}): {value}{rel}{blocks}", r.task, r.amplitude_d, r.phi_mean.unwrap_or(f64::NAN))
}

/// One block length of the balance: the RMS of its block differences and
/// the blocks' correlation, which needs three blocks.
fn balance_blocks_found(b: &BalanceBlocks) -> String {
    if !b.rms_pa.is_finite() {
        return format!("{}-period: no block", b.periods);
    }
    let corr = if b.corr_liquid_gas.is_finite() { format!("{:+.2}", b.corr_liquid_gas) } else { "— (fewer than 3 blocks)".to_string() };
    format!("{}-period RMS {:.3} Pa, corr(P_l, P_g) {corr}", b.periods, b.rms_pa)
}

#[cfg(test)]
#[path = "verdicts_tests.rs"]
mod tests;
