//! `DIR/summary.json` of `granlog reproduce`: the protocol's headline
//! numbers, read from the analyzers' JSON in DIR/collect and from the
//! manifest (never typed in), and the claims table of REPRODUCTION.md
//! rendered from it. Pressures in Pa, densities as volume fractions, `_err`
//! one standard error; a value the runs cannot give yet is null, with the
//! reason in `missing`.

use super::{Sweep, SweepConfigs};
use super::collect::{Collected, Curve};
use super::manifest::Role;
use granlog_analysis::stats;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// The parameters of a curve that the series are made along.
#[derive(Debug, Clone, Copy)]
struct Sig {
    amplitude_d: f64,
    restitution: f64,
    contact_time_s: f64,
    length_d: f64,
    width_d: f64,
}

fn sig(sweep: &Sweep, task: usize) -> Option<Sig> {
    let raw = sweep.task_config(&sweep.manifest.tasks[task]).ok()?;
    Some(Sig {
        amplitude_d: raw.drive.amplitude_d,
        restitution: raw.contact.restitution,
        contact_time_s: raw.contact.contact_time_s?,
        length_d: raw.cell.size_d[0],
        width_d: raw.cell.size_d[1],
    })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30)
}

impl Sig {
    /// The reference drive: ε 0.8 and A 2.1 d (the paper's), at the
    /// protocol's contact time `contact_time_s`. P_EA, P* and the lever
    /// rule's binodals of the summary are read there.
    fn is_reference_drive(&self, contact_time_s: f64) -> bool {
        close(self.restitution, 0.8) && close(self.amplitude_d, 2.1) && close(self.contact_time_s, contact_time_s)
    }
}

fn read(dir: &Path, name: &str) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("collect").join(name)).ok()?).ok()
}

/// The analyzers' JSON keys as they were before docs/glossary.md named
/// every quantity once (new key, old key): a sweep directory collected by
/// an older granlog is still read.
const LEGACY_KEYS: [(&str, &str); 8] = [
    ("p_ea_pa", "p_ea_pa"),
    ("p_ea_err_pa", "p_ea_err_pa"),
    ("p_ea_stat_err_pa", "p_coex_stat_err"),
    ("p_ea_model_err_pa", "p_coex_model_err"),
    ("linear_p_ea_err_pa", "linear_p_coex_err"),
    ("expected_p_ea_err_pa", "expected_p_coex_err"),
    ("p_star_pa", "p_star"),
    ("p_star_err_pa", "p_star_err"),
];

/// A number of a JSON object (None when absent or not a number), under its
/// glossary key or the key older versions wrote.
pub(crate) fn f(v: &Value, k: &str) -> Option<f64> {
    let old = || LEGACY_KEYS.iter().find(|(new, _)| *new == k).and_then(|(_, old)| v.get(*old));
    v.get(k).or_else(old)?.as_f64()
}

/// One size-series point: (cell length [d], P [Pa], P error [Pa]).
pub(super) type SizePoint = (f64, f64, f64);

