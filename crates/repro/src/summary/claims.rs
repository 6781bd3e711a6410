//! The claims table of REPRODUCTION.md, rendered from the [`Summary`]: each
//! claim of the paper, what the protocol found, and the verdict. One
//! function per row, each returning (claim, found, verdict).

use super::rows::{self, reference_runs, runs_scope};
use super::*;
use serde::Serialize;
use std::fmt::Write as _;

/// A value as summary.json writes it (`2.0`, `1e-5`, `null`): the table
/// quotes the file's numbers as they stand there.
fn js<T: Serialize>(x: &T) -> String {
    serde_json::to_string(x).unwrap_or_default()
}

/// "value ± error", the value alone without an error, "—" without a value.
fn pm(x: Option<f64>, e: Option<f64>, digits: usize) -> String {
    match (x, e) {
        (Some(x), Some(e)) => format!("{x:.digits$} ± {e:.digits$}"),
        (Some(x), None) => format!("{x:.digits$}"),
        _ => "—".into(),
    }
}

/// "value ± error" only when both are there.
fn pm_both(x: Option<f64>, e: Option<f64>, digits: usize) -> String {
    match (x, e) {
        (Some(_), Some(_)) => pm(x, e, digits),
        _ => "—".into(),
    }
}

/// One row of the table.
struct Row {
    claim: &'static str,
    /// What the row's data cover (docs/claims.md).
    scope: String,
    found: String,
    verdict: String,
}

fn is_eps(x: f64, e: f64) -> bool {
    (x - e).abs() < 1e-9
}

/// Whether P* agrees with P_EA (within 2σ) at every ε ≠ 0.8 that has both.
fn eps_verdict(rows: &[RestitutionRow]) -> String {
    let tested: Vec<(f64, f64)> = rows
        .iter()
        .filter(|e| (e.restitution - 0.8).abs() > 1e-9)
        .filter_map(|e| {
            let (a, ae, b, be) = (e.p_star_pa?, e.p_star_err_pa?, e.p_ea_pa?, e.p_ea_err_pa?);
            Some((e.restitution, (a - b) / (ae * ae + be * be).sqrt()))
        })
        .collect();
    // A monotonic P(v) means no coexistence at that ε and drive at all.
    let no_loop: Vec<String> =
        rows.iter().filter(|e| e.has_loop == Some(false)).map(|e| format!("ε {} (t_c {} s)", js(&e.restitution), rows::tc_text(e.contact_time_s))).collect();
    let zs: Vec<String> = tested.iter().map(|(e, z)| format!("ε {e}: {z:+.1}σ")).collect();
    let mut parts = Vec::new();
    if !no_loop.is_empty() {
        // The paper names no drive for its ε range, so a missing loop at one
        // amplitude does not meet the claim's own conditions (docs/claims.md).
        parts.push(format!("not reproduced at A = 2.1 d, {}: the small-cell P(v) is monotonic, no loop, so no phase separation there", no_loop.join(", ")));
    }
    if tested.is_empty() {
        if parts.is_empty() {
            return "not tested yet: no ε ≠ 0.8 has both an equal-areas pressure and a separated long cell".into();
        }
    } else if tested.iter().all(|(_, z)| z.abs() <= 2.0) {
        parts.push(format!("P* agrees with P_EA where tested ({})", zs.join(", ")));
    } else {
        parts.push(format!("P* differs from P_EA by more than 2σ ({})", zs.join(", ")));
    }
    parts.join("; ")
}

