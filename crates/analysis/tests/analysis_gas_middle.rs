//! Calibration of the gas bulk between two liquids (L-G-L cells), on
//! synthetic logs with known profiles: both liquids cool the gas over a
//! cold layer, at constant pressure (the synthetic kinetic pressure is flat,
//! so T_x ∝ 1/φ), with per-bin noise, a per-window fluctuation of the whole
//! gas and interfaces that jitter from window to window.
//!
//! - A gas too short for a plateau is read at its middle; the truth is the
//!   noise-free φ at the gas's middle, the least cooled gas.
//! - A gas long enough for a plateau keeps its thermal plateau; the truth is
//!   the bulk φ_g.
//! - One interface (G-L) never uses the middle rule.

use granlog_analysis::analysis::coexistence::{Coexistence, coexistence};
use granlog_analysis::analysis::long::{BulkRule, LongOptions, read_long};
use std::path::Path;

mod common;
use common::synthetic::{hashed_normal as noise, D, Detail, P_STAR, PHI_G, PHI_L, Synthetic, WIDTH_D, write_long};

const SEEDS: u64 = 30;
const WINDOWS: usize = 150;

fn opts() -> LongOptions {
    LongOptions { skip: Some(0.0), ..LongOptions::default() }
}


/// An L-G-L cell: liquid (φ_l) at both walls up to x1 and from x2, a gas
/// between whose φ rises by `a` e^{-s/λ} within s of either interface.
#[derive(Clone, Copy)]
struct Cell {
    length: f64,
    x1: f64,
    x2: f64,
    a: f64,
    lambda: f64,
}

impl Cell {
    /// The noise-free gas density at x for interfaces at x1, x2.
    fn gas(&self, x: f64, x1: f64, x2: f64) -> f64 {
        PHI_G * (1.0 + self.a * ((-(x - x1).abs() / self.lambda).exp() + (-(x2 - x).abs() / self.lambda).exp()))
    }
    /// Window k's interfaces, jittering by ±2 d.
    fn edges(&self, seed: u64, k: usize) -> (f64, f64) {
        (self.x1 + 2.0 * noise(seed, k, -1.0).clamp(-1.5, 1.5), self.x2 + 2.0 * noise(seed, k, -2.0).clamp(-1.5, 1.5))
    }
    /// The noise-free mean gas density over the 1 d bins of each window's
    /// central half (the rule's own region, at the true interfaces), averaged over the windows.
    fn central_half(&self, seed: u64) -> f64 {
        let per_window = |k: usize| {
            let (x1, x2) = self.edges(seed, k);
            let q = 0.25 * (x2 - x1);
            let xs: Vec<f64> = (0..self.length as usize).map(|b| b as f64 + 0.5).filter(|x| *x >= x1 + q && *x <= x2 - q).collect();
            xs.iter().map(|&x| self.gas(x, x1, x2)).sum::<f64>() / xs.len() as f64
        };
        (0..WINDOWS).map(per_window).sum::<f64>() / WINDOWS as f64
    }
    /// φ(window k, x) with seed-dependent noise: 8 % per bin and window, a
    /// 1 % fluctuation of the whole window, interfaces jittering by ±2 d.
    fn phi(&self, seed: u64, k: usize, x: f64) -> f64 {
        let (x1, x2) = self.edges(seed, k);
        let l = 0.5 * (1.0 - ((x - x1) / WIDTH_D).tanh()) + 0.5 * (1.0 + ((x - x2) / WIDTH_D).tanh());
        let g = self.gas(x, x1, x2);
        let mean = g + (PHI_L - g) * l.clamp(0.0, 1.0);
        mean * (1.0 + 0.01 * noise(seed, k, -3.0)) * (1.0 + 0.08 * noise(seed, k, x))
    }
}

