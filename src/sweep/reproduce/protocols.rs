//! The protocol tables: each protocol's stages (groups, densities, seeds,
//! durations) and the decisions its report states against the paper's.

use super::{Choice, Protocol, ProtocolName, Stage};
use crate::sweep::manifest::Role;

const PAPER_PHI: &[f64] = &[
    0.005, 0.0075, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.025, 0.03, 0.035, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.12, 0.14, 0.16,
    0.18, 0.20, 0.23, 0.27,
];
/// The standard protocol's small-cell densities: past both binodals, densest
/// across the loop.
const STANDARD_PHI: &[f64] = &[0.005, 0.0075, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.065, 0.08, 0.10, 0.12, 0.15, 0.19, 0.24];
/// Long-cell densities, largest (costliest) first;
/// liquid fractions about 0.1-0.7 with binodals near 0.018 and 0.19.
const STANDARD_LONG_PHI: &[f64] = &[0.14, 0.10, 0.065, 0.035];
/// Velocity spreads of the slab start, m/s: σ = sqrt(T/m) of the quick
/// protocol's small cells at φ = 0.19 (liquid) and 0.018 (gas).
const STANDARD_SIGMA_LIQUID: f64 = 0.12;
const STANDARD_SIGMA_GAS: f64 = 0.66;
const QUICK_PHI: &[f64] = &[0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.055, 0.07, 0.09, 0.11, 0.14, 0.17, 0.21, 0.26];

