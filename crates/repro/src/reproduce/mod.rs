//! `granlog reproduce --protocol quick|standard|paper|PATH.toml --dir DIR`: the
//! paper's pipeline as one sweep. A protocol is a data file of stages (small-cell EOS, cell-size
//! check, long cells) written out as a sweep spec (DIR/sweep.toml), then
//! `sweep plan` + the local pool (or Slurm) + `sweep collect`, whose analyzer
//! steps are eos → maxwell → coexistence → lever → phases → correlate → work
//! → compare, and which writes DIR/REPORT.md.

use crate::Presets;
use crate::manifest::Role;

mod protocols;
mod spec;

pub use protocols::{BUILTIN, PROTOCOL_COPY, builtin, check_presets, load, protocol, read};
pub use spec::spec_text;

/// One stage of a protocol: a sweep group (its role, preset, axes, seeds,
/// durations). Read from the protocol's `[[stage]]` tables.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub group: String,
    pub role: Role,
    pub preset: String,
    /// Cell size [x, y, z] in d (None: the preset's).
    #[serde(default)]
    pub size_d: Option<[f64; 3]>,
    #[serde(default)]
    pub amplitudes_d: Vec<f64>,
    pub volume_fractions: Vec<f64>,
    /// Square cells L x L (the size-convergence stage); empty: no axis.
    #[serde(default)]
    pub cell_sides_d: Vec<f64>,
    pub seeds: u32,
    /// The first of the stage's `seeds` seeds (default 1): stages that
    /// differ only in their start keep apart seeds.
    #[serde(default)]
    pub first_seed: Option<u64>,
    pub relaxation_s: f64,
    pub averaging_s: f64,
    /// EOS stages: the densest φ of the equal-areas construction (`analyze
    /// maxwell --phi-max`); None: every density of the stage.
    #[serde(default)]
    pub eos_phi_max: Option<f64>,
    /// EOS stages: the earlier EOS stage whose curves this one adds
    /// densities to. Collect pools its runs into that stage's curves (same
    /// drive and contacts), whose grid alone decides whether a curve is
    /// whole; None: a stage of its own.
    #[serde(default)]
    pub refines: Option<String>,
    #[serde(default = "one")]
    pub threads: usize,
    pub placement: String,
    #[serde(default)]
    pub slurm_time: Option<String>,
    /// Cells L x W (W the preset's or `size_d`'s): the length series.
    #[serde(default)]
    pub cell_lengths_d: Vec<f64>,
    /// Restitution axis; empty: the preset's ε (0.8).
    #[serde(default)]
    pub restitutions: Vec<f64>,
    /// Contact-duration axis; empty: the protocol's `contact_time_s`.
    #[serde(default)]
    pub contact_times_s: Vec<f64>,
    /// Further `--set KEY=VALUE` overrides of this stage.
    #[serde(default, rename = "set")]
    pub sets: Vec<String>,
}

fn one() -> usize {
    1
}

impl Stage {
    /// Particle-steps of the stage (its cost), for a protocol whose
    /// contact time is `contact_time_s`, at `steps_per_contact` steps per
    /// contact, with the cell sizes of `presets`.
    pub fn particle_steps(&self, presets: &dyn Presets, contact_time_s: f64, steps_per_contact: f64) -> f64 {
        let base = presets.preset_size_d(&self.preset).unwrap_or([20.0, 20.0, 16.4]);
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
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choice {
    pub what: String,
    pub paper: String,
    pub here: String,
    pub effect: String,
}

/// A protocol: the data of reproduction/protocols/NAME.toml (or a user's
/// copy), validated by [`protocols::load`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    pub name: String,
    pub summary: String,
    pub contact_time_s: f64,
    pub snapshot_interval_s: f64,
    pub slab_phi_liquid: f64,
    pub slab_phi_gas: f64,
    /// The contact time of the drive the summary's P_EA, P* and binodals are
    /// read at, when it is not `contact_time_s`: 0 for the event engine's
    /// curves in a protocol that also runs soft ones (the t_c series).
    #[serde(default)]
    pub reference_contact_time_s: Option<f64>,
    /// The EOS group whose curves `reproduce` refines with the densities
    /// `analyze maxwell --suggest` names.
    #[serde(default)]
    pub refine_group: Option<String>,
    #[serde(rename = "stage")]
    pub stages: Vec<Stage>,
    #[serde(default, rename = "choice")]
    pub choices: Vec<Choice>,
}

impl Protocol {
    /// The contact time the summary reads its reference drive at: the
    /// protocol's `reference_contact_time_s` if given, else 0 when every
    /// stage runs the event engine (hard spheres), else `contact_time_s`.
    pub fn reference_contact_time_s(&self) -> f64 {
        let event = |st: &Stage| st.sets.iter().any(|x| x.replace(' ', "") == "engine.kind=event");
        match self.reference_contact_time_s {
            Some(t) => t,
            None if !self.stages.is_empty() && self.stages.iter().all(event) => 0.0,
            None => self.contact_time_s,
        }
    }
}
