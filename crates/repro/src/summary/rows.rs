//! The claims table's scopes (docs/claims.md: every row names the
//! amplitudes, ε, t_c, sizes and seeds its data cover) and the rows added
//! with the paper-amplitudes protocol: the event engine's t_c = 0 point
//! against the soft series' forms, and P_l = P_g at each time.

use super::types::{LongRun, Summary};

/// Distinct values, sorted, as "a, b, c" (`{}` of f64: 2.1, 7e-5 as 0.00007).
pub(super) fn list(mut xs: Vec<f64>, fmt: impl Fn(f64) -> String) -> String {
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(b.abs()));
    xs.into_iter().map(fmt).collect::<Vec<_>>().join(", ")
}

pub(super) fn tc_text(t: f64) -> String {
    if t == 0.0 { "0 (event)".into() } else { format!("{t:e}") }
}

/// The scope of a set of long runs: A, ε, t_c, L, runs and seeds.
pub(super) fn runs_scope(runs: &[&LongRun]) -> String {
    if runs.is_empty() {
        return "no long cell".into();
    }
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    format!(
        "A {} d; ε {}; t_c {} s; L {} d; {} run(s), {} seed(s)",
        list(runs.iter().map(|r| r.amplitude_d).collect(), |x| format!("{x}")),
        list(runs.iter().map(|r| r.restitution).collect(), |x| format!("{x}")),
        list(runs.iter().map(|r| r.contact_time_s).collect(), tc_text),
        list(runs.iter().map(|r| r.length_d).collect(), |x| format!("{x:.0}")),
        runs.len(),
        seeds.len()
    )
}

/// The ε 0.8 long cells of the reference length, separated or not.
fn reference_cells_every_tc(s: &Summary) -> impl Iterator<Item = &LongRun> {
    let l = s.p_star_length_d.unwrap_or(f64::NAN);
    s.long_runs.iter().filter(move |r| (r.restitution - 0.8).abs() < 1e-9 && (r.length_d - l).abs() < 1e-9)
}

/// The separated ε 0.8 runs of the reference length at every contact time
/// (the P* row, which judges each amplitude and t_c against its own P_EA).
pub(crate) fn reference_runs_every_tc(s: &Summary) -> Vec<&LongRun> {
    reference_cells_every_tc(s).filter(|r| r.separated).collect()
}

/// The ε 0.8 cells of the reference length at the protocol's contact time,
/// separated or not (what the lever row counts its separated ones among).
pub(super) fn reference_cells(s: &Summary) -> Vec<&LongRun> {
    let tc = s.contact_time_s.unwrap_or(f64::NAN);
    reference_cells_every_tc(s).filter(|r| super::close(r.contact_time_s, tc)).collect()
}

/// Those of them that separated (binodals, lever, fluctuations): their
/// equal areas and EOS are that contact time's, so a long cell at a second
/// t_c is not pooled with them.
pub(crate) fn reference_runs(s: &Summary) -> Vec<&LongRun> {
    reference_cells(s).into_iter().filter(|r| r.separated).collect()
}

/// Scope of the small-cell rows at ε 0.8: their amplitudes and contact time.
pub(super) fn small_scope(s: &Summary) -> String {
    let a = list(s.phase_diagram.iter().map(|p| p.amplitude_d).collect(), |x| format!("{x}"));
    let tc = s.contact_time_s.map_or("—".into(), tc_text);
    format!("small cells; A {a} d; ε 0.8; t_c {tc} s")
}

pub(super) fn sizes_scope(s: &Summary) -> String {
    let l = list(s.sizes.iter().filter_map(|r| r.length_d).collect(), |x| format!("{x:.0}"));
    let phi = list(s.sizes.iter().filter_map(|r| r.phi_mean.map(|p| (p * 1000.0).round() / 1000.0)).collect(), |x| format!("{x:.3}"));
    if l.is_empty() { "no size runs".into() } else { format!("L {l} d; φ̄ {phi}; A 2.1 d, ε 0.8") }
}

pub(super) fn tc_scope(s: &Summary) -> String {
    let tc = list(s.contact_times.iter().map(|c| c.contact_time_s).collect(), tc_text);
    let tc = match (tc.is_empty(), s.p_ea_event_pa.is_some()) {
        (true, true) => "0 (event)".to_string(),
        (true, false) => "—".to_string(),
        (false, true) => format!("{tc} and 0 (event)"),
        (false, false) => tc,
    };
    format!("small cells; A 2.1 d; ε 0.8; t_c {tc} s")
}

fn pm(x: f64, e: f64, d: usize) -> String {
    format!("{x:.d$} ± {e:.d$}")
}

/// The event engine's P_EA at t_c = 0 against the t_c → 0 value of each
/// form fitted through the soft series; the form it selects (docs/claims.md).
pub(super) fn event_row(s: &Summary) -> (String, String) {
    let forms = s
        .tc_forms
        .iter()
        .filter_map(|f| {
            let (a, e) = (f.p_ea_tc0_pa?, f.p_ea_tc0_err_pa?);
            let z = f.event_z.map_or(String::new(), |z| format!(", event {z:+.1} σ"));
            Some(format!("{}: {} Pa (χ² {:.2}{z})", f.form, pm(a, e, 3), f.chi2.unwrap_or(f64::NAN)))
        })
        .collect::<Vec<_>>()
        .join("; ");
    let event = match (s.p_ea_event_pa, s.p_ea_event_err_pa) {
        (Some(p), Some(e)) => format!("event engine P_EA = {} Pa", pm(p, e, 3)),
        _ => "no event-engine curve at A = 2.1 d".into(),
    };
    let found = if forms.is_empty() { format!("{event}; fewer than 3 soft contact times, no forms fitted") } else { format!("{event}; soft forms at t_c → 0: {forms}") };
    let verdict = match (&s.tc_form_selected, s.p_ea_event_pa, s.tc_forms.is_empty()) {
        (_, None, _) => "untested at A = 2.1 d: no event-engine equal areas".into(),
        (_, Some(_), true) => "untested: the soft series has fewer than 3 contact times".into(),
        (Some(f), _, _) => format!("the event value selects {f} (within 2σ, the smallest z in magnitude)"),
        (None, _, _) => "no fitted form agrees with the event value within 2σ".into(),
    };
    (found, verdict)
}

/// P_l − P_g per run on 60-period blocks, within 2σ of 0 counted; its
/// size against P* and the shorter blocks beside it (docs/claims.md).
pub(super) fn balance_row(s: &Summary) -> Option<(String, String, String)> {
    let runs: Vec<&LongRun> = s.long_runs.iter().filter(|r| r.separated && r.p_liquid_minus_gas_pa.is_some()).collect();
    if runs.is_empty() {
        return None;
    }
    let found = runs.iter().map(|r| super::verdicts::balance_found(r)).collect::<Vec<_>>().join("; ");
    let verdict = super::verdicts::balance_verdict(&runs);
    Some((runs_scope(&runs), found, verdict))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scopes_list_distinct_values_in_order() {
        assert_eq!(list(vec![2.8, 2.1, 2.4, 2.1], |x| format!("{x}")), "2.1, 2.4, 2.8");
        assert_eq!(tc_text(0.0), "0 (event)");
        assert_eq!(tc_text(7e-5), "7e-5");
    }
}