pub fn protocol(name: ProtocolName) -> Protocol {
    match name {
        ProtocolName::Quick => Protocol {
            name,
            summary: "about 50 min on 2 cores at 1e7 particle-steps/s per core (35 min at an idle core's 1.4e7): A = 2.1 d, t_c = 7e-5 s, 3 seeds x 0.8 s per density, 160 d long cells",
            contact_time_s: 7e-5,
            snapshot_interval_s: 0.1,
            slab_phi_liquid: 0.20,
            slab_phi_gas: 0.02,
            refine_group: Some("eos"),
            stages: vec![
                Stage {
                    group: "eos",
                    role: Role::Eos,
                    preset: "small-cell",
                    size_d: None,
                    amplitudes_d: vec![2.1],
                    volume_fractions: QUICK_PHI.to_vec(),
                    cell_sides_d: vec![],
                    seeds: 3,
                    relaxation_s: 0.3,
                    averaging_s: 0.8,
                    threads: 1,
                    placement: "random",
                    slurm_time: Some("02:00:00"),
                    ..Stage::new("", Role::Eos, "", vec![], vec![], 0, 0.0, 0.0, "")
                },
                Stage {
                    group: "long",
                    role: Role::Coexistence,
                    preset: "long-cell",
                    size_d: Some([160.0, 10.0, 16.4]),
                    amplitudes_d: vec![2.1],
                    volume_fractions: vec![0.06, 0.09, 0.12, 0.15],
                    cell_sides_d: vec![],
                    seeds: 1,
                    relaxation_s: 0.5,
                    averaging_s: 1.25,
                    threads: 1,
                    placement: "slab",
                    slurm_time: Some("04:00:00"),
                    ..Stage::new("", Role::Eos, "", vec![], vec![], 0, 0.0, 0.0, "")
                },
            ],
            choices: vec![
                Choice {
                    what: "contact duration t_c",
                    paper: "stiff glass-like contacts (granlog: t_c = 2e-5 s, ~1% d overlap at 1 m/s)",
                    here: "t_c = 7e-5 s: 12x softer spring, 3.5x larger dt, 3.5x fewer steps. Not 1e-4 s: measured, dilute cells (phi <= 0.03) at 1e-4 s reach granlog's 0.2 d overlap limit within 0.1-0.8 s (the largest overlap per period is ~0.17 d, impacts at ~3.5 m/s); at 7e-5 s the largest overlap in 1.3 s at phi = 0.005-0.015 was 0.16 d",
                    effect: "P moves by about 1% in the loop region (PHYSICS.md §6: 1-2% for a 5x longer t_c); small-cell and long-cell runs share the contacts, so P_EA vs P* is less affected than either value; a dilute run that still crosses 0.2 d is reported as unstable and left out",
                },
                Choice {
                    what: "relaxation before averaging",
                    paper: "10 s",
                    here: "0.3 s small cells, 0.5 s long cells (passed to the analyzers as the skipped transient)",
                    effect: "small cells reach steady state in ~0.1-0.2 s, so little bias; a long-cell slab can breathe for seconds, so P* and the binodals keep some drift and wider errors",
                },
                Choice {
                    what: "averaging per small-cell density",
                    paper: "10 seeds x 10 s",
                    here: "3 seeds x 0.8 s (48 drive periods each)",
                    effect: "~40x less data per point: error bars ~6x the paper's, and the equal-areas result inherits them",
                },
                Choice {
                    what: "small-cell densities",
                    paper: "a dense P(v) curve",
                    here: "14 values of phi from 0.005 to 0.26, densest in 0.01-0.2, none above 0.27 (dense bouncing bed)",
                    effect: "the smooth fit through fewer points sets the spinodals more loosely than the binodals",
                },
                Choice {
                    what: "driving amplitudes",
                    paper: "A = 2.1-2.8 d",
                    here: "A = 2.1 d only",
                    effect: "no multi-amplitude panel (Fig. 3) and no phase-diagram inset; the headline comparison is made at one amplitude",
                },
                Choice {
                    what: "cell-size convergence",
                    paper: "L = 20, 80, 120, 160 d",
                    here: "L = 20 d only",
                    effect: "no convergence check; on the dilute side the mean free path reaches the cell size, so the gas branch partly reflects the 20 d cell",
                },
                Choice {
                    what: "long cell",
                    paper: "460 d x 20 d x 16.4 d",
                    here: "160 d x 10 d x 16.4 d, periodic y, end walls in x",
                    effect: "5.75x fewer particles; each phase spans ~40-120 d beside ~15 d wide interfaces, so plateaus are short and the measured gas binodal sits above the equal-areas value (heat flows across the interface)",
                },
                Choice {
                    what: "long-cell densities and start",
                    paper: "phi = 0.04-0.12",
                    here: "phi = 0.06, 0.09, 0.12, 0.15, one seed each, 1.25 s averaged, slab start (liquid 0.20 at low x, gas 0.02)",
                    effect: "a 4-point lever fit with liquid fractions ~0.25-0.77; the slab start skips the metastable homogeneous state between spinodal and binodal; correlate/work rest on ~75 periods per run",
                },
            ],
        },
        ProtocolName::Standard => {
            let slab_sets = || {
                vec![
                    format!("init.slab_velocity_std_liquid_m_per_s={STANDARD_SIGMA_LIQUID:?}"),
                    format!("init.slab_velocity_std_gas_m_per_s={STANDARD_SIGMA_GAS:?}"),
                ]
            };
            let mut long = Stage::new("long", Role::Coexistence, "long-cell", vec![2.1], STANDARD_LONG_PHI.to_vec(), 1, 1.5, 10.0, "slab");
            long.sets = slab_sets();
            long.slurm_time = Some("1-00:00:00");
            let mut long_eps = Stage::new("long-eps", Role::Coexistence, "long-cell", vec![2.1], vec![0.08], 1, 1.5, 4.0, "slab");
            long_eps.restitutions = vec![0.65, 0.95];
            long_eps.sets = slab_sets();
            long_eps.slurm_time = Some("1-00:00:00");
            let eos = Stage::new("eos", Role::Eos, "small-cell", vec![2.1, 2.4, 2.8], STANDARD_PHI.to_vec(), 3, 0.3, 1.2, "random");
            let mut stiff = Stage::new("stiff", Role::Eos, "small-cell", vec![2.1], STANDARD_PHI.to_vec(), 2, 0.3, 1.0, "random");
            stiff.contact_times_s = vec![2e-5, 3.5e-5];
            let mut eps = Stage::new("eps", Role::Eos, "small-cell", vec![2.1], STANDARD_PHI.to_vec(), 3, 0.3, 1.2, "random");
            eps.restitutions = vec![0.65, 0.95];
            let mut sizes = Stage::new("sizes", Role::Sizes, "small-cell", vec![2.1], vec![0.03, 0.05, 0.07, 0.09], 1, 0.5, 2.0, "random");
            sizes.cell_lengths_d = vec![40.0, 80.0, 160.0];
            // ε = 0.95 at the protocol's t_c: the liquid's collisions
            // overlap past 0.2 d (42 of 48 small cells stopped), so its EOS
            // and long cell again at t_c = 3.5e-5 s, where `stiff` has the
            // ε = 0.8 EOS to compare with.
            let mut eps_stiff = Stage::new("eps-stiff", Role::Eos, "small-cell", vec![2.1], STANDARD_PHI.to_vec(), 3, 0.3, 1.2, "random");
            eps_stiff.restitutions = vec![0.95];
            eps_stiff.contact_times_s = vec![3.5e-5];
            let mut long_eps_stiff = Stage::new("long-eps-stiff", Role::Coexistence, "long-cell", vec![2.1], vec![0.08], 1, 1.5, 4.0, "slab");
            long_eps_stiff.restitutions = vec![0.95];
            long_eps_stiff.contact_times_s = vec![3.5e-5];
            long_eps_stiff.sets = slab_sets();
            long_eps_stiff.slurm_time = Some("1-00:00:00");
            // ε = 0.65 nucleated from its own phases: the long-eps cell,
            // started from ε = 0.8's slab, broke into clusters and stayed
            // unsteady. Here the slab has ε = 0.65's equal-areas binodals
            // (φ 0.126 and 0.0092, the eps stage's summary) and the velocity
            // spreads of its small cells there (T = 2.35e-9 J at φ 0.12,
            // 9.5e-8 J at φ 0.01: σ = sqrt(T/m) = 0.089 and 0.57 m/s), at
            // φ̄ 0.06, liquid fraction ~0.4, with 2 s to relax.
            let mut long_eps_own = Stage::new("long-eps-own", Role::Coexistence, "long-cell", vec![2.1], vec![0.06], 1, 2.0, 8.0, "slab");
            long_eps_own.restitutions = vec![0.65];
            long_eps_own.sets = vec![
                "init.slab_phi_liquid=0.126".into(),
                "init.slab_phi_gas=0.0092".into(),
                "init.slab_velocity_std_liquid_m_per_s=0.089".into(),
                "init.slab_velocity_std_gas_m_per_s=0.57".into(),
            ];
            long_eps_own.slurm_time = Some("1-00:00:00");
            Protocol {
                name,
                summary: "a few hours on 2 cores: the paper's 460 d x 20 d long cell at 4 densities (10 s averaged, nucleating slab start), eps 0.65/0.95 long cells, small-cell EOS at A = 2.1/2.4/2.8 d, t_c = 2e-5/3.5e-5/7e-5 s and eps 0.65/0.95 (0.95 also at t_c = 3.5e-5 s), cells of length 40-160 d",
                contact_time_s: 7e-5,
                snapshot_interval_s: 0.5,
                slab_phi_liquid: 0.19,
                slab_phi_gas: 0.018,
                refine_group: Some("eos"),
                stages: vec![eos, stiff, eps, sizes, long_eps, long, eps_stiff, long_eps_stiff, long_eps_own],
                choices: vec![
                    Choice {
                        what: "contact duration t_c",
                        paper: "stiff glass-like contacts",
                        here: "t_c = 7e-5 s for every stage but `stiff`, which repeats the A = 2.1 d EOS at t_c = 2e-5 and 3.5e-5 s",
                        effect: "P_EA and the binodals are extrapolated to t_c -> 0 from the three contact times; that stiff limit is the number to compare with other codes",
                    },
                    Choice {
                        what: "restitution 0.95",
                        paper: "eps 0.65-0.95 give similar results",
                        here: "the eps stage at t_c = 7e-5 s, and again (eps-stiff, long-eps-stiff) at t_c = 3.5e-5 s: at 7e-5 s 42 of 48 eps 0.95 small cells overlapped past 0.2 d and stopped",
                        effect: "eps 0.95 is compared with eps 0.8 at the same t_c (the stiff stage's 3.5e-5 s EOS), so the softness does not pass for a restitution effect",
                    },
                    Choice {
                        what: "long-cell start (nucleation)",
                        paper: "not stated",
                        here: "slab start: liquid phi 0.19 at low x with velocity spread 0.12 m/s, gas phi 0.018 at 0.66 m/s; both spreads from the quick protocol's small-cell temperatures at those densities (T = m sigma^2)",
                        effect: "each phase starts near its own steady state, so runs between spinodal and binodal separate instead of dissolving into the metastable homogeneous state; every run is still classified separated or homogeneous from its data",
                    },
                    Choice {
                        what: "relaxation and averaging",
                        paper: "10 s relaxation, 10 configurations x 10 s",
                        here: "long cells 1.5 s relaxation + 10 s averaged (eps series 4 s); small cells 3 seeds x (0.3 s + 1.2 s); stiffness 2 seeds x (0.3 s + 1.0 s); sizes 1 seed x (0.5 s + 2 s)",
                        effect: "small cells relax in 0.1-0.2 s (PHYSICS.md §6); the long cells' 10 s records span ~600 drive periods for the fluctuation analyses",
                    },
                    Choice {
                        what: "cell-size series",
                        paper: "L = 80, 120, 160 d square cells",
                        here: "cells L x 20 d x 16.4 d (periodic) with L = 40, 80, 160 d at phi = 0.03, 0.05, 0.07, 0.09",
                        effect: "shows whether P(v) flattens towards the tie line as L grows; 20 d wide, so the L = 20 d small cell is the first member",
                    },
                    Choice {
                        what: "amplitudes and restitution",
                        paper: "A = 2.1-2.8 d; eps 0.65-0.95 said to be similar",
                        here: "A = 2.1, 2.4, 2.8 d small-cell EOS; eps = 0.65 and 0.95 small-cell EOS and one 460 d long cell each at phi = 0.08",
                        effect: "a three-amplitude phase diagram with spinodals from P(v); the eps long cells test P* against P_EA away from eps = 0.8",
                    },
                ],
            }
        }
        ProtocolName::Paper => Protocol {
            name,
            summary: "the paper's protocol for a cluster: A = 2.1-2.8 d, stiff contacts, 10 seeds x (10 s relaxation + 10 s), L = 20-160 d, 460 d long cells",
            contact_time_s: 2e-5,
            snapshot_interval_s: 0.5,
            slab_phi_liquid: 0.20,
            slab_phi_gas: 0.02,
            refine_group: Some("eos"),
            stages: vec![
                Stage {
                    group: "eos",
                    role: Role::Eos,
                    preset: "small-cell",
                    size_d: None,
                    amplitudes_d: (0..8).map(|k| 2.1 + 0.1 * k as f64).map(|a| (a * 10.0f64).round() / 10.0).collect(),
                    volume_fractions: PAPER_PHI.to_vec(),
                    cell_sides_d: vec![],
                    seeds: 10,
                    relaxation_s: 10.0,
                    averaging_s: 10.0,
                    threads: 1,
                    placement: "random",
                    slurm_time: Some("1-00:00:00"),
                    ..Stage::new("", Role::Eos, "", vec![], vec![], 0, 0.0, 0.0, "")
                },
                Stage {
                    group: "sizes",
                    role: Role::Sizes,
                    preset: "small-cell",
                    size_d: None,
                    amplitudes_d: vec![2.1],
                    volume_fractions: vec![0.01, 0.02, 0.04, 0.08, 0.15],
                    cell_sides_d: vec![80.0, 120.0, 160.0],
                    seeds: 3,
                    relaxation_s: 10.0,
                    averaging_s: 10.0,
                    threads: 8,
                    placement: "random",
                    slurm_time: Some("4-00:00:00"),
                    ..Stage::new("", Role::Eos, "", vec![], vec![], 0, 0.0, 0.0, "")
                },
                Stage {
                    group: "long",
                    role: Role::Coexistence,
                    preset: "long-cell",
                    size_d: None,
                    amplitudes_d: (0..8).map(|k| 2.1 + 0.1 * k as f64).map(|a| (a * 10.0f64).round() / 10.0).collect(),
                    volume_fractions: vec![0.04, 0.06, 0.08, 0.10, 0.12],
                    cell_sides_d: vec![],
                    seeds: 1,
                    relaxation_s: 10.0,
                    averaging_s: 40.0,
                    threads: 8,
                    placement: "slab",
                    slurm_time: Some("4-00:00:00"),
                    ..Stage::new("", Role::Eos, "", vec![], vec![], 0, 0.0, 0.0, "")
                },
            ],
            choices: vec![
                Choice {
                    what: "contact duration t_c",
                    paper: "stiff contacts",
                    here: "t_c = 2e-5 s (~1% d overlap at 1 m/s), dt = t_c/50",
                    effect: "the stiff reference; softer contacts move P by 1-2%",
                },
                Choice {
                    what: "statistics",
                    paper: "10 s relaxation, then 10 configurations x 10 s",
                    here: "10 independent seeds, each relaxed 10 s and averaged 10 s",
                    effect: "independent relaxations instead of configurations drawn from one relaxed state: the same estimator, 10x the relaxation cost",
                },
                Choice {
                    what: "amplitudes and cells",
                    paper: "A = 2.1-2.8 d; L = 20, 80, 120, 160 d; 460 d long cell",
                    here: "the same; sizes at A = 2.1 d for 5 densities x 3 seeds",
                    effect: "-",
                },
                Choice {
                    what: "long-cell start",
                    paper: "not stated",
                    here: "slab start (liquid 0.20 at low x, gas 0.02), 10 s relaxation, 40 s averaged",
                    effect: "avoids the metastable homogeneous state and the slow merging of two end-wall layers (PHYSICS.md §6)",
                },
            ],
        },
    }
}
