//! Tests of the claims table's verdicts and number formats.

use super::*;

fn eps(e: f64, pea: Option<f64>, ps: Option<f64>) -> RestitutionRow {
    RestitutionRow {
        restitution: e,
        contact_time_s: 7e-5,
        has_loop: pea.map(|_| true),
        eos_curve: None,
        p_ea_pa: pea,
        p_ea_err_pa: pea.map(|_| 0.1),
        p_star_pa: ps,
        p_star_err_pa: ps.map(|_| 0.1),
        p_ea_eps_0p8_same_tc_pa: None,
        p_ea_eps_0p8_same_tc_err_pa: None,
        p_ea_over_eps_0p8: None,
        p_ea_over_eps_0p8_err: None,
    }
}

#[test]
fn restitution_verdict_compares_p_star_with_p_ea_away_from_eps_0p8() {
    // ε = 0.8 alone, or ε ≠ 0.8 without a long cell: nothing tested.
    assert!(eps_verdict(&[eps(0.8, Some(17.0), Some(17.0)), eps(0.65, Some(6.0), None)]).starts_with("not tested yet"));
    // Within 2σ (0.1 √2 each): confirmed, with the z of each ε.
    let v = eps_verdict(&[eps(0.65, Some(6.0), Some(6.2)), eps(0.95, Some(30.0), Some(29.9))]);
    assert!(v.starts_with("P* agrees") && v.contains("ε 0.65: +1.4σ") && v.contains("ε 0.95: -0.7σ"), "{v}");
    // One ε far off.
    assert!(eps_verdict(&[eps(0.65, Some(6.0), Some(7.0))]).starts_with("P* differs"));
    // A curve without a loop refutes the claim at that ε.
    let flat = RestitutionRow { has_loop: Some(false), contact_time_s: 3.5e-5, ..eps(0.95, None, None) };
    let v = eps_verdict(&[eps(0.65, Some(6.0), None), flat]);
    assert!(v.starts_with("not reproduced at A = 2.1 d, ε 0.95 (t_c 3.5e-5 s)") && v.contains("monotonic"), "{v}");
}

fn row(l: f64, phi: f64, p: f64, e: f64) -> SizeRow {
    SizeRow { length_d: Some(l), phi_mean: Some(phi), p_pa: Some(p), p_err_pa: Some(e), rel_to_largest: None, rel_to_largest_err: None, n_runs: None, n_separated: None, x_contrast: None }
}

#[test]
fn size_verdict_counts_only_changes_past_twice_their_error() {
    let sizes = [
        // Towards the tie line (17 Pa): 14 -> 16.9.
        row(40.0, 0.0501, 14.0, 0.1),
        row(160.0, 0.0499, 16.9, 0.1),
        // Unchanged within 2 sigma.
        row(40.0, 0.07, 12.6, 0.1),
        row(160.0, 0.07, 12.8, 0.1),
        // Away.
        row(40.0, 0.03, 18.0, 0.05),
        row(160.0, 0.03, 19.0, 0.05),
        // One length only: not tested.
        row(40.0, 0.09, 12.0, 0.1),
    ];
    let v = size_verdict(&sizes, Some(17.0));
    assert!(v.starts_with("towards the tie line at 1 of 3 densities, unchanged (within 2σ) at 1, away at 1"), "{v}");
    assert!(v.contains("φ̄ 0.050: the distance from P_EA 3.00 → 0.10 Pa from L 40 to 160 d"), "{v}");
    assert!(size_verdict(&sizes, None).contains("no P_EA"));
    assert!(size_verdict(&sizes[6..], Some(17.0)).contains("no density at two lengths"));
}

#[test]
fn numbers_are_quoted_as_the_json_writes_them() {
    assert_eq!(js(&2.0_f64), "2.0");
    assert_eq!(js(&2.1_f64), "2.1");
    assert_eq!(js(&None::<f64>), "null");
    assert_eq!(pm(Some(1.23456), Some(0.01), 3), "1.235 ± 0.010");
    assert_eq!(pm(Some(1.0), None, 1), "1.0");
    assert_eq!(pm_both(Some(1.0), None, 1), "—");
}

#[test]
fn every_row_of_the_committed_reproductions_has_four_cells() {
    // A '|' inside a cell would end it: the rows must say |x| in words.
    for (name, text) in [
        ("standard", include_str!("../../../../reproduction/standard/summary.json")),
        ("paper-amplitudes", include_str!("../../../../reproduction/paper-amplitudes/summary.json")),
    ] {
        let s: Summary = serde_json::from_str(text).unwrap();
        for line in claims_markdown(&s, name).lines().skip(2) {
            assert_eq!(line.matches('|').count(), 5, "{name}: {line}");
        }
    }
}

#[test]
fn a_long_cell_at_a_second_contact_time_is_judged_in_the_p_star_row_only() {
    let mut s: Summary = serde_json::from_str(include_str!("../../../../reproduction/paper-amplitudes/summary.json")).unwrap();
    let before = claims_markdown(&s, "paper-amplitudes");
    // A soft copy of task 595: same cell, t_c 2e-5 s.
    let mut soft = s.long_runs.iter().find(|r| r.task == 595).unwrap().clone();
    (soft.task, soft.contact_time_s) = (781, 2e-5);
    s.long_runs.push(soft);
    let after = claims_markdown(&s, "paper-amplitudes");
    let row = |text: &str, claim: &str| text.lines().find(|l| l.starts_with(&format!("| {claim}"))).unwrap().to_string();
    let p = row(&after, "P_EA predicts");
    // The amplitude rows are the summary's (built with it); the scope and
    // the per-run list are this row's own.
    assert!(p.contains("t_c 0 (event), 2e-5 s") && p.contains("task 781 (A 2.1 d"), "{p}");
    for claim in ["Binodals", "Lever rule", "Pressure fluctuations", "Work model"] {
        assert_eq!(row(&after, claim), row(&before, claim), "{claim}: the soft cell joined the event cells' row");
    }
}