fn analyse(path: &Path, cell: Cell, seed: u64, o: &LongOptions) -> Coexistence {
    if !path.exists() {
        let syn = Synthetic {
            length_d: cell.length,
            phi_mean: 0.08,
            windows: WINDOWS,
            signal: Box::new(|_| (0.0, P_STAR)),
            profile: Some(Box::new(move |k, x| cell.phi(seed, k, x))),
            detail: Detail::Full,
        };
        write_long(path, &syn);
    }
    coexistence(&read_long(path, o).unwrap(), 5.0)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A 110 d gas between liquids of 30 d and 20 d, cold layers of λ = 20 d
/// and a 150 % excess at the interface (the 160 d random-start cell at
/// ε 0.8 has φ 2.1× its middle 10 d into the gas, 1.2× at 30 d): no
/// plateau, so the gas is read at its middle. Two truths: the noise-free
/// mean over each window's central half (the rule's own region: its
/// statistical error must cover it), and φ at the very middle, the least
/// cooled gas (5 % lower here: the systematic of halving the stretch must
/// cover the difference). The fixed margin max(2w, 10 d) reads the cold
/// layers and is biased high.
#[test]
fn a_short_gas_between_two_liquids_is_read_at_its_middle() {
    let dir = tempfile::tempdir().unwrap();
    let cell = Cell { length: 160.0, x1: 30.0, x2: 140.0, a: 1.5, lambda: 20.0 };
    let middle = cell.gas(0.5 * (cell.x1 + cell.x2), cell.x1, cell.x2);
    let (mut covered_mid, mut covered_half, mut bias, mut margin_bias, mut rel_err) = (0u64, 0u64, Vec::new(), Vec::new(), Vec::new());
    for seed in 0..SEEDS {
        let path = dir.path().join(format!("short{seed}.mcap"));
        let c = analyse(&path, cell, seed, &opts());
        assert!(c.separated && c.geometry == "L-G-L", "seed {seed}: {}", c.classification_reason);
        assert_eq!(c.domains[1].bulk, BulkRule::Middle, "seed {seed}: {:?}", c.bulk);
        assert!(!c.gas_thermal_plateau, "seed {seed}: a middle is no bulk plateau");
        let g = c.phi_gas_plateau;
        assert!(c.phi_gas_plateau_sys.is_finite(), "seed {seed}: the middle's systematic is stated");
        let half = cell.central_half(seed);
        covered_half += ((g.value - half).abs() <= 2.0 * g.err) as u64;
        covered_mid += ((g.value - middle).abs() <= 2.0 * g.err.hypot(c.phi_gas_plateau_sys)) as u64;
        bias.push(g.value / half - 1.0);
        rel_err.push(g.err / half);
        let fixed = LongOptions { margin_d: Some(10.0), ..opts() };
        margin_bias.push(analyse(&path, cell, seed, &fixed).phi_gas_plateau.value / half - 1.0);
    }
    eprintln!(
        "middle: central half {covered_half}/{SEEDS} within 2 sigma (stat), mean bias {:+.4} (stat error {:.4}); \
         phi at the middle {covered_mid}/{SEEDS} within 2 sigma (stat + sys), {:+.4} below the central half; \
         fixed 10 d margin: mean bias {:+.4} against the central half",
        mean(&bias),
        mean(&rel_err),
        middle / mean(&(0..SEEDS).map(|s| cell.central_half(s)).collect::<Vec<_>>()) - 1.0,
        mean(&margin_bias)
    );
    assert!(covered_half * 100 >= 85 * SEEDS, "central half: coverage {covered_half}/{SEEDS}");
    assert!(covered_mid * 100 >= 85 * SEEDS, "middle: coverage {covered_mid}/{SEEDS}");
    assert!(mean(&margin_bias) > 0.05, "the margin should read the cold layers: {}", mean(&margin_bias));
}

/// A 340 d gas between liquids of 30 d, cold layers as in a 460 d cell (λ =
/// 30 d, 50 % excess): the gas reaches its thermal plateau, the middle rule
/// is not used, and the plateau covers the bulk φ_g within 2σ (statistics ⊕
/// region systematic) in at least 85 % of the seeds.
#[test]
fn a_long_gas_between_two_liquids_keeps_its_thermal_plateau() {
    let dir = tempfile::tempdir().unwrap();
    let cell = Cell { length: 400.0, x1: 30.0, x2: 370.0, a: 0.5, lambda: 30.0 };
    let (mut covered, mut bias, mut rel_err) = (0u64, Vec::new(), Vec::new());
    for seed in 0..SEEDS {
        let c = analyse(&dir.path().join(format!("long{seed}.mcap")), cell, seed, &opts());
        assert!(c.separated && c.geometry == "L-G-L", "seed {seed}: {}", c.classification_reason);
        assert_eq!(c.domains[1].bulk, BulkRule::Plateau, "seed {seed}: {:?}", c.bulk);
        let g = c.phi_gas_plateau;
        let err = g.err.hypot(c.phi_gas_plateau_sys);
        covered += ((g.value - PHI_G).abs() <= 2.0 * err) as u64;
        bias.push(g.value / PHI_G - 1.0);
        rel_err.push(err / PHI_G);
    }
    eprintln!("plateau: {covered}/{SEEDS} within 2 sigma (stat + sys), mean bias {:+.4}, mean stated error {:.4}", mean(&bias), mean(&rel_err));
    // Coverage only: the exponential tails are never flat, and the
    // tolerance admits bins where both still add some 1 % (measured +1.1 %
    // against a stated 0.8 %), which the region systematic is there to cover.
    assert!(covered * 100 >= 85 * SEEDS, "coverage {covered}/{SEEDS}");
}

/// A G-L cell whose gas is too short for a plateau keeps the fixed margin:
/// the middle rule is for a gas bounded by two interfaces only.
#[test]
fn one_interface_never_uses_the_middle() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gl.mcap");
    let profile = |_k: usize, x: f64| {
        let s = x - 80.0;
        let gas = PHI_G * (1.0 + 1.5 * (-s.abs() / 20.0).exp() + 0.3 * (-(160.0 - x) / 20.0).exp());
        0.5 * (PHI_L + gas) - 0.5 * (PHI_L - gas) * (s / WIDTH_D).tanh()
    };
    let syn = Synthetic { length_d: 160.0, phi_mean: 0.09, windows: 40, signal: Box::new(|_| (80.0, P_STAR)), profile: Some(Box::new(profile)), detail: Detail::Full };
    write_long(&path, &syn);
    let c = coexistence(&read_long(&path, &opts()).unwrap(), 5.0);
    assert!(c.separated && c.geometry == "G-L", "{}", c.classification_reason);
    assert!(c.domains.iter().all(|d| d.bulk != BulkRule::Middle), "{:?}", c.domains.iter().map(|d| d.bulk).collect::<Vec<_>>());
    assert!((c.interface_mean_m / D - 80.0).abs() < 1.0);
}