/// The size series grouped by mean density (to 3 decimals, the runs' φ̄
/// differ in the last digits), each group sorted by cell length.
pub(super) fn sizes_by_phi(sizes: &[Value]) -> Vec<(f64, Vec<SizePoint>)> {
    let mut groups: Vec<(f64, Vec<SizePoint>)> = Vec::new();
    for r in sizes {
        let (Some(phi), Some(l), Some(p)) = (f(r, "phi_mean"), f(r, "length_d"), f(r, "p_pa")) else { continue };
        let phi = (phi * 1000.0).round() / 1000.0;
        let point = (l, p, f(r, "p_err_pa").unwrap_or(0.0));
        match groups.iter_mut().find(|g| g.0 == phi) {
            Some(g) => g.1.push(point),
            None => groups.push((phi, vec![point])),
        }
    }
    groups.sort_by(|a, b| a.0.total_cmp(&b.0));
    for g in &mut groups {
        g.1.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    groups
}

/// Inverse-variance mean of (value, error) pairs: (mean, error).
fn weighted(xs: &[(f64, f64)]) -> Option<(f64, f64)> {
    stats::inverse_variance_mean(xs).map(|m| (m.value, m.err))
}

/// Weighted straight line y = a + b x through (x, y, σ) points: (a, σ_a,
/// b, σ_b, χ²/dof), errors scaled by χ²/dof when it exceeds 1 (the shared
/// fit of `granlog_analysis::stats`).
fn line(pts: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64, f64)> {
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let s: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let w = stats::weighted_line_fit(&x, &y, &s)?;
    Some((w.fit.intercept, w.fit.intercept_err, w.fit.slope, w.fit.slope_err, w.chi2_per_dof))
}

fn num(x: Option<f64>) -> Value {
    x.filter(|v| v.is_finite()).map_or(Value::Null, Value::from)
}

/// (P*, error, cell length) of one separated long-cell run.
type PStarRun = (f64, f64, f64);

/// Builds summary.json for a collected sweep. `contact_time_s` is the
/// protocol's reference contact time.
pub fn build(sweep: &Sweep, c: &Collected, contact_time_s: f64) -> Value {
    let dir = &sweep.dir;
    let mut missing: Vec<String> = Vec::new();
    let first = |cv: &Curve| cv.tasks.first().and_then(|&t| sig(sweep, t));
    // ε 0.8 at the protocol's contact time, at any amplitude (the phase diagram).
    let is_ref = |s: &Sig| close(s.restitution, 0.8) && close(s.contact_time_s, contact_time_s);
    // Small-cell curves with their equal-areas results.
    // A curve whose runs have not all finished gives no equal-areas result
    // here: a loop from part of its densities is not the curve's.
    let ended = |t: usize| matches!(c.rows[t].state, super::check::State::Complete | super::check::State::Unstable);
    let is_refinement = |t: usize| sweep.manifest.group(&sweep.manifest.tasks[t].group).is_some_and(|g| g.refines.is_some());
    let mut eos: Vec<(Sig, Option<Value>, String)> = Vec::new();
    let mut partial_curves: Vec<Value> = Vec::new();
    let mut unstable_runs: Vec<Value> = Vec::new();
    // Whole curves whose smoothed P(v) is monotonic (`maxwell` found no loop).
    let mut monotonic: Vec<(Sig, String)> = Vec::new();
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Eos) {
        if let Some(s) = first(cv) {
            // Unstable runs are final (rerunning gives the same), so they do not hold a curve back.
            // Refinement runs only add points to a finished grid, so the grid
            // alone decides whether the curve is whole.
            let grid: Vec<usize> = cv.tasks.iter().copied().filter(|&t| !is_refinement(t)).collect();
            let done = grid.iter().filter(|&&t| ended(t)).count();
            let whole = done == grid.len();
            if !whole {
                partial_curves.push(json!({"curve": cv.id, "parameters": cv.parameters, "runs_complete": cv.complete.len(), "runs": cv.tasks.len()}));
                missing.push(format!("curve {} {}: {} of {} runs complete, no equal areas yet", cv.id, serde_json::to_string(&cv.parameters).unwrap_or_default(), cv.complete.len(), cv.tasks.len()));
            }
            let unstable = cv.tasks.iter().filter(|&&t| c.rows[t].state == super::check::State::Unstable).count();
            let mx = if whole { read(dir, &format!("maxwell-{}.json", cv.id)) } else { None };
            if unstable > 0 {
                unstable_runs.push(json!({"curve": cv.id, "parameters": cv.parameters, "unstable": unstable, "runs": cv.tasks.len()}));
                if whole && mx.is_none() {
                    missing.push(format!(
                        "curve {} {}: no equal areas: {unstable} of {} runs stopped as numerically unstable (overlap past integration.abort_overlap_d), too few densities left",
                        cv.id,
                        serde_json::to_string(&cv.parameters).unwrap_or_default(),
                        cv.tasks.len()
                    ));
                }
            }
            // A whole curve whose P(v) has no loop is a result, not a gap.
            let no_loop = whole
                && mx.is_none()
                && c.steps.iter().any(|st| st.id == format!("maxwell:{}", cv.id) && st.message.as_deref().is_some_and(|m| m.contains("no van der Waals loop")));
            if no_loop {
                monotonic.push((s, cv.id.clone()));
            }
            eos.push((s, mx, cv.id.clone()));
        }
    }
    let main = eos.iter().find(|(s, _, _)| s.is_reference_drive(contact_time_s));
    let p_ea = main.and_then(|m| m.1.as_ref()).and_then(|m| Some((f(m, "p_ea_pa")?, f(m, "p_ea_err_pa")?)));
    if p_ea.is_none() {
        missing.push("p_ea_pa: no equal-areas result for the A = 2.1 d, eps 0.8 small-cell curve".into());
    }
    // t_c -> 0: P_EA (and binodals) linear in t_c.
    let tc_pts = |key: &str| -> Vec<(f64, f64, f64)> {
        eos.iter()
            .filter(|(s, _, _)| close(s.amplitude_d, 2.1) && close(s.restitution, 0.8))
            .filter_map(|(s, m, _)| {
                let m = m.as_ref()?;
                Some((s.contact_time_s, f(m, key)?, f(m, &format!("{key}_err"))?))
            })
            .collect()
    };
    let tc_series: Vec<Value> = tc_pts("p_ea_pa").iter().map(|p| json!({"contact_time_s": p.0, "p_ea_pa": p.1, "p_ea_err_pa": p.2})).collect();
    let tc0 = |key: &str| line(&tc_pts(key)).filter(|_| tc_pts(key).len() >= 3);
    let p_tc0 = tc0("p_ea_pa");
    if p_tc0.is_none() {
        missing.push(format!("p_ea_tc0_pa: equal areas at {} of the 3 contact times", tc_series.len()));
    }
    // Phase diagram against amplitude.
    let mut phase_diagram: Vec<Value> = Vec::new();
    for (s, m, _) in eos.iter().filter(|(s, _, _)| is_ref(s)) {
        let Some(m) = m else { continue };
        let inv = |k: &str| f(m, k).map(|v| 1.0 / v);
        let inv_err = |k: &str| Some(f(m, &format!("{k}_err"))? / f(m, k)?.powi(2));
        phase_diagram.push(json!({
            "amplitude_d": s.amplitude_d,
            "phi_gas": num(f(m, "phi_gas")), "phi_gas_err": num(f(m, "phi_gas_err")),
            "phi_liquid": num(f(m, "phi_liquid")), "phi_liquid_err": num(f(m, "phi_liquid_err")),
            "phi_spinodal_gas": num(inv("v_spinodal_gas")), "phi_spinodal_gas_err": num(inv_err("v_spinodal_gas")),
            "phi_spinodal_liquid": num(inv("v_spinodal_liquid")), "phi_spinodal_liquid_err": num(inv_err("v_spinodal_liquid")),
            "p_ea_pa": num(f(m, "p_ea_pa")), "p_ea_err_pa": num(f(m, "p_ea_err_pa")),
        }));
    }
    phase_diagram.sort_by(|a, b| a["amplitude_d"].as_f64().partial_cmp(&b["amplitude_d"].as_f64()).unwrap_or(std::cmp::Ordering::Equal));
    // Long cells, every run with its classification.
    let mut long_runs: Vec<Value> = Vec::new();
    // (P*, error, cell length) of separated runs at the reference drive.
    let mut separated_ref: Vec<PStarRun> = Vec::new();
    // Separated runs by (ε, t_c) at A = 2.1 d.
    let mut by_eps: Vec<((f64, f64), Vec<PStarRun>)> = Vec::new();
    // The lever rule over the reference drive's longest cells: (length, fit).
    let mut lever_ref: Option<(f64, Value)> = None;
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Coexistence) {
        if let (Some(s), Some(l)) = (cv.tasks.first().and_then(|&t| sig(sweep, t)), read(dir, &format!("lever-{}.json", cv.id)))
            && s.is_reference_drive(contact_time_s)
            && l["slope"].is_number()
            && lever_ref.as_ref().is_none_or(|(len, _)| s.length_d > *len)
        {
            let k = |key: &str| l[key].clone();
            lever_ref = Some((
                s.length_d,
                json!({
                    "curve": cv.id, "length_d": s.length_d, "n_runs": k("n_runs"),
                    "phi_gas": k("phi_gas"), "phi_gas_err": k("phi_gas_err"),
                    "phi_liquid": k("phi_liquid"), "phi_liquid_err": k("phi_liquid_err"),
                    "chi2_per_dof": k("chi2_per_dof"), "r_squared": k("r_squared"),
                }),
            ));
        }
        let Some(js) = read(dir, &format!("coexistence-{}.json", cv.id)) else { continue };
        for r in js["runs"].as_array().into_iter().flatten() {
            let path = r["path"].as_str().unwrap_or_default();
            let Some(task) = cv.tasks.iter().copied().find(|&t| path.ends_with(&sweep.manifest.tasks[t].output)) else { continue };
            let Some(s) = sig(sweep, task) else { continue };
            let sep = r["separated"].as_bool().unwrap_or(false);
            let (p, pe) = (f(r, "p_star_pa"), f(r, "p_star_err_pa"));
            long_runs.push(json!({
                "task": task, "length_d": s.length_d, "width_d": s.width_d, "restitution": s.restitution,
                "amplitude_d": s.amplitude_d, "phi_mean": num(f(r, "phi_mean")), "separated": sep,
                "classification_reason": r["classification_reason"].clone(),
                "p_star_pa": num(p), "p_star_err_pa": num(pe),
                "phi_gas": num(f(r, "phi_gas_plateau")), "phi_gas_err": num(f(r, "phi_gas_plateau_err")),
                "phi_liquid": num(f(r, "phi_liquid_plateau")), "phi_liquid_err": num(f(r, "phi_liquid_plateau_err")),
                "phi_gas_sys": num(f(r, "phi_gas_plateau_sys")), "phi_liquid_sys": num(f(r, "phi_liquid_plateau_sys")),
                "gas_thermal_plateau": r["gas_thermal_plateau"].clone(), "liquid_thermal_plateau": r["liquid_thermal_plateau"].clone(),
                "liquid_fraction": num(f(r, "f_liquid")), "liquid_fraction_err": num(f(r, "f_liquid_err")),
            }));
            if let (true, Some(p), Some(pe)) = (sep, p, pe)
                && close(s.amplitude_d, 2.1)
            {
                if s.is_reference_drive(contact_time_s) {
                    separated_ref.push((p, pe, s.length_d));
                }
                let key = (s.restitution, s.contact_time_s);
                match by_eps.iter_mut().find(|(k, _)| close(k.0, key.0) && close(k.1, key.1)) {
                    Some((_, v)) => v.push((p, pe, s.length_d)),
                    None => by_eps.push((key, vec![(p, pe, s.length_d)])),
                }
            }
        }
    }
    // P* and the fluctuations come from the protocol's longest cells (460 d
    // in standard and paper, 160 d in quick): shorter ones are the size series.
    let length_ref = long_runs.iter().filter_map(|r| r["length_d"].as_f64()).fold(f64::NAN, f64::max);
    let at_ref = |v: &[PStarRun]| -> Vec<(f64, f64)> { v.iter().filter(|x| close(x.2, length_ref)).map(|x| (x.0, x.1)).collect() };
    // (P*, error) of the longest cells, per (ε, t_c).
    type ByEps = Vec<((f64, f64), Vec<(f64, f64)>)>;
    let by_eps: ByEps = by_eps.iter().map(|(k, v)| (*k, at_ref(v))).collect();
    let separated_ref = at_ref(&separated_ref);
    let p_star = weighted(&separated_ref);
    if p_star.is_none() {
        missing.push(if length_ref.is_finite() {
            format!("p_star_pa: no separated {length_ref} d long cell at eps 0.8 has finished")
        } else {
            "p_star_pa: no long cell has finished".into()
        });
    }
    // Restitution series: one row per (ε, t_c) at A = 2.1 d, for every ε at
    // the protocol's t_c and for ε ≠ 0.8 at any other (a stage that had to
    // run stiffer), each beside ε = 0.8 at its own t_c, so that the
    // softness does not pass for a restitution effect.
    let eos_at = |e: f64, tc: f64| {
        eos.iter()
            .find(|(s, _, _)| close(s.amplitude_d, 2.1) && close(s.contact_time_s, tc) && close(s.restitution, e))
            .and_then(|x| x.1.as_ref())
    };
    let mut keys: Vec<(f64, f64)> = eos.iter().filter(|(s, _, _)| close(s.amplitude_d, 2.1)).map(|e| (e.0.restitution, e.0.contact_time_s)).collect();
    keys.extend(by_eps.iter().map(|e| e.0));
    keys.retain(|&(e, tc)| close(tc, contact_time_s) || !close(e, 0.8));
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
    keys.dedup_by(|a, b| close(a.0, b.0) && close(a.1, b.1));
    let restitution: Vec<Value> = keys
        .iter()
        .map(|&(e, tc)| {
            let m = eos_at(e, tc);
            let reference = eos_at(0.8, tc);
            let ps = by_eps.iter().find(|x| close(x.0.0, e) && close(x.0.1, tc)).and_then(|x| weighted(&x.1));
            let (p, pe) = (m.and_then(|m| f(m, "p_ea_pa")), m.and_then(|m| f(m, "p_ea_err_pa")));
            let (r, re) = (reference.and_then(|m| f(m, "p_ea_pa")), reference.and_then(|m| f(m, "p_ea_err_pa")));
            // Against itself (ε = 0.8) the ratio is 1 by definition: none.
            let ratio = match (p, pe, r, re) {
                (Some(p), Some(pe), Some(r), Some(re)) if r > 0.0 && !close(e, 0.8) => Some((p / r, p / r * ((pe / p).powi(2) + (re / r).powi(2)).sqrt())),
                _ => None,
            };
            let loop_found = if m.is_some() {
                Value::Bool(true)
            } else if monotonic.iter().any(|(s, _)| close(s.amplitude_d, 2.1) && close(s.restitution, e) && close(s.contact_time_s, tc)) {
                Value::Bool(false)
            } else {
                Value::Null
            };
            let curve = eos
                .iter()
                .find(|(s, _, _)| close(s.amplitude_d, 2.1) && close(s.contact_time_s, tc) && close(s.restitution, e))
                .map(|x| x.2.clone());
            json!({
                "restitution": e, "contact_time_s": tc, "loop": loop_found, "eos_curve": curve,
                "p_ea_pa": num(p), "p_ea_err_pa": num(pe),
                "p_star_pa": num(ps.map(|p| p.0)), "p_star_err_pa": num(ps.map(|p| p.1)),
                "p_ea_eps_0p8_same_tc_pa": num(r), "p_ea_eps_0p8_same_tc_err_pa": num(re),
                "p_ea_over_eps_0p8": num(ratio.map(|x| x.0)), "p_ea_over_eps_0p8_err": num(ratio.map(|x| x.1)),
            })
        })
        .collect();
    // Size series.
    let mut sizes: Vec<Value> = Vec::new();
    for cv in c.curves.iter().filter(|cv| cv.role == Role::Sizes) {
        let Some(js) = read(dir, &format!("sizes-{}.json", cv.id)) else { continue };
        // `analyze sizes --json`: a list of {l_d, point: {phi, p_pa, p_err_pa, ...}, ...}
        // (`p`, `p_err` before docs/glossary.md).
        for p in js.as_array().into_iter().flatten() {
            let q = &p["point"];
            let key = |new: &str, old: &str| q.get(new).or_else(|| q.get(old)).cloned().unwrap_or(Value::Null);
            sizes.push(json!({"length_d": p["l_d"].clone(), "phi_mean": q["phi"].clone(), "p_pa": key("p_pa", "p"), "p_err_pa": key("p_err_pa", "p_err"),
                "rel_to_largest": p["rel_to_largest"].clone(), "rel_to_largest_err": p["rel_to_largest_err"].clone()}));
        }
    }
    // Fluctuations of the separated reference long cells.
    let mut corr: Vec<(usize, f64)> = Vec::new();
    let mut work: Vec<(usize, f64, f64, f64)> = Vec::new();
    // Per run: the slope over every block length the analyzer tried.
    let mut work_blocks: Vec<(usize, Value)> = Vec::new();
    for r in &long_runs {
        let sep = r["separated"].as_bool() == Some(true);
        let refr = close(r["restitution"].as_f64().unwrap_or(0.0), 0.8) && close(r["length_d"].as_f64().unwrap_or(0.0), length_ref);
        let Some(t) = r["task"].as_u64().map(|t| t as usize) else { continue };
        if !(sep && refr) {
            continue;
        }
        if let Some(p) = read(dir, &format!("corr-{t}.json")).and_then(|j| f(&j, "p_value")) {
            corr.push((t, p));
        }
        if let Some(w) = read(dir, &format!("work-{t}.json")) {
            if let (Some(a), Some(b), Some(e)) = (f(&w, "work_slope_predicted"), f(&w, "work_slope_measured"), f(&w, "work_slope_err")) {
                work.push((t, a, b, e));
                work_blocks.push((t, w["work_slope_blocks"].clone()));
            }
        }
    }
    // Fisher's combination of the runs' p-values.
    let p_comb = (!corr.is_empty()).then(|| stats::fisher_combination(&corr.iter().map(|c| c.1).collect::<Vec<_>>()));
    let best_work = work.iter().min_by(|a, b| (a.3 / a.2.abs()).total_cmp(&(b.3 / b.2.abs())));
    if p_comb.is_none() {
        missing.push("correlation_p_value: no correlate result from a separated long cell of the reference length".into());
    }
    let particle_steps: f64 = c
        .rows
        .iter()
        .filter(|r| r.state == super::check::State::Complete)
        .map(|r| {
            let t = &sweep.manifest.tasks[r.index];
            t.n_particles as f64 * t.steps as f64
        })
        .sum();
    // Adaptive sampling: σ(P_EA) before the refinement runs, as predicted, and as found.
    let refinement: Vec<Value> = super::refine::RefinePlan::read(dir)
        .ok()
        .flatten()
        .map(|plan| {
            plan.curves
                .iter()
                .map(|r| {
                    let cv = c.curves.iter().find(|cv| cv.id == r.curve);
                    // "After" only once every run of the curve has ended.
                    let finished = cv.is_some_and(|cv| cv.tasks.iter().all(|&t| ended(t)));
                    let after = if finished { read(dir, &format!("maxwell-{}.json", r.curve)) } else { None };
                    let runs_done = cv.map(|cv| cv.complete.len());
                    json!({
                        "curve": r.curve, "parameters": r.parameters, "phi_added": r.suggest_phi, "seeds": r.seeds,
                        "p_ea_pa_before": r.p_coex_pa_before, "p_ea_err_pa_before": r.p_coex_err_pa_before,
                        "p_ea_err_pa_expected": num(r.expected_p_coex_err_pa_after),
                        "p_ea_pa_after": num(after.as_ref().and_then(|m| f(m, "p_ea_pa"))),
                        "p_ea_err_pa_after": num(after.as_ref().and_then(|m| f(m, "p_ea_err_pa"))),
                        "runs_complete": runs_done, "runs": cv.map(|cv| cv.tasks.len()), "finished": finished,
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    json!({
        "protocol": sweep.manifest.report.as_ref().map(|r| r.protocol.clone()),
        "tasks": c.status.tasks, "tasks_complete": c.status.complete,
        "contact_time_s": contact_time_s,
        "p_ea_pa": num(p_ea.map(|p| p.0)), "p_ea_err_pa": num(p_ea.map(|p| p.1)),
        "p_ea_tc0_pa": num(p_tc0.map(|l| l.0)), "p_ea_tc0_err_pa": num(p_tc0.map(|l| l.1)),
        "p_ea_tc_slope_pa_per_s": num(p_tc0.map(|l| l.2)), "p_ea_tc_slope_err_pa_per_s": num(p_tc0.map(|l| l.3)),
        "p_ea_tc_fit_chi2_per_dof": num(p_tc0.map(|l| l.4)),
        "phi_gas_tc0": num(tc0("phi_gas").map(|l| l.0)), "phi_gas_tc0_err": num(tc0("phi_gas").map(|l| l.1)),
        "phi_liquid_tc0": num(tc0("phi_liquid").map(|l| l.0)), "phi_liquid_tc0_err": num(tc0("phi_liquid").map(|l| l.1)),
        "contact_times": tc_series,
        "p_star_pa": num(p_star.map(|p| p.0)), "p_star_err_pa": num(p_star.map(|p| p.1)),
        "p_star_runs": separated_ref.len(),
        "p_star_length_d": num(length_ref.is_finite().then_some(length_ref)),
        "long_runs": long_runs,
        "lever": lever_ref.map(|l| l.1).unwrap_or(Value::Null),
        "phase_diagram": phase_diagram,
        "sizes": sizes,
        "restitution": restitution,
        "correlation_p_value": num(p_comb),
        "correlation_p_values": corr.iter().map(|c| json!({"task": c.0, "p_value": c.1})).collect::<Vec<_>>(),
        "work_slope_predicted": num(best_work.map(|w| w.1)), "work_slope_measured": num(best_work.map(|w| w.2)),
        "work_slope_err": num(best_work.map(|w| w.3)),
        "work_slopes": work.iter().map(|w| {
            let blocks = work_blocks.iter().find(|b| b.0 == w.0).map_or(Value::Null, |b| b.1.clone());
            json!({"task": w.0, "predicted": w.1, "measured": w.2, "err": w.3, "blocks": blocks})
        }).collect::<Vec<_>>(),
        "refinement": refinement,
        "particle_steps": particle_steps,
        "incomplete_curves": partial_curves,
        "unstable_runs": unstable_runs,
        "missing": missing,
    })
}

mod claims;
pub use claims::claims_markdown;

#[cfg(test)]
mod tests {
    use super::Sig;

    #[test]
    fn the_reference_drive_is_eps_0p8_at_2p1_d_and_the_protocols_contact_time() {
        let s = Sig { amplitude_d: 2.1, restitution: 0.8, contact_time_s: 1e-4, length_d: 460.0, width_d: 10.0 };
        assert!(s.is_reference_drive(1e-4));
        assert!(!s.is_reference_drive(3.5e-5));
        assert!(!Sig { restitution: 0.65, ..s }.is_reference_drive(1e-4));
        assert!(!Sig { amplitude_d: 1.8, ..s }.is_reference_drive(1e-4));
    }
}
