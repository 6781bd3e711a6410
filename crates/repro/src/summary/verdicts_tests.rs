//! The verdict rules of docs/claims.md on known inputs.

use super::*;

fn amp(a: f64, p_star: f64, err: f64, p_ea: f64, ea_err: f64, runs: usize, seeds: usize) -> AmplitudeRow {
    AmplitudeRow {
        amplitude_d: a,
        contact_time_s: 0.0,
        p_star_pa: Some(p_star),
        p_star_err_pa: Some(err),
        p_ea_pa: Some(p_ea),
        p_ea_err_pa: Some(ea_err),
        n_runs: runs,
        n_separated: runs,
        n_seeds: seeds,
        by_bed: super::super::types::BedSplit::default(),
    }
}

#[test]
fn p_star_is_judged_per_amplitude_against_three_percent_at_two_sigma() {
    // +0.2 ± 0.2 %: inside ±3 % at 2σ, deviation not resolved.
    let v = p_star_verdict(&[amp(2.1, 16.673, 0.012, 16.638, 0.033, 1, 1)]);
    assert!(v.starts_with("confirmed at A 2.1 d (1 run, 1 seed): +0.21 ± 0.21 %, deviation within 2σ of 0"), "{v}");
    // −2.0 ± 1.0 %: the 2σ interval reaches −4 %: undecided.
    let v = p_star_verdict(&[amp(2.4, 98.0, 1.0, 100.0, 0.0, 2, 1)]);
    assert!(v.starts_with("undecided at A 2.4 d (2 runs, 1 seed): -2.00 ± 1.00 %"), "{v}");
    // −6 ± 1 %: beyond 3 % by more than 2σ; "refuted" only with 3 seeds.
    let v = p_star_verdict(&[amp(2.8, 94.0, 1.0, 100.0, 0.0, 2, 2), amp(2.8, 94.0, 1.0, 100.0, 0.0, 3, 3)]);
    assert!(v.starts_with("not reproduced at A 2.8 d (2 runs, 2 seeds): -6.00 ± 1.00 %") && v.contains("; refuted at A 2.8 d (3 runs, 3 seeds)"), "{v}");
    // +1.0 ± 0.2 %: confirmed, and the deviation is resolved.
    assert!(p_star_verdict(&[amp(2.4, 101.0, 0.2, 100.0, 0.0, 3, 3)]).contains("+1.00 ± 0.20 %, deviation resolved"));
    let none = AmplitudeRow { p_star_pa: None, ..amp(2.4, 0.0, 0.0, 100.0, 1.0, 1, 1) };
    assert!(p_star_verdict(&[none]).starts_with("untested at A 2.4 d"));
    assert!(p_star_verdict(&[]).starts_with("untested"));
    // A long cell at a second contact time: each clause names its t_c.
    let soft = AmplitudeRow { contact_time_s: 2e-5, ..amp(2.1, 16.9, 0.02, 16.79, 0.05, 1, 1) };
    let v = p_star_verdict(&[amp(2.1, 16.673, 0.012, 16.638, 0.033, 3, 3), soft]);
    assert!(v.starts_with("confirmed at A 2.1 d, t_c 0 (event) s (3 runs, 3 seeds)") && v.contains("; confirmed at A 2.1 d, t_c 2e-5 s (1 run, 1 seed)"), "{v}");
}

fn run(task: usize, seed: u64, a: f64, phi_g: (f64, f64), phi_l: (f64, f64), liquid_flat: bool) -> LongRun {
    let text = format!(
        r#"{{"task": {task}, "seed": {seed}, "start": "random", "length_d": 460.0, "width_d": 20.0, "restitution": 0.8, "amplitude_d": {a},
        "contact_time_s": 0.0, "separated": true, "p_star_pa": 17.0, "p_star_err_pa": 0.01,
        "phi_gas": {}, "phi_gas_err": {}, "phi_liquid": {}, "phi_liquid_err": {}, "gas_thermal_plateau": true, "liquid_thermal_plateau": {liquid_flat},
        "p_liquid_minus_gas_pa": -0.034, "p_liquid_minus_gas_err_pa": 0.011}}"#,
        phi_g.0, phi_g.1, phi_l.0, phi_l.1
    );
    serde_json::from_str(&text).unwrap()
}