/// Flattening towards the tie line: at each φ̄ measured at two or more
/// lengths, |P − P_EA| at the longest cell against the shortest, a change
/// counted when it exceeds twice its error.
fn size_verdict(sizes: &[SizeRow], p_ea: Option<f64>) -> String {
    let Some(p_ea) = p_ea else { return "not tested yet: no P_EA".into() };
    let (mut toward, mut away, mut flat, mut tested) = (0, 0, 0, 0);
    let mut notes = Vec::new();
    for (phi, at) in sizes_by_phi(sizes) {
        if at.len() < 2 {
            continue;
        }
        let (s, l) = (at[0], at[at.len() - 1]);
        let change = (l.1 - p_ea).abs() - (s.1 - p_ea).abs();
        let err = s.2.hypot(l.2);
        tested += 1;
        if change < -2.0 * err {
            toward += 1;
            notes.push(format!("φ̄ {phi:.3}: the distance from P_EA {:.2} → {:.2} Pa from L {:.0} to {:.0} d", (s.1 - p_ea).abs(), (l.1 - p_ea).abs(), s.0, l.0));
        } else if change > 2.0 * err {
            away += 1;
        } else {
            flat += 1;
        }
    }
    if tested == 0 {
        return "not tested yet: no density at two lengths".into();
    }
    let mut v = format!("towards the tie line at {toward} of {tested} densities, unchanged (within 2σ) at {flat}, away at {away}");
    if !notes.is_empty() {
        v.push_str(&format!(" ({})", notes.join("; ")));
    }
    v
}

/// The slope over blocks of `windows` windows, "slope ± err", or "—".
fn block_slope(w: &WorkSlope, windows: usize) -> String {
    w.blocks.iter().flatten().find(|x| x.windows == windows).map_or("—".to_string(), |x| format!("{:.0} ± {:.0}", x.slope, x.err))
}

