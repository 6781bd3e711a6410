//! `granlog reproduce --protocol quick|paper --dir DIR`: the paper's pipeline
//! as one sweep. A protocol is a table of stages (small-cell EOS, cell-size
//! check, long cells) written out as a sweep spec (DIR/sweep.toml), then
//! `sweep plan` + the local pool (or Slurm) + `sweep collect`, whose analyzer
//! steps are eos → maxwell → coexistence → lever → phases → correlate → work
//! → compare, and which writes DIR/REPORT.md.

use super::manifest::Role;
use std::fmt::Write as _;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProtocolName {
    /// ≤ 60 min on 2 cores: softer contacts, shorter averaging, fewer seeds.
    Quick,
    /// The paper's full protocol, for a cluster.
    Paper,
}

impl ProtocolName {
    pub fn as_str(self) -> &'static str {
        match self {
            ProtocolName::Quick => "quick",
            ProtocolName::Paper => "paper",
        }
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Stage {
    pub group: &'static str,
    pub role: Role,
    pub preset: &'static str,
    /// Cell size [x, y, z] in d (None: the preset's).
    pub size_d: Option<[f64; 3]>,
    pub amplitudes_d: Vec<f64>,
    pub volume_fractions: Vec<f64>,
    /// Square cells L x L (the size-convergence stage); empty: no axis.
    pub cell_sides_d: Vec<f64>,
    pub seeds: u32,
    pub relaxation_s: f64,
    pub averaging_s: f64,
    pub threads: usize,
    pub placement: &'static str,
    pub slurm_time: Option<&'static str>,
}

/// One protocol decision, as the report states it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Choice {
    pub what: &'static str,
    pub paper: &'static str,
    pub here: &'static str,
    pub effect: &'static str,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Protocol {
    pub name: ProtocolName,
    pub summary: &'static str,
    pub contact_time_s: f64,
    pub snapshot_interval_s: f64,
    pub slab_phi_liquid: f64,
    pub slab_phi_gas: f64,
    pub stages: Vec<Stage>,
    pub choices: Vec<Choice>,
}

const PAPER_PHI: &[f64] = &[
    0.005, 0.0075, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.025, 0.03, 0.035, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.12, 0.14, 0.16,
    0.18, 0.20, 0.23, 0.27,
];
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
        ProtocolName::Paper => Protocol {
            name,
            summary: "the paper's protocol for a cluster: A = 2.1-2.8 d, stiff contacts, 10 seeds x (10 s relaxation + 10 s), L = 20-160 d, 460 d long cells",
            contact_time_s: 2e-5,
            snapshot_interval_s: 0.5,
            slab_phi_liquid: 0.20,
            slab_phi_gas: 0.02,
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

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The protocol as a sweep spec (what DIR/sweep.toml holds).
pub fn spec_text(p: &Protocol, command: &str) -> String {
    let name = p.name.as_str();
    let mut s = format!(
        "# Sweep spec of `granlog reproduce --protocol {name}` ({}).\n# Plan it elsewhere with `granlog sweep plan sweep.toml --dir DIR`.\nname = \"reproduce-{name}\"\n\n",
        p.summary
    );
    for st in &p.stages {
        let duration = st.relaxation_s + st.averaging_s;
        let _ = writeln!(s, "[[group]]\nname = \"{}\"\nrole = \"{}\"\npreset = \"{}\"", st.group, st.role.as_str(), st.preset);
        let _ = writeln!(s, "skip_s = {:?}  # relaxation, skipped by collect and the analyzers", st.relaxation_s);
        if let Some(t) = st.slurm_time {
            let _ = writeln!(s, "slurm_time = \"{t}\"");
        }
        let mut sets = vec![
            format!("contact.contact_time_s={:e}", p.contact_time_s),
            format!("run.duration_s={duration:?}"),
            format!("run.threads={}", st.threads),
            format!("sampling.snapshot_interval_s={:?}", p.snapshot_interval_s),
            format!("init.placement={}", st.placement),
        ];
        if let Some(sz) = st.size_d {
            sets.push(format!("cell.size_d={}", list(&sz)));
        }
        if st.placement == "slab" {
            sets.push(format!("init.slab_phi_liquid={:?}", p.slab_phi_liquid));
            sets.push(format!("init.slab_phi_gas={:?}", p.slab_phi_gas));
        }
        let quoted: Vec<String> = sets.iter().map(|x| format!("  \"{x}\",")).collect();
        let _ = writeln!(s, "set = [\n{}\n]", quoted.join("\n"));
        let _ = writeln!(s, "[group.axes]\namplitude = {}\nvolume_fraction = {}", list(&st.amplitudes_d), list(&st.volume_fractions));
        if !st.cell_sides_d.is_empty() {
            let _ = writeln!(s, "cell_side = {}", list(&st.cell_sides_d));
        }
        let _ = writeln!(s, "seeds = {}\n", st.seeds);
    }
    let _ = writeln!(s, "[report]\nprotocol = \"{name}\"\ncommand = {}", toml::Value::String(command.to_string()));
    s
}