fn point(a: f64, g: f64, l: f64) -> PhasePoint {
    let text = format!(r#"{{"amplitude_d": {a}, "phi_gas": {g}, "phi_gas_err": 0.0002, "phi_liquid": {l}, "phi_liquid_err": 0.002}}"#);
    serde_json::from_str(&text).unwrap()
}

#[test]
fn pooled_plateaus_scale_their_error_by_the_scatter() {
    // Two values 4σ apart (each σ 0.001): χ²/dof 8, the error × √8.
    let (m, e) = pooled(&[(0.100, 0.001), (0.104, 0.001)]).unwrap();
    assert!((m - 0.102).abs() < 1e-12 && (e - 0.001 / 2f64.sqrt() * 8f64.sqrt()).abs() < 1e-12, "{m} {e}");
    // Agreeing values: never scaled down.
    let (_, e) = pooled(&[(0.100, 0.001), (0.1001, 0.001)]).unwrap();
    assert!((e - 0.001 / 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn binodals_are_judged_per_amplitude_with_the_runs_that_reached_a_flat_bulk() {
    let runs = [
        run(1, 2, 2.1, (0.0159, 0.0001), (0.2066, 0.0005), false),
        run(3, 2, 2.4, (0.0198, 0.0001), (0.2138, 0.0004), true),
        run(4, 3, 2.4, (0.0200, 0.0003), (0.2130, 0.0010), true),
    ];
    let refs: Vec<&LongRun> = runs.iter().collect();
    let (scope, found, verdict) = binodal_row(&[point(2.1, 0.0155, 0.201), point(2.4, 0.0192, 0.213)], &refs);
    assert!(scope.contains("A 2.1, 2.4 d") && scope.contains("3 run(s), 2 seed(s)"), "{scope}");
    // A 2.1: φ_g +1.9 σ (0.0159 − 0.0155 over √(0.0001² + 0.0002²)); its liquid had no flat bulk.
    assert!(verdict.contains("φ_g confirmed at A 2.1 d (1 run, 1 seed)"), "{verdict}");
    assert!(verdict.contains("φ_l untested at A 2.1 d: no run's phase reached a flat temperature"), "{verdict}");
    assert!(found.contains("φ_l at A 2.1 d: —, no flat bulk in task(s) 1"), "{found}");
    // A 2.4: the gas pooled to ≈ 0.0198, 0.0006 above 0.0192 at σ ≈ 0.0002: > 2σ on 2 seeds.
    assert!(verdict.contains("φ_g not reproduced at A 2.4 d (2 runs, 2 seeds)"), "{verdict}");
    assert!(verdict.contains("φ_l confirmed at A 2.4 d (2 runs, 2 seeds)"), "{verdict}");
}

fn cell(e: f64, a: f64, has_loop: Option<bool>) -> EpsCell {
    EpsCell { restitution: e, amplitude_d: a, contact_time_s: 0.0, has_loop, p_ea_pa: has_loop.filter(|l| *l).map(|_| 9.04), p_ea_err_pa: has_loop.filter(|l| *l).map(|_| 0.34), no_equal_areas: None }
}

#[test]
fn the_eps_map_names_where_the_claim_is_not_reproduced_and_where_it_is_untested() {
    let cells = [cell(0.65, 2.1, Some(true)), cell(0.65, 2.8, Some(true)), cell(0.8, 2.1, Some(true)), cell(0.95, 2.1, Some(false)), cell(0.95, 2.8, Some(false)), cell(0.9, 3.5, None)];
    let v = eps_map_verdict(&cells, &eps_p_star(&[], &cells));
    assert_eq!(
        v,
        "not reproduced at ε 0.95 (A 2.1, 2.8 d): P(v) monotonic, no phase separation there; loop at ε 0.65 (A 2.1, 2.8 d); P* untested there (no long cell at ε ≠ 0.8); untested at ε 0.9 (A 3.5 d): curves incomplete"
    );
    assert!(eps_map_scope(&cells).starts_with("small cells; A 2.1, 2.8, 3.5 d; ε 0.65, 0.8, 0.9, 0.95"));
    assert!(eps_map_found(&cells).starts_with("ε 0.65: A 2.1 d loop, P_EA 9.04 ± 0.34 Pa, A 2.8 d loop"));
    assert!(eps_map_verdict(&[cell(0.8, 2.1, Some(true))], "").starts_with("untested"));
}

/// A whole curve with a loop whose tie line ends outside the sampled
/// densities is a loop without P_EA, not an incomplete curve.
#[test]
fn a_loop_without_equal_areas_is_named_as_such() {
    let why = "no equal areas: no balancing pressure inside the sampled range".to_string();
    let open = EpsCell { p_ea_pa: None, p_ea_err_pa: None, no_equal_areas: Some(why), ..cell(0.7, 2.8, Some(true)) };
    let cells = [cell(0.7, 2.1, Some(true)), open];
    let found = eps_map_found(&cells);
    assert_eq!(found, "ε 0.7: A 2.1 d loop, P_EA 9.04 ± 0.34 Pa, A 2.8 d loop, no equal areas: no balancing pressure inside the sampled range");
    let v = eps_map_verdict(&cells, &eps_p_star(&[], &cells));
    assert!(v.starts_with("loop at ε 0.7 (A 2.1, 2.8 d)") && !v.contains("incomplete"), "{v}");
}

#[test]
fn one_estimator_each_for_the_correlation_and_the_work_model() {
    assert!(correlation_verdict(Some(6.4e-7)).starts_with("confirmed"));
    assert!(correlation_verdict(Some(0.2)).starts_with("not shown: combined zero-lag p = 0.200"));
    assert!(correlation_verdict(None).starts_with("untested"));
    // 0.66 ± 0.04: [0.58, 0.74] excludes 1.
    let v = work_verdict(Some(0.66), Some(0.04), None, 3, 3);
    assert!(v.starts_with("refuted (3 runs, 3 seeds): measured/predicted 0.66 ± 0.04, 95 % interval [0.58, 0.74] excludes 1"), "{v}");
    // From fewer seeds than the paper's error bars rest on: not "refuted".
    let v = work_verdict(Some(0.66), Some(0.04), None, 2, 1);
    assert!(v.starts_with("not reproduced (2 runs, 1 seed): "), "{v}");
    assert!(work_verdict(Some(0.9), Some(0.1), None, 1, 1).starts_with("confirmed (1 run, 1 seed)"));
    assert!(work_verdict(None, Some(0.1), None, 0, 0).starts_with("untested"));
    // The prediction's EOS error widens the interval: 0.77 ± 0.08 ± 0.10
    // reaches 1.
    let v = work_verdict(Some(0.77), Some(0.08), Some(0.10), 4, 2);
    assert_eq!(v, "confirmed (4 runs, 2 seeds): measured/predicted 0.77 ± 0.08 (measured) ± 0.10 (EOS), 95 % interval [0.52, 1.02] contains 1");
}

#[test]
fn the_pressure_balance_states_its_size_against_p_star() {
    let r = run(1, 2, 2.1, (0.0159, 0.0001), (0.2066, 0.0005), true);
    assert_eq!(balance_found(&r), "task 1 (A 2.1 d, φ̄ NaN): -0.034 ± 0.011 Pa (-0.20 % of P*)");
}

#[test]
fn the_pressure_balance_is_untested_without_an_error_and_refuted_only_from_three_seeds() {
    let short = LongRun { p_liquid_minus_gas_err_pa: None, ..run(2, 1, 2.1, (0.02, 0.001), (0.2, 0.001), true) };
    assert_eq!(balance_verdict(&[&short]), "untested: no run has an error (fewer than four blocks as long as the breathing period and 2τ)");
    // A run without an error prints its value and why, never "± NaN".
    let f = balance_found(&LongRun { breathing_period_s: Some(2.797), ..short.clone() });
    assert!(f.starts_with("task 2 (A 2.1 d, φ̄ NaN): -0.034 Pa (no error: fewer than four blocks as long as the breathing period and 2τ, 2.80 s)"), "{f}");
    assert!(!f.contains("NaN Pa"), "{f}");
    let bb = |periods, rms_pa, corr_liquid_gas| granlog_analysis::analysis::breathing::BalanceBlocks { periods, blocks: 2, p_liquid_minus_gas_pa: -0.9, p_liquid_minus_gas_err_pa: f64::NAN, rms_pa, corr_liquid_gas };
    let f = balance_found(&LongRun { p_liquid_minus_gas_blocks: vec![bb(1, 1.81, -0.27), bb(20, 1.167, f64::NAN), bb(60, f64::NAN, f64::NAN)], ..short.clone() });
    assert!(f.ends_with("; 1-period RMS 1.810 Pa, corr(P_l, P_g) -0.27, 20-period RMS 1.167 Pa, corr(P_l, P_g) — (fewer than 3 blocks), 60-period: no block"), "{f}");
    // -0.034 ± 0.011 Pa is resolved: > 2σ from 0.
    let one = run(1, 1, 2.1, (0.02, 0.001), (0.2, 0.001), true);
    let v = balance_verdict(&[&one, &short]);
    assert!(v.starts_with("not reproduced in 1 of 1 tested runs (1 run, 1 seed; > 2σ from 0 at 60-period blocks); untested in 1 (no error: fewer than four blocks as long as the breathing period and 2τ); the difference is at most 0.20 % of P*"), "{v}");
    let three: Vec<LongRun> = (1..=3).map(|s| run(s as usize, s, 2.1, (0.02, 0.001), (0.2, 0.001), true)).collect();
    assert!(balance_verdict(&three.iter().collect::<Vec<_>>()).starts_with("refuted in 3 of 3 tested runs (3 runs, 3 seeds;"));
    let within = LongRun { p_liquid_minus_gas_err_pa: Some(0.02), ..one };
    assert!(balance_verdict(&[&within]).starts_with("confirmed at 60-period blocks in all 1 tested runs"));
}

#[test]
fn the_lever_terms_sum_to_the_runs_departure_from_the_lever_rule() {
    let r = LongRun {
        liquid_fraction: Some(0.3023),
        liquid_fraction_lever: Some(0.2795),
        liquid_fraction_shortfall_liquid: Some(0.0335),
        liquid_fraction_shortfall_gas: Some(-0.0107),
        liquid_fraction_dividing_sys: Some(0.0108),
        ..run(598, 2, 2.4, (0.02, 0.0003), (0.18, 0.007), false)
    };
    let t = lever_terms(&[&r]);
    assert!(t.contains("task 598 (A 2.4 d, φ̄ NaN): f_l 0.3023 − lever 0.2795 = +0.0228, liquid term +0.0335, gas term -0.0107; dividing surface ± 0.0108"), "{t}");
    // Runs whose JSON predates the fields: nothing printed.
    assert_eq!(lever_terms(&[&run(1, 2, 2.1, (0.0159, 0.0001), (0.2066, 0.0005), true)]), "");
}

#[test]
fn the_correlation_row_prints_each_runs_zero_lag_test_and_coherence() {
    let r = TaskPValue { task: 595, p_value: 0.054, zero_lag_p_value: Some(0.003), correlation_zero_lag: Some(-0.447), coherence_low: Some(0.18), coherence_low_p_value: Some(0.417) };
    assert_eq!(correlation_runs_found(&[r]), "; per run: task 595: C(0) -0.45 (one-sided p 0.003), low-frequency coherence 0.18 (p 0.417)");
    let old = TaskPValue { task: 1, p_value: 0.2, zero_lag_p_value: None, correlation_zero_lag: None, coherence_low: None, coherence_low_p_value: None };
    assert_eq!(correlation_runs_found(&[old]), "");
}

#[test]
fn p_star_away_from_eps_0p8_is_read_against_the_maps_p_ea_at_the_same_drive() {
    let cells = [cell(0.65, 2.8, Some(true))];
    let mut a = run(806, 1, 2.8, (0.0146, 0.0001), (0.2, 0.001), true);
    a.restitution = 0.65;
    a.p_star_pa = Some(9.5);
    a.p_star_err_pa = Some(0.1);
    let b = LongRun { task: 807, seed: 2, separated: false, ..a.clone() };
    // One separated run: 9.5 ± 0.1 against 9.04 ± 0.34 is +1.3 σ.
    let v = eps_p_star(&[a.clone(), b.clone()], &cells);
    assert_eq!(v, "confirmed at ε 0.65, A 2.8 d, t_c 0 (event) s (1 run, 1 seed): P* 9.500 ± 0.100 against P_EA 9.040 ± 0.340 Pa, +1.3 σ");
    let none = LongRun { task: 806, separated: false, ..a };
    assert_eq!(eps_p_star(&[none, b], &cells), "no long cell separated at ε 0.65, A 2.8 d, t_c 0 (event) s (task(s) 806, 807)");
}

fn size(l: f64, phi: f64, p: f64, e: f64) -> SizeRow {
    SizeRow { length_d: Some(l), phi_mean: Some(phi), p_pa: Some(p), p_err_pa: Some(e), rel_to_largest: None, rel_to_largest_err: None, n_runs: None, n_separated: None, x_contrast: None }
}

#[test]
fn the_small_cell_size_row_compares_20_with_40_d_at_each_density() {
    // 16.22 ± 0.07 against 16.19 ± 0.06: −0.18 ± 0.57 %; 13.05 against 12.50: −4.2 %, far beyond 2σ.
    let rows = [size(20.0, 0.015, 16.22, 0.07), size(40.0, 0.015, 16.19, 0.06), size(120.0, 0.015, 16.0, 0.1), size(20.0, 0.055, 13.05, 0.05), size(40.0, 0.055, 12.50, 0.03), size(20.0, 0.15, 14.1, 0.03)];
    let (scope, found, verdict) = small_size_row(&rows).unwrap();
    assert_eq!(scope, "small cells 20 d and 40 d long; φ̄ 0.015, 0.055");
    assert!(found.starts_with("φ̄ 0.015: -0.18 ± 0.57 %; φ̄ 0.055: -4.21 ±"), "{found}");
    assert_eq!(verdict, "P changes with length at 1 of 2 densities (> 2σ; largest 4.21 %)");
    assert!(small_size_row(&rows[..3]).unwrap().2.starts_with("confirmed at all 1 densities"));
    assert!(small_size_row(&rows[5..]).is_none());
}

#[test]
fn size_cells_say_whether_they_separated() {
    let flat = SizeRow { n_runs: Some(2), n_separated: Some(0), x_contrast: Some(1.07), ..size(40.0, 0.04, 16.19, 0.07) };
    assert_eq!(size_class(&flat), " (homogeneous: x-contrast ≤ 1.07, 2 runs)");
    let slab = SizeRow { n_runs: Some(2), n_separated: Some(1), x_contrast: Some(12.3), ..size(120.0, 0.04, 15.0, 0.1) };
    assert_eq!(size_class(&slab), " (separated in 1 of 2 runs: x-contrast up to 12.30)");
    assert_eq!(size_class(&size(40.0, 0.04, 16.19, 0.07)), "");
}

#[test]
fn the_lever_rule_is_judged_per_amplitude_from_three_densities_and_four_runs() {
    let lever = |runs, densities, chi: Option<f64>, g: f64, l: f64| LeverAmplitude {
        amplitude_d: 2.1,
        n_runs: runs,
        n_seeds: 3,
        n_densities: densities,
        phi_gas: Some(g),
        phi_gas_err: Some(0.0003),
        phi_gas_dividing_sys: Some(0.0004),
        phi_liquid: Some(l),
        phi_liquid_err: Some(0.003),
        phi_liquid_dividing_sys: Some(0.004),
        chi2_per_dof: chi,
    };
    let ea = point(2.1, 0.0155, 0.201);
    // Three seeds at one φ̄ are one point on f_l(φ̄).
    assert_eq!(lever_verdict_at(&lever(3, 1, None, 0.0155, 0.201), Some(&ea)), "untested at A 2.1 d: separated cells at 1 mean density, a line needs 3");
    // Three densities, three runs: χ² has one degree of freedom.
    assert!(lever_verdict_at(&lever(3, 3, Some(0.5), 0.0155, 0.201), Some(&ea)).contains("leave χ² 1 degree(s) of freedom"));
    // The end point's error is its fit error ⊕ dividing surface ⊕ equal areas':
    // (0.0165 − 0.0155)/√(0.0003² + 0.0004² + 0.0002²) = +1.9σ, within 2σ.
    let v = lever_verdict_at(&lever(9, 3, Some(1.2), 0.0165, 0.205), Some(&ea));
    assert_eq!(v, "confirmed at A 2.1 d (9 runs, 3 seeds): linear (χ²/dof 1.20 ≤ 2), end points against equal areas φ_g +1.9 σ, φ_l +0.7 σ");
    // Without the dividing surface the same end point is 2.8σ off.
    let v = lever_verdict_at(&LeverAmplitude { phi_gas_dividing_sys: None, ..lever(9, 3, Some(1.2), 0.0165, 0.205) }, Some(&ea));
    assert!(v.starts_with("refuted at A 2.1 d (9 runs, 3 seeds): linear (χ²/dof 1.20 ≤ 2), but end points against equal areas φ_g +2.8 σ"), "{v}");
    let v = lever_verdict_at(&LeverAmplitude { n_seeds: 2, ..lever(5, 3, Some(3.5), 0.0155, 0.201) }, Some(&ea));
    assert!(v.starts_with("not reproduced at A 2.1 d (5 runs, 2 seeds): not linear (χ²/dof 3.50 > 2)"), "{v}");
}

#[test]
fn the_lever_pools_every_start_at_one_amplitude_and_counts_densities() {
    // The lever line f_l = (φ̄ − 0.016)/(0.2 − 0.016) at A 2.1 d, the two
    // seeds at the middle density ±0.001 about it; the equimolar f_l 0.01
    // above it, which moves φ_g by 0.01 × 0.184; one A 2.4 d run; a soft
    // run at a second contact time and an ε 0.65 run that must not join.
    let f = |phi: f64| (phi - 0.016) / (0.2 - 0.016);
    let at = |task, seed, a: f64, phi: f64, tc: f64, e: f64| LongRun {
        phi_mean: Some(phi),
        liquid_fraction: Some(f(phi) + if task == 595 { 0.001 } else if task == 604 { -0.001 } else { 0.0 }),
        liquid_fraction_err: Some(0.001),
        liquid_fraction_equimolar: Some(f(phi) + 0.01),
        contact_time_s: tc,
        restitution: e,
        ..run(task, seed, a, (0.016, 0.0001), (0.2, 0.001), true)
    };
    let runs = [
        at(594, 1, 2.1, 0.035, 0.0, 0.8),
        at(595, 2, 2.1, 0.05, 0.0, 0.8),
        at(604, 1, 2.1, 0.05, 0.0, 0.8),
        at(596, 2, 2.1, 0.065, 0.0, 0.8),
        at(597, 2, 2.4, 0.045, 0.0, 0.8),
        at(781, 2, 2.1, 0.08, 2e-5, 0.8),
        at(806, 1, 2.1, 0.08, 0.0, 0.65),
    ];
    let l = super::super::paper::levers(&runs, 460.0, 0.0);
    assert_eq!(l.len(), 2);
    assert_eq!((l[0].amplitude_d, l[0].n_runs, l[0].n_seeds, l[0].n_densities), (2.1, 4, 2, 3));
    assert!((l[0].phi_gas.unwrap() - 0.016).abs() < 1e-9 && (l[0].phi_liquid.unwrap() - 0.2).abs() < 1e-9, "{:?}", l[0]);
    assert!((l[0].phi_gas_dividing_sys.unwrap() - 0.00184).abs() < 1e-9, "{:?}", l[0]);
    assert!((l[0].phi_liquid_dividing_sys.unwrap() - 0.00184).abs() < 1e-9, "{:?}", l[0]);
    assert_eq!((l[1].n_runs, l[1].n_densities, l[1].phi_gas), (1, 1, None));
}

#[test]
fn each_runs_p_star_clause_prints_its_period_lag_autocorrelations_where_it_has_them() {
    let bouncing = LongRun { p_cell_autocorrelation_lag1: Some(0.46), p_cell_autocorrelation_lag2: Some(0.91), ..run(599, 2, 2.4, (0.02, 0.001), (0.2, 0.001), false) };
    let older = run(598, 2, 2.4, (0.02, 0.001), (0.2, 0.001), false);
    let found = p_star_runs_found(&[&bouncing, &older]);
    assert!(found.contains("task 599 (A 2.4 d, φ̄ NaN, random): P* 17.000 ± 0.010 Pa, P's autocorrelation at 1 and 2 periods +0.46, +0.91"), "{found}");
    // A run analysed before the keys (its log gone): no clause, not zeros.
    assert!(found.ends_with("task 598 (A 2.4 d, φ̄ NaN, random): P* 17.000 ± 0.010 Pa"), "{found}");
}
