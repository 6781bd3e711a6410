//! Long cells with any number of interfaces, on synthetic logs with known
//! domains: liquid–gas (G-L), liquid–gas–liquid (L-G-L), gas–liquid–gas
//! (G-L-G), homogeneous, noisy, and a cell whose two liquid slabs merge.

use granlog_analysis::analysis::coexistence::{Coexistence, coexistence};
use granlog_analysis::analysis::long::{CountChange, LongOptions, read_long};
use std::path::Path;

mod common;
use common::synthetic::{hashed_normal as noise, D, Detail, P_STAR, PHI_G, PHI_L, Profile, Synthetic, WIDTH_D, WINDOW, write_long};

const LENGTH: f64 = 200.0;

fn opts() -> LongOptions {
    LongOptions { skip: Some(0.0), ..LongOptions::default() }
}

/// Liquid where `liquid(x)` is 1, gas where 0, tanh-smooth at each edge.
fn slab(x: f64, edges: &[(f64, f64)]) -> f64 {
    // Each (a, b) is a liquid stretch; its edges are tanh steps of width WIDTH_D.
    let l: f64 = edges.iter().map(|&(a, b)| 0.5 * (((x - a) / WIDTH_D).tanh() - ((x - b) / WIDTH_D).tanh())).sum();
    PHI_G + (PHI_L - PHI_G) * l.clamp(0.0, 1.0)
}


fn run(dir: &Path, name: &str, windows: usize, profile: Profile, o: &LongOptions) -> Coexistence {
    let path = dir.join(name);
    // The mean density follows from the profile; the signal's x0 is unused with a profile.
    let s = Synthetic { length_d: LENGTH, phi_mean: 0.08, windows, signal: Box::new(|_| (100.0, P_STAR)), profile: Some(profile), detail: Detail::Full };
    write_long(&path, &s);
    let c = coexistence(&read_long(&path, o).unwrap(), 5.0);
    eprintln!("{name}: {} | {} | domains {:?}", c.geometry, c.classification_reason, c.domains.iter().map(|d| (d.from_m / D, d.to_m / D, d.phi_plateau.value)).collect::<Vec<_>>());
    c
}

/// Plateau within its stated error (2σ and the region systematic) of the truth, or within `floor`.
fn within(e: granlog_analysis::analysis::coexistence::Estimate, sys: f64, truth: f64, floor: f64) -> bool {
    let s = if sys.is_finite() { sys } else { 0.0 };
    (e.value - truth).abs() <= (2.0 * (e.err.powi(2) + s * s).sqrt()).max(floor)
}

#[test]
fn one_interface_is_g_l() {
    let dir = tempfile::tempdir().unwrap();
    let c = run(dir.path(), "gl.mcap", 40, Box::new(|_, x| slab(x, &[(-100.0, 70.0)])), &opts());
    assert!(c.separated && c.n_interfaces == 1 && c.geometry == "G-L", "{}", c.classification_reason);
    assert!((c.interface_mean_m / D - 70.0).abs() < 0.05);
    assert!((c.f_liquid.value - 0.35).abs() < 1e-3);
}

#[test]
fn liquid_at_both_walls_is_l_g_l() {
    let dir = tempfile::tempdir().unwrap();
    let c = run(dir.path(), "lgl.mcap", 40, Box::new(|_, x| slab(x, &[(-100.0, 40.0), (150.0, 300.0)])), &opts());
    assert!(c.separated && c.n_interfaces == 2 && c.geometry == "L-G-L", "{}", c.classification_reason);
    assert_eq!(c.n_interfaces_windows, vec![0, 0, 40]);
    assert_eq!(c.domains.len(), 3);
    assert!((c.domains[0].to_m / D - 40.0).abs() < 0.05 && (c.domains[2].from_m / D - 150.0).abs() < 0.05);
    // The 110 d gas has a flat temperature, the 40 d and 50 d liquids are read by the margin.
    assert!(c.gas_thermal_plateau, "{:?}", c.bulk.gas);
    assert!(within(c.phi_gas_plateau, c.phi_gas_plateau_sys, PHI_G, 1e-3 * PHI_G), "gas {:?}", c.phi_gas_plateau);
    assert!((c.phi_liquid_plateau.value / PHI_L - 1.0).abs() < 0.01, "liquid {:?}", c.phi_liquid_plateau);
    assert!((c.p_star.value - P_STAR).abs() < 1e-9);
    // f_l sums both liquids: (40 + 50) / 200; a symmetric tanh puts the equimolar surface at its midpoint.
    assert!((c.f_liquid.value - 0.45).abs() < 1e-3, "{:?}", c.f_liquid);
    assert!(c.f_liquid_dividing_sys < 2e-3, "{}", c.f_liquid_dividing_sys);
}

#[test]
fn a_liquid_slab_in_the_middle_is_g_l_g() {
    let dir = tempfile::tempdir().unwrap();
    let c = run(dir.path(), "glg.mcap", 40, Box::new(|_, x| slab(x, &[(50.0, 150.0)])), &opts());
    assert!(c.separated && c.n_interfaces == 2 && c.geometry == "G-L-G", "{}", c.classification_reason);
    assert!((c.domains[1].from_m / D - 50.0).abs() < 0.05 && (c.domains[1].to_m / D - 150.0).abs() < 0.05);
    assert!((c.f_liquid.value - 0.5).abs() < 1e-3);
    // The 100 d liquid between two interfaces reaches a plateau (its two halves count together).
    assert!(c.liquid_thermal_plateau, "{:?}", c.bulk.liquid);
    assert!(within(c.phi_liquid_plateau, c.phi_liquid_plateau_sys, PHI_L, 1e-3 * PHI_L), "{:?}", c.phi_liquid_plateau);
}

