//! `granlog reproduce --protocol quick|paper --dir DIR`: the paper's pipeline
//! as one sweep. A protocol is a table of stages (small-cell EOS, cell-size
//! check, long cells) written out as a sweep spec (DIR/sweep.toml), then
//! `sweep plan` + the local pool (or Slurm) + `sweep collect`, whose analyzer
//! steps are eos → maxwell → coexistence → lever → phases → correlate → work
//! → compare, and which writes DIR/REPORT.md.

use super::manifest::Role;

mod protocols;
mod spec;

pub use protocols::protocol;
pub use spec::spec_text;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProtocolName {
    /// ≤ 60 min on 2 cores: softer contacts, shorter averaging, fewer seeds.
    Quick,
    /// A few hours on 2 cores (≤ 3e12 particle-steps): the paper's 460 d
    /// long cell with a nucleating slab start, sizes, amplitudes,
    /// stiffness and restitution series.
    Standard,
    /// The paper's full protocol, for a cluster.
    Paper,
}

impl ProtocolName {
    pub fn as_str(self) -> &'static str {
        match self {
            ProtocolName::Quick => "quick",
            ProtocolName::Standard => "standard",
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
    /// Cells L x W (W the preset's or `size_d`'s): the length series.
    pub cell_lengths_d: Vec<f64>,
    /// Restitution axis; empty: the preset's ε (0.8).
    pub restitutions: Vec<f64>,
    /// Contact-duration axis; empty: the protocol's `contact_time_s`.
    pub contact_times_s: Vec<f64>,
    /// Further `--set KEY=VALUE` overrides of this stage.
    pub sets: Vec<String>,
}

impl Stage {
    /// A stage with no optional axes or overrides.
    #[allow(clippy::too_many_arguments)]
    fn new(
        group: &'static str,
        role: Role,
        preset: &'static str,
        amplitudes_d: Vec<f64>,
        volume_fractions: Vec<f64>,
        seeds: u32,
        relaxation_s: f64,
        averaging_s: f64,
        placement: &'static str,
    ) -> Stage {
        Stage {
            group,
            role,
            preset,
            size_d: None,
            amplitudes_d,
            volume_fractions,
            cell_sides_d: vec![],
            seeds,
            relaxation_s,
            averaging_s,
            threads: 1,
            placement,
            slurm_time: None,
            cell_lengths_d: vec![],
            restitutions: vec![],
            contact_times_s: vec![],
            sets: vec![],
        }
    }

    /// Particle-steps of the stage (its cost), for a protocol whose
    /// contact time is `contact_time_s`, at `steps_per_contact` steps per
    /// contact.
    pub fn particle_steps(&self, contact_time_s: f64, steps_per_contact: f64) -> f64 {
        let base = crate::config::presets::preset(self.preset).map(|c| c.cell.size_d).unwrap_or([20.0, 20.0, 16.4]);
        let size = self.size_d.unwrap_or(base);
        let v_p = std::f64::consts::PI / 6.0;
        let areas: Vec<f64> = if !self.cell_sides_d.is_empty() {
            self.cell_sides_d.iter().map(|l| l * l * size[2]).collect()
        } else if !self.cell_lengths_d.is_empty() {
            self.cell_lengths_d.iter().map(|l| l * size[1] * size[2]).collect()
        } else {
            vec![size[0] * size[1] * size[2]]
        };
        let volume: f64 = areas.iter().sum();
        let phi: f64 = self.volume_fractions.iter().sum();
        let tcs = if self.contact_times_s.is_empty() { vec![contact_time_s] } else { self.contact_times_s.clone() };
        let steps_per_s: f64 = tcs.iter().map(|tc| steps_per_contact / tc).sum();
        let n_amp = self.amplitudes_d.len().max(1) as f64 * self.restitutions.len().max(1) as f64;
        volume * phi / v_p * steps_per_s * (self.relaxation_s + self.averaging_s) * self.seeds as f64 * n_amp
    }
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
    /// The EOS group whose curves `reproduce` refines with the densities
    /// `analyze maxwell --suggest` names.
    pub refine_group: Option<&'static str>,
    pub stages: Vec<Stage>,
    pub choices: Vec<Choice>,
}
