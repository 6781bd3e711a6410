//! The summary's rows across amplitudes, restitutions and contact times:
//! P* against P_EA at each amplitude, the ε map, and the forms of the
//! t_c → 0 limit against the event engine's value. Estimators and rules are
//! those of docs/claims.md; the statistics are `granlog_analysis::stats`'.

use super::build::{EosCurve, p_ea, tc_points};
use super::close;
use super::types::{AmplitudeRow, BedGroup, BedSplit, EpsCell, LeverAmplitude, LongRun, TcForm};
use granlog_analysis::stats;

/// P* of the separated runs at one (A, t_c): the mean over the runs (on
/// the tie line P* does not depend on φ̄, so runs at every density count),
/// its error the larger of the runs' scatter (standard error of the mean)
/// and their own errors pooled by inverse variance (each run's from blocks
/// longer than the breathing period where `phases` gave it): two runs
/// 0.8 Pa apart with errors of 0.1 Pa say the per-run errors miss a
/// between-run spread, and the scatter of a few runs can be small by chance.
pub(super) fn p_star_over_runs(runs: &[&LongRun]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = runs.iter().filter_map(|r| Some((r.p_star_pa?, r.p_star_err_breathing_pa.or(r.p_star_err_pa)?))).collect();
    if pts.is_empty() {
        return None;
    }
    let values: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let pooled = stats::inverse_variance_mean(&pts).map_or(f64::NAN, |m| m.err);
    let err = if pts.len() >= 2 { stats::std_error(&values).max(pooled) } else { pts[0].1 };
    Some((stats::mean(&values), err))
}

/// One row per (A, t_c) of the ε 0.8 long cells of the reference length,
/// by amplitude, beside P_EA of the small cells of the same engine and t_c.
pub(super) fn amplitudes(eos: &[EosCurve], runs: &[LongRun], length_ref: f64) -> Vec<AmplitudeRow> {
    let at_ref: Vec<&LongRun> = runs.iter().filter(|r| close(r.restitution, 0.8) && close(r.length_d, length_ref)).collect();
    let mut keys: Vec<(f64, f64)> = at_ref.iter().map(|r| (r.amplitude_d, r.contact_time_s)).collect();
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
    keys.dedup_by(|a, b| close(a.0, b.0) && close(a.1, b.1));
    keys.into_iter()
        .map(|(a, tc)| {
            let mine: Vec<&LongRun> = at_ref.iter().copied().filter(|r| close(r.amplitude_d, a) && close(r.contact_time_s, tc)).collect();
            let sep: Vec<&LongRun> = mine.iter().copied().filter(|r| r.separated).collect();
            let mut seeds: Vec<u64> = mine.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            let ps = p_star_over_runs(&sep);
            let ea = eos
                .iter()
                .find(|e| close(e.sig.amplitude_d, a) && close(e.sig.restitution, 0.8) && close(e.sig.contact_time_s, tc))
                .and_then(|e| e.maxwell.as_ref())
                .and_then(p_ea);
            AmplitudeRow {
                amplitude_d: a,
                contact_time_s: tc,
                p_star_pa: ps.map(|p| p.0),
                p_star_err_pa: ps.map(|p| p.1),
                p_ea_pa: ea.map(|p| p.0),
                p_ea_err_pa: ea.map(|p| p.1),
                n_runs: mine.len(),
                n_separated: sep.len(),
                n_seeds: seeds.len(),
                by_bed: by_bed(&sep),
            }
        })
        .collect()
}