/// Per run: the predicted slope and the regression on 20- and 60-window
/// means (docs/analysis.md, `work`: single windows are biased by the noise
/// of 𝒫, and 20-window means still a little).
fn work_found(s: &Summary) -> String {
    if s.work_slopes.is_empty() {
        return "no work result from a separated reference long cell".into();
    }
    s.work_slopes
        .iter()
        .map(|w| {
            format!(
                "task {}: predicted {:.0}, measured {} (1-window means), {} (20), {} (60) particles/Pa",
                w.task,
                w.predicted,
                block_slope(w, 1),
                block_slope(w, 20),
                block_slope(w, 60)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn loop_row(s: &Summary) -> Row {
    let pd = &s.phase_diagram;
    let loops = pd.iter().filter(|p| p.p_ea_pa.is_some()).count();
    Row {
        claim: "The small-cell P(v) is non-monotonic between two spinodals (Fig. 2)",
        scope: rows::small_scope(s),
        found: pd
            .iter()
            .map(|p| {
                let (g, l) = (pm(p.phi_spinodal_gas, p.phi_spinodal_gas_err, 4), pm(p.phi_spinodal_liquid, p.phi_spinodal_liquid_err, 3));
                format!("A = {} d: spinodals φ {g} and {l}", js(&p.amplitude_d))
            })
            .collect::<Vec<_>>()
            .join("; "),
        verdict: if loops > 0 { format!("confirmed at {loops} amplitude(s)") } else { "not tested: no small-cell curve finished".into() },
    }
}

fn p_star_row(s: &Summary) -> Row {
    let dev = match (s.p_star_pa, s.p_ea_pa, s.p_star_err_pa, s.p_ea_err_pa) {
        (Some(a), Some(b), Some(ae), Some(be)) => Some((a / b - 1.0, ((ae / b).powi(2) + (a * be / (b * b)).powi(2)).sqrt())),
        _ => None,
    };
    let length = s.p_star_length_d.map_or("long".into(), |l| format!("{l:.0} d"));
    let dev_text = dev.map_or(String::new(), |d| format!(", P*/P_EA − 1 = {:+.2} ± {:.2} %", 100.0 * d.0, 100.0 * d.1));
    let per_a = s
        .amplitudes
        .iter()
        .map(|a| {
            format!(
                "A {} d (t_c {} s): P* {} (mean over separated runs) against P_EA {} Pa, {} of {} runs separated, {} seed(s){}",
                js(&a.amplitude_d),
                rows::tc_text(a.contact_time_s),
                pm(a.p_star_pa, a.p_star_err_pa, 3),
                pm(a.p_ea_pa, a.p_ea_err_pa, 3),
                a.n_separated,
                a.n_runs,
                a.n_seeds,
                super::verdicts::bed_found(&a.by_bed)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let per_a = if per_a.is_empty() { per_a } else { format!("; per amplitude: {per_a}") } + &super::verdicts::p_star_runs_found(&rows::reference_runs_every_tc(s));
    Row {
        claim: "P_EA predicts the coexistence pressure P* to a few percent; P* deviates by < 3 % (Figs. 2, 3)",
        scope: runs_scope(&rows::reference_runs_every_tc(s)),
        found: format!(
            "P_EA = {} Pa, P* = {} Pa ({} separated {length} runs){dev_text}{per_a}",
            pm(s.p_ea_pa, s.p_ea_err_pa, 3),
            pm(s.p_star_pa, s.p_star_err_pa, 3),
            s.p_star_runs
        ),
        verdict: super::verdicts::p_star_verdict(&s.amplitudes),
    }
}

fn binodal_row(s: &Summary) -> Row {
    let (scope, found, verdict) = super::verdicts::binodal_row(&s.phase_diagram, &reference_runs(s));
    Row { claim: "Binodals: equal areas predict φ_g and φ_l (Fig. 3 inset)", scope, found, verdict }
}

fn lever_row(s: &Summary) -> Row {
    // Counted among the cells of the row's scope (ε 0.8, the reference
    // length, the protocol's t_c), as the fit is.
    let cells = rows::reference_cells(s);
    let runs = reference_runs(s);
    let (sep, n) = (runs.len(), cells.len());
    let per_a: Vec<String> = s.levers.iter().map(super::verdicts::lever_found).collect();
    let figure = s.lever.as_ref().map_or(String::new(), |l| format!("; figure of one group: collect/lever-{}.png", l.curve));
    let verdict: Vec<String> = s
        .levers
        .iter()
        .map(|l| super::verdicts::lever_verdict_at(l, s.phase_diagram.iter().find(|p| is_eps(p.amplitude_d, l.amplitude_d))))
        .collect();
    Row {
        claim: "Lever rule: f_l linear in φ̄ (Fig. 1 inset)",
        scope: runs_scope(&reference_runs(s)),
        found: format!(
            "{sep} of {n} long cells separated; f_l against φ̄ per amplitude, every start and seed pooled: {}{figure}",
            if per_a.is_empty() { "no separated cell".to_string() } else { per_a.join("; ") }
        ) + &super::verdicts::lever_terms(&runs),
        verdict: if verdict.is_empty() { "untested: no separated long cell".into() } else { verdict.join("; ") },
    }
}

fn sizes_row(s: &Summary) -> Row {
    let found = if s.sizes.is_empty() {
        "no size runs finished".into()
    } else {
        s.sizes
            .iter()
            .map(|p| format!("L {} d, φ̄ {:.3}: {} Pa{}", js(&p.length_d), p.phi_mean.unwrap_or(f64::NAN), pm(p.p_pa, p.p_err_pa, 2), super::verdicts::size_class(p)))
            .collect::<Vec<_>>()
            .join("; ")
    };
    Row { claim: "P(v) flattens towards the tie line as the cell grows (Fig. 2, open symbols)", scope: rows::sizes_scope(s), found, verdict: size_verdict(&s.sizes, s.p_ea_pa) }
}

fn eps_found(e: &RestitutionRow) -> String {
    let ratio = match (e.p_ea_over_eps_0p8, e.p_ea_over_eps_0p8_err) {
        (Some(r), Some(re)) if e.restitution != 0.8 => format!(", {r:.3} ± {re:.3} × ε 0.8's at that t_c"),
        _ => String::new(),
    };
    let tc = format!(" (t_c {} s)", rows::tc_text(e.contact_time_s));
    if e.has_loop == Some(false) {
        let c = e.eos_curve.as_deref().unwrap_or("?");
        return format!("ε {}{tc}: P(v) monotonic, no loop (collect/eos-{c}.png)", js(&e.restitution));
    }
    format!("ε {}{tc}: P_EA {} Pa{ratio}, P* {} Pa", js(&e.restitution), pm(e.p_ea_pa, e.p_ea_err_pa, 3), pm(e.p_star_pa, e.p_star_err_pa, 3))
}

fn eps_row(s: &Summary) -> Row {
    let map = super::verdicts::eps_map_cells(&s.eps_map, s.contact_time_s);
    Row {
        claim: "Similar results for 0.65 ≤ ε ≤ 0.95 (the equal-areas pressure is the coexistence pressure)",
        scope: super::verdicts::eps_map_scope(&map),
        found: if map.is_empty() { s.restitution.iter().map(eps_found).collect::<Vec<_>>().join("; ") } else { super::verdicts::eps_map_found(&map) },
        verdict: if map.is_empty() { eps_verdict(&s.restitution) } else { super::verdicts::eps_map_verdict(&map, &super::verdicts::eps_p_star(&s.long_runs, &s.eps_map)) },
    }
}

fn correlation_row(s: &Summary) -> Row {
    Row {
        claim: "Pressure fluctuations are tightly correlated with interface displacement",
        scope: runs_scope(&reference_runs(s)),
        found: format!(
            "largest correlation in magnitude over lags, combined p {}{}",
            s.correlation_p_value.map_or("—".into(), |p| format!("{p:.3}")),
            s.correlation_zero_lag_p_value.map_or(String::new(), |p| format!("; zero-lag one-sided test of the predicted sign, combined p {p:.3}"))
        ) + &super::verdicts::correlation_runs_found(&s.correlation_p_values),
        verdict: super::verdicts::correlation_verdict(s.correlation_zero_lag_p_value),
    }
}

fn work_row(s: &Summary) -> Row {
    let ratio = match (s.work_ratio, s.work_ratio_err) {
        (Some(r), Some(e)) => format!(
            "; measured/predicted (errors in variables, inverse-variance mean over runs) {r:.2} ± {e:.2}{}",
            s.work_ratio_eos_err.map_or(String::new(), |x| format!(" ± {x:.2} (the predictions' EOS error, as correlated between runs)"))
        ),
        _ => String::new(),
    };
    let left_out: Vec<String> = s.work_slopes.iter().filter(|w| w.eos_err_undetermined).map(|w| w.task.to_string()).collect();
    let left = if left_out.is_empty() {
        String::new()
    } else {
        format!("; left out of the ratio, their prediction's fit-range error undetermined (the EOS has no row between the liquid's density and its densest): task {}", left_out.join(", "))
    };
    Row {
        claim: "Work model: δN_g = (g_l N_l + g_g N_g)/(v_g − v_l) δ𝒫",
        scope: runs_scope(&reference_runs(s)),
        found: work_found(s) + &ratio + &left,
        verdict: {
            let used: Vec<&LongRun> = s.long_runs.iter().filter(|r| s.work_slopes.iter().any(|w| w.task == r.task && w.pooled())).collect();
            if used.is_empty() && !left_out.is_empty() {
                format!("untested: the prediction's fit-range error is undetermined in every run with a ratio (task {})", left_out.join(", "))
            } else {
                super::verdicts::work_verdict(s.work_ratio, s.work_ratio_err, s.work_ratio_eos_err, used.len(), super::verdicts::seeds_of(&used))
            }
        },
    }
}

fn contact_time_row(s: &Summary) -> Row {
    let t = &s.tc0;
    let series = s.contact_times.iter().map(|c| format!("{:e} s: {} Pa", c.contact_time_s, pm(Some(c.p_ea_pa), Some(c.p_ea_err_pa), 3))).collect::<Vec<_>>().join(", ");
    Row {
        claim: "(granlog) soft contacts leave P_EA unchanged",
        scope: rows::tc_scope(s),
        found: format!(
            "P_EA at t_c = {series}; t_c → 0: {} Pa (slope {} Pa/s)",
            pm(t.p_ea_tc0_pa, t.p_ea_tc0_err_pa, 3),
            pm_both(t.p_ea_tc_slope_pa_per_s, t.p_ea_tc_slope_err_pa_per_s, 0)
        ),
        verdict: match (t.p_ea_tc_slope_pa_per_s, t.p_ea_tc_slope_err_pa_per_s) {
            (Some(b), Some(e)) if (b / e).abs() > 2.0 => format!("refuted: P_EA depends on t_c ({:.1} σ)", (b / e).abs()),
            (Some(_), Some(_)) => "no t_c dependence resolved".into(),
            _ => "not tested yet".into(),
        },
    }
}

fn refinement_row(s: &Summary) -> Option<Row> {
    let refined = &s.refinement;
    if refined.is_empty() {
        return None;
    }
    let opt3 = |x: Option<f64>| x.map_or("—".into(), |x| format!("{x:.3}"));
    let found = refined
        .iter()
        .map(|r| {
            format!(
                "{}: σ(P_EA) {:.3} → {} Pa (predicted {}), P_EA {:.3} → {} Pa",
                r.curve,
                r.p_ea_err_pa_before,
                opt3(r.p_ea_err_pa_after),
                opt3(r.p_ea_err_pa_expected),
                r.p_ea_pa_before,
                opt3(r.p_ea_pa_after),
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let shrunk = refined.iter().filter(|r| r.p_ea_err_pa_after.is_some_and(|a| a < r.p_ea_err_pa_before)).count();
    let finished = refined.iter().filter(|r| r.finished).count();
    let verdict = if finished == 0 {
        "not tested yet: the refinement runs have not finished".into()
    } else {
        format!("σ(P_EA) smaller on {shrunk} of {finished} refined curve(s) whose runs have finished")
    };
    let scope = format!("curves {}", refined.iter().map(|r| r.curve.as_str()).collect::<Vec<_>>().join(", "));
    Some(Row { claim: "(granlog) runs at the densities `maxwell --suggest` names sharpen P_EA as predicted", scope, found, verdict })
}

fn event_row(s: &Summary) -> Row {
    let (found, verdict) = rows::event_row(s);
    Row { claim: "(granlog) the hard-sphere limit: P_EA at t_c = 0 measured by the event engine, against the soft series' forms", scope: rows::tc_scope(s), found, verdict }
}

fn small_size_row(s: &Summary) -> Option<Row> {
    let (scope, found, verdict) = super::verdicts::small_size_row(&s.sizes)?;
    Some(Row { claim: "(granlog) the small cell's P(v) does not depend on its length (20 d against 40 d)", scope, found, verdict })
}

fn balance_row(s: &Summary) -> Option<Row> {
    let (scope, found, verdict) = rows::balance_row(s)?;
    Some(Row { claim: "At each time, the average pressures in the two phases are equal (Fig. 4 caption)", scope, found, verdict })
}

/// The claims table of REPRODUCTION.md, from the summary.
pub fn claims_markdown(s: &Summary, protocol: &str) -> String {
    let mut out = format!("| claim of the paper | scope | found (`{protocol}` protocol) | verdict |\n|---|---|---|---|\n");
    let rows = [loop_row(s), p_star_row(s), binodal_row(s), lever_row(s), sizes_row(s), eps_row(s), correlation_row(s), work_row(s), contact_time_row(s), event_row(s)];
    for r in rows.into_iter().chain(balance_row(s)).chain(small_size_row(s)).chain(refinement_row(s)) {
        let _ = writeln!(out, "| {} | {} | {} | {} |", r.claim, r.scope, r.found, r.verdict);
    }
    out
}

#[cfg(test)]
#[path = "claims_tests.rs"]
mod tests;