#[test]
fn a_uniform_noisy_cell_is_homogeneous() {
    let dir = tempfile::tempdir().unwrap();
    let c = run(dir.path(), "flat.mcap", 40, Box::new(|k, x| 0.08 * (1.0 + 0.1 * noise(3, k, x))), &LongOptions { keep_without_interface: true, ..opts() });
    assert!(!c.separated && c.n_interfaces == 0 && c.geometry == "homogeneous", "{}", c.classification_reason);
}

/// Per-bin noise of 25 % per 1 d bin and window (the gas of a 10 d × 16.4 d
/// cell has ~10 particles per bin), and each window's interfaces jittering
/// by ±2 d: every window still has two interfaces, and the plateaus lie
/// within their stated errors.
#[test]
fn noisy_l_g_l_is_measured_within_its_errors() {
    let dir = tempfile::tempdir().unwrap();
    let profile = |k: usize, x: f64| {
        let j = 2.0 * (k as f64 * 0.9).sin();
        slab(x, &[(-100.0, 40.0 + j), (150.0 - j, 300.0)]) * (1.0 + 0.25 * noise(9, k, x))
    };
    let c = run(dir.path(), "noisy.mcap", 120, Box::new(profile), &opts());
    assert!(c.separated && c.geometry == "L-G-L", "{}", c.classification_reason);
    assert!(c.geometry_fraction >= 0.95, "{:?}", c.n_interfaces_windows);
    assert!(within(c.phi_gas_plateau, c.phi_gas_plateau_sys, PHI_G, 0.0), "gas {:?} sys {}", c.phi_gas_plateau, c.phi_gas_plateau_sys);
    assert!((c.phi_liquid_plateau.value / PHI_L - 1.0).abs() < 0.015, "liquid {:?}", c.phi_liquid_plateau);
    assert!((c.f_liquid.value - 0.45).abs() < 3.0 * c.f_liquid.err.max(1e-3), "{:?}", c.f_liquid);
    // The shortfall's two terms sum to f_l minus the run's own lever value.
    let sum = c.f_shortfall_liquid + c.f_shortfall_gas;
    assert!((sum - (c.f_liquid.value - c.f_liquid_lever)).abs() < 1e-12, "{sum} against {}", c.f_liquid.value - c.f_liquid_lever);
}

/// 120 windows of a cell whose two liquid slabs (L-G-L) merge after
/// `merge_at` windows into one liquid at the low-x wall holding the same
/// liquid, with its one dated change.
fn merging(dir: &Path, name: &str, merge_at: usize, o: &LongOptions) -> (Coexistence, CountChange) {
    let profile = move |k: usize, x: f64| if k < merge_at { slab(x, &[(-100.0, 40.0), (150.0, 300.0)]) } else { slab(x, &[(-100.0, 90.0)]) };
    let c = run(dir, name, 120, Box::new(profile), o);
    assert_eq!(c.interface_changes.len(), 1, "{:?}", c.interface_changes);
    let ch = c.interface_changes[0];
    assert!(ch.from == 2 && ch.to == 1 && (ch.t_s - merge_at as f64 * WINDOW).abs() < 1e-9, "{ch:?}");
    (c, ch)
}

/// Two liquid slabs merge after 40 windows, and one holds for 80. The change
/// is dated, and averages use the span after it unless all spans are asked for.
#[test]
fn coarsening_is_dated_and_only_the_last_span_is_averaged() {
    let dir = tempfile::tempdir().unwrap();
    let (c, ch) = merging(dir.path(), "merge.mcap", 40, &opts());
    assert!(!ch.unfinished);
    assert!(c.n_interfaces == 1 && c.windows == 80 && (c.span_start_s - 40.0 * WINDOW).abs() < 1e-9);
    assert!((c.f_liquid.value - 0.45).abs() < 1e-3);
    let (all, _) = merging(dir.path(), "merge.mcap", 40, &LongOptions { all_spans: true, ..opts() });
    assert!(all.n_interfaces == 1 && all.windows == 80 && all.span_start_s < c.span_start_s && all.interface_changes.len() == 1);
}

/// The same merger 80 windows in, with 40 windows left: the run ends before
/// one slab has held as long as two did, so the change is unfinished and
/// the two-slab span is averaged.
#[test]
fn a_merger_the_run_ends_inside_keeps_the_span_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let (c, ch) = merging(dir.path(), "late.mcap", 80, &opts());
    assert!(ch.unfinished && !ch.excursion, "{ch:?}");
    // Two thirds of the span have the layout, below the separation threshold.
    assert!(c.n_interfaces == 2 && c.windows == 80 && c.span_start_s < ch.t_s, "{} {} {}", c.n_interfaces, c.windows, c.span_start_s);
    assert!((c.geometry_fraction - 2.0 / 3.0).abs() < 1e-9 && !c.separated, "{} {}", c.geometry_fraction, c.classification_reason);
}