/// The separated runs split by their bed (lag 2 of the whole-cell
/// pressure's autocorrelation above lag 1: bouncing), each group's P* by
/// [`p_star_over_runs`].
pub(super) fn by_bed(sep: &[&LongRun]) -> BedSplit {
    let bouncing = |r: &LongRun| Some(r.p_cell_autocorrelation_lag2? > r.p_cell_autocorrelation_lag1?);
    let group = |want: bool| {
        let runs: Vec<&LongRun> = sep.iter().copied().filter(|r| bouncing(r) == Some(want)).collect();
        let ps = p_star_over_runs(&runs);
        BedGroup { p_star_pa: ps.map(|p| p.0), p_star_err_pa: ps.map(|p| p.1), tasks: runs.iter().map(|r| r.task).collect() }
    };
    BedSplit {
        steady: group(false),
        bouncing: group(true),
        unknown_tasks: sep.iter().filter(|r| bouncing(r).is_none()).map(|r| r.task).collect(),
    }
}

/// The lever rule at each amplitude over the separated ε 0.8 cells of the
/// reference length and contact time, every start and seed pooled: the
/// fit of `analyze lever` (f_l at the tanh midpoints, weighted by their
/// errors) with its end points' dividing-surface systematic. Where fewer
/// than 3 runs at 2 densities have f_l, the row has its counts only.
pub(super) fn levers(runs: &[LongRun], length_ref: f64, contact_time_s: f64) -> Vec<LeverAmplitude> {
    use granlog_analysis::analysis::coexistence::{Estimate, lever_dividing};
    let at_ref: Vec<&LongRun> = runs
        .iter()
        .filter(|r| r.separated && close(r.restitution, 0.8) && close(r.length_d, length_ref) && close(r.contact_time_s, contact_time_s))
        .collect();
    let mut amps: Vec<f64> = at_ref.iter().map(|r| r.amplitude_d).collect();
    amps.sort_by(f64::total_cmp);
    amps.dedup_by(|a, b| close(*a, *b));
    amps.into_iter()
        .map(|a| {
            let mine: Vec<&LongRun> = at_ref.iter().copied().filter(|r| close(r.amplitude_d, a)).collect();
            let on_line: Vec<(&LongRun, f64, Estimate)> = mine
                .iter()
                .filter_map(|r| Some((*r, r.phi_mean?, Estimate { value: r.liquid_fraction?, err: r.liquid_fraction_err.unwrap_or(f64::NAN) })))
                .collect();
            let mut seeds: Vec<u64> = on_line.iter().map(|p| p.0.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            let mut phi: Vec<i64> = on_line.iter().map(|p| (p.1 * 1e4).round() as i64).collect();
            phi.sort_unstable();
            phi.dedup();
            let pts: Vec<(f64, Estimate)> = on_line.iter().map(|p| (p.1, p.2)).collect();
            let eq: Vec<f64> = on_line.iter().map(|p| p.0.liquid_fraction_equimolar.unwrap_or(f64::NAN)).collect();
            let fit = lever_dividing(&pts, &eq).ok();
            let f = |x: Option<f64>| x.filter(|v| v.is_finite());
            LeverAmplitude {
                amplitude_d: a,
                n_runs: on_line.len(),
                n_seeds: seeds.len(),
                n_densities: phi.len(),
                phi_gas: f(fit.as_ref().map(|l| l.phi_gas)),
                phi_gas_err: f(fit.as_ref().map(|l| l.phi_gas_err)),
                phi_gas_dividing_sys: f(fit.as_ref().map(|l| l.phi_gas_dividing_sys)),
                phi_liquid: f(fit.as_ref().map(|l| l.phi_liquid)),
                phi_liquid_err: f(fit.as_ref().map(|l| l.phi_liquid_err)),
                phi_liquid_dividing_sys: f(fit.as_ref().map(|l| l.phi_liquid_dividing_sys)),
                chi2_per_dof: f(fit.as_ref().map(|l| l.chi2_per_dof)),
            }
        })
        .collect()
}

/// Every small-cell curve: whether its P(v) has a loop, and P_EA on it,
/// ordered by ε, then A, then t_c (stiffest last).
pub(super) fn eps_map(eos: &[EosCurve]) -> Vec<EpsCell> {
    let mut cells: Vec<EpsCell> = eos
        .iter()
        .map(|e| {
            let m = e.maxwell.as_ref();
            EpsCell {
                restitution: e.sig.restitution,
                amplitude_d: e.sig.amplitude_d,
                contact_time_s: e.sig.contact_time_s,
                has_loop: e.has_loop(),
                p_ea_pa: m.and_then(|m| m.p_ea_pa.get()),
                p_ea_err_pa: m.and_then(|m| m.p_ea_err_pa.get()),
                no_equal_areas: e.loop_without_construction.clone(),
            }
        })
        .collect();
    cells.sort_by(|a, b| a.restitution.total_cmp(&b.restitution).then(a.amplitude_d.total_cmp(&b.amplitude_d)).then(b.contact_time_s.total_cmp(&a.contact_time_s)));
    cells
}

/// The forms of P_EA(t_c) fitted: P_EA = a + b x with x = t_c^exponent.
pub const TC_FORMS: [(&str, f64); 4] = [("t_c", 1.0), ("t_c^1.5", 1.5), ("t_c^2", 2.0), ("sqrt(t_c)", 0.5)];

/// The forms fitted through the soft series, the event engine's value and
/// the form it selects.
pub(super) struct TcForms {
    pub forms: Vec<TcForm>,
    pub event: Option<(f64, f64)>,
    pub selected: Option<String>,
}

/// Each form of [`TC_FORMS`] through the soft series at A 2.1 d, ε 0.8
/// (≥ 3 contact times, as the linear limit), and the event engine's P_EA
/// there against each t_c = 0 value. The event value selects the form that
/// agrees with it within 2σ with the smallest |z| (docs/claims.md); none
/// when no form agrees.
pub(super) fn tc_forms(eos: &[EosCurve]) -> TcForms {
    let soft = tc_points(eos, p_ea);
    let event = eos
        .iter()
        .find(|e| e.sig.event && close(e.sig.amplitude_d, 2.1) && close(e.sig.restitution, 0.8))
        .and_then(|e| e.maxwell.as_ref())
        .and_then(p_ea);
    let forms: Vec<TcForm> = if soft.len() < 3 { Vec::new() } else { TC_FORMS.iter().map(|&(name, k)| tc_form(&soft, name, k, event)).collect() };
    let selected = forms
        .iter()
        .filter_map(|f| Some((f, f.event_z?.abs())))
        .filter(|(_, z)| *z <= 2.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(f, _)| f.form.clone());
    TcForms { forms, event, selected }
}

fn tc_form(pts: &[(f64, f64, f64)], name: &str, k: f64, event: Option<(f64, f64)>) -> TcForm {
    let x: Vec<f64> = pts.iter().map(|p| p.0.powf(k)).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let s: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let w = stats::weighted_line_fit(&x, &y, &s);
    let (a, ae) = (w.map(|w| w.fit.intercept), w.map(|w| w.fit.intercept_err));
    let event_z = match (event, a, ae) {
        (Some((p, pe)), Some(a), Some(ae)) => Some((p - a) / pe.hypot(ae)),
        _ => None,
    };
    TcForm {
        form: name.into(),
        exponent: k,
        p_ea_tc0_pa: a,
        p_ea_tc0_err_pa: ae,
        chi2: w.map(|w| w.chi2_per_dof * (pts.len() as f64 - 2.0)),
        event_z,
    }
}

/// The pooled work ratio's error from the predictions' EOS errors: each
/// run's share with the pooled ratio's inverse-variance weights (the runs'
/// measured errors), summed as fully correlated errors are. None unless
/// every pooled run has it.
pub(super) fn correlated_share(work: &[super::types::WorkSlope]) -> Option<f64> {
    let pooled: Vec<(f64, f64)> = work.iter().filter(|w| w.pooled()).filter_map(|w| Some((w.ratio_err?, w.ratio_eos_err?))).collect();
    let n = work.iter().filter(|w| w.pooled()).count();
    if pooled.is_empty() || pooled.len() < n {
        return None;
    }
    let w: Vec<f64> = pooled.iter().map(|(e, _)| 1.0 / (e * e)).collect();
    Some(pooled.iter().zip(&w).map(|((_, s), w)| s * w).sum::<f64>() / w.iter().sum::<f64>())
}

#[cfg(test)]
mod tests {
    use super::super::Sig;
    use super::super::inputs::{Finite, Maxwell};
    use super::*;

    fn curve(tc: f64, event: bool, p: f64, e: f64) -> EosCurve {
        let sig = Sig { amplitude_d: 2.1, restitution: 0.8, contact_time_s: tc, length_d: 20.0, width_d: 20.0, event };
        let maxwell = Some(Maxwell { p_ea_pa: Finite(p), p_ea_err_pa: Finite(e), ..Maxwell::default() });
        EosCurve { sig, maxwell, id: format!("eos-{tc}"), monotonic: false, loop_without_construction: None }
    }

    #[test]
    fn the_event_value_selects_the_form_it_agrees_with_best() {
        // P = 16 + 3e7 t_c^2 exactly: the t_c^2 form has intercept 16 and χ² 0.
        let eos: Vec<EosCurve> = [2e-5, 3.5e-5, 7e-5].iter().map(|&t| curve(t, false, 16.0 + 3e7 * t * t, 0.02)).chain([curve(0.0, true, 16.0, 0.02)]).collect();
        let f = tc_forms(&eos);
        assert_eq!(f.forms.len(), 4);
        let sq = f.forms.iter().find(|x| x.form == "t_c^2").unwrap();
        assert!((sq.p_ea_tc0_pa.unwrap() - 16.0).abs() < 1e-9 && sq.chi2.unwrap() < 1e-12, "{sq:?}");
        assert_eq!(f.event, Some((16.0, 0.02)));
        assert_eq!(f.selected.as_deref(), Some("t_c^2"));
        // The linear form's intercept lies below 16: its z is positive.
        assert!(f.forms[0].event_z.unwrap() > 0.0);
        // Two contact times: no forms, nothing selected.
        let f = tc_forms(&eos[1..]);
        assert!(f.forms.is_empty() && f.selected.is_none());
    }

    fn run(seed: u64, p: f64, e: f64, separated: bool) -> LongRun {
        let text = format!(
            r#"{{"task": 0, "seed": {seed}, "start": "random", "length_d": 460.0, "width_d": 20.0, "restitution": 0.8, "amplitude_d": 2.4,
            "contact_time_s": 0.0, "separated": {separated}, "p_star_pa": {p}, "p_star_err_pa": {e}}}"#
        );
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn p_star_per_amplitude_uses_the_scatter_from_three_runs_and_the_largest_error_below() {
        let runs = [run(1, 17.0, 0.1, true), run(2, 17.2, 0.3, true)];
        let two: Vec<&LongRun> = runs.iter().collect();
        // Scatter 0.1 (the standard error of 17.0 and 17.2) against the
        // pooled error 1/√(1/0.01 + 1/0.09) = 0.0949: the scatter.
        let (m, e) = p_star_over_runs(&two).unwrap();
        assert!((m - 17.1).abs() < 1e-12 && (e - 0.1).abs() < 1e-12, "{m} {e}");
        // Two runs that agree within their errors: the pooled error.
        let runs = [run(1, 17.0, 0.3, true), run(2, 17.01, 0.3, true)];
        let close: Vec<&LongRun> = runs.iter().collect();
        assert!((p_star_over_runs(&close).unwrap().1 - 0.3 / 2f64.sqrt()).abs() < 1e-12);
        let runs = [run(1, 17.0, 0.1, true), run(2, 17.2, 0.3, true), run(3, 17.4, 0.1, true), run(3, 12.0, 0.1, false)];
        let rows = amplitudes(&[curve(0.0, true, 17.3, 0.05)], &runs, 460.0);
        // Not the reference drive's amplitude: the curve above is at 2.1 d.
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.amplitude_d, r.n_runs, r.n_separated, r.n_seeds, r.p_ea_pa), (2.4, 4, 3, 3, None));
        assert!((r.p_star_pa.unwrap() - 17.2).abs() < 1e-12 && (r.p_star_err_pa.unwrap() - 0.2 / 3f64.sqrt()).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn separated_runs_are_split_by_their_bed_and_each_group_gets_the_rows_estimator() {
        let lags = |task: usize, p: f64, l1: Option<f64>, l2: Option<f64>| LongRun {
            task,
            p_cell_autocorrelation_lag1: l1,
            p_cell_autocorrelation_lag2: l2,
            ..run(task as u64, p, 0.1, true)
        };
        let runs = [
            lags(1, 22.0, Some(0.4), Some(0.1)),
            lags(2, 22.2, Some(0.3), Some(0.2)),
            lags(3, 21.0, Some(0.45), Some(0.9)),
            lags(4, 21.1, Some(-0.6), Some(0.96)),
            lags(5, 21.2, None, None),
        ];
        let refs: Vec<&LongRun> = runs.iter().collect();
        let b = by_bed(&refs);
        assert_eq!((b.steady.tasks.clone(), b.bouncing.tasks.clone(), b.unknown_tasks.clone()), (vec![1, 2], vec![3, 4], vec![5]));
        assert_eq!(b.steady.p_star_pa, p_star_over_runs(&refs[..2]).map(|p| p.0));
        assert!((b.bouncing.p_star_pa.unwrap() - 21.05).abs() < 1e-12 && (b.bouncing.p_star_err_pa.unwrap() - 0.1 / 2f64.sqrt()).abs() < 1e-12, "{b:?}");
        // The row's own P* still keeps every separated run.
        let rows = amplitudes(&[], &runs, 460.0);
        assert_eq!((rows[0].n_separated, rows[0].by_bed.unknown_tasks.len()), (5, 1));
        assert!(by_bed(&[]).steady.p_star_pa.is_none());
        let text = super::super::verdicts::bed_found(&b);
        assert!(text.contains("steady P* 22.100 ± 0.100 Pa (tasks 1, 2), bouncing P* 21.050 ± 0.071 Pa (tasks 3, 4), bed unknown in tasks 5"), "{text}");
        assert_eq!(super::super::verdicts::bed_found(&by_bed(&refs[4..])), "");
    }

    fn slope(task: usize, ratio_err: f64, eos: Option<f64>, undetermined: bool) -> super::super::types::WorkSlope {
        super::super::types::WorkSlope {
            task,
            predicted: 500.0,
            measured: 400.0,
            err: 40.0,
            blocks: None,
            ratio: Some(0.8),
            ratio_err: Some(ratio_err),
            ratio_eos_err: eos,
            eos_err_undetermined: undetermined,
        }
    }

    #[test]
    fn a_run_whose_fit_range_error_is_undetermined_is_left_out_of_the_pooled_eos_error() {
        // Weights 1/0.1² and 1/0.2²: (0.05·100 + 0.1·25)/125 = 0.06.
        let both = [slope(1, 0.1, Some(0.05), false), slope(2, 0.2, Some(0.1), false)];
        assert!((correlated_share(&both).unwrap() - 0.06).abs() < 1e-12);
        let with_undetermined = [both[0].clone(), both[1].clone(), slope(3, 0.01, None, true)];
        assert!(!with_undetermined[2].pooled());
        assert_eq!(correlated_share(&with_undetermined), correlated_share(&both));
        // A run of older JSON (no EOS error at all) makes the pooled EOS error unknown.
        let with_old = [both[0].clone(), slope(4, 0.1, None, false)];
        assert_eq!(correlated_share(&with_old), None);
    }
}
