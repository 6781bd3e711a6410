//! `granlog analyze <sub>`: the replay analyzers on the command line.
//! Results go to stdout (a table, or JSON with --json), files only where
//! asked (--output, --plot), never overwritten without --force.

use anyhow::Context;
use clap::{Args, Subcommand};
use granlog::analysis::coexistence::{Classify, Coexistence, CoexistenceReport, Estimate, coexistence, lever_runs};
use granlog::analysis::eos::{EosTable, RunPressure, check_consistent, pool, read_run, to_table};
use granlog::analysis::long::{LongOptions, LongRun, read_long};
use granlog::analysis::maxwell::{EosMethod, MaxwellOptions, MaxwellResult, SmoothEos, maxwell, maxwell_with};
use granlog::analysis::runs::check_distinct;
use granlog::analysis::{self as an, par_map};
use granlog::report::figures;
use granlog::report::pm;
use granlog::report::plot::render;
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Clone)]
pub struct SkipArg {
    /// Transient to skip, s (default: 10 drive periods).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::cli::parse::non_negative)]
    pub skip: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct LongArgs {
    #[command(flatten)]
    pub skip: SkipArg,
    /// Distance from the interface left out of the bulk phases, in d. Without
    /// it, each bulk phase is where its kinetic temperature is flat (see
    /// --thermal-tolerance), or max(2w, 10 d) where it has no such plateau.
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = crate::cli::parse::non_negative)]
    pub margin: Option<f64>,
    /// Tolerance on the relative gradient |d ln T_x/dx| (per d) within which
    /// T_x counts as flat, for the thermal plateau that bounds each bulk domain.
    #[arg(long, value_name = "TOL", default_value_t = granlog::analysis::long::THERMAL_TOLERANCE, allow_negative_numbers = true, value_parser = tolerance)]
    pub thermal_tolerance: f64,
    /// Average over every window after the transient, not only those after
    /// the last change of the number of interfaces (coarsening).
    #[arg(long)]
    pub all_spans: bool,
    /// Distance from the end walls left out of the bulk phases, in d.
    #[arg(long, value_name = "D", default_value_t = 5.0, allow_negative_numbers = true, value_parser = crate::cli::parse::non_negative)]
    pub wall_margin: f64,
}

fn tolerance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t > 0.0 && t < 1.0 => Ok(t),
        _ => Err(format!("'{s}' is not a tolerance between 0 and 1")),
    }
}

impl LongArgs {
    fn options(&self, block_windows: usize) -> LongOptions {
        LongOptions { skip: self.skip.skip, margin_d: self.margin, wall_margin_d: self.wall_margin, block_windows, keep_without_interface: false, thermal_tolerance: self.thermal_tolerance, all_spans: self.all_spans }
    }

    /// For the analyzers that classify runs before pooling: a run without
    /// any single-interface window is kept, to be listed as homogeneous.
    fn pooling_options(&self) -> LongOptions {
        LongOptions { keep_without_interface: true, ..self.options(5) }
    }
}

/// The criterion that calls a long-cell run separated (docs/analysis.md: `coexistence`).
#[derive(Args, Debug, Clone)]
pub struct ClassifyArgs {
    /// Least fraction of the span's windows with the run's layout (one interface:
    /// one converged tanh) for a separated run.
    #[arg(long, value_name = "F", default_value_t = 0.7)]
    pub min_interface_fraction: f64,
    /// Least plateau contrast phi_l/phi_g for a separated run.
    #[arg(long, value_name = "C", default_value_t = 2.5)]
    pub min_contrast: f64,
}

impl ClassifyArgs {
    fn classified(&self, lr: &[LongRun], wall_margin: f64) -> Vec<Coexistence> {
        let k = Classify { min_single_interface_fraction: self.min_interface_fraction, min_plateau_contrast: self.min_contrast };
        lr.iter()
            .map(|r| {
                let mut c = coexistence(r, wall_margin);
                c.classify(&k);
                c
            })
            .collect()
    }
}

mod eos;
mod maxwell;
mod coexistence;
mod lever;
mod phases;
mod correlate;
mod work;
mod compare;
mod sizes;

#[derive(Subcommand, Debug)]
pub enum AnalyzeCommand {
    /// Equation of state P(v) from small-cell runs (pooled over seeds).
    Eos(eos::EosArgs),
    /// Equal-areas construction on an EOS table (columns v, P, optional P_err).
    Maxwell(maxwell::MaxwellArgs),
    /// Binodals, P*, interface and liquid fraction of long-cell runs.
    Coexistence(coexistence::CoexistenceArgs),
    /// Lever rule: linear fit of the liquid fraction against mean density.
    Lever(lever::LeverArgs),
    /// Per-phase time series v_l, P_l, v_g, P_g (the paper's Fig. 4).
    Phases(phases::PhasesArgs),
    /// Cross-correlation of pressure fluctuations and interface displacement.
    Correlate(correlate::CorrelateArgs),
    /// Work model W_tot = ½(g_l N_l + g_g N_g) 𝒫² against the measured 𝒫 distribution.
    Work(work::WorkArgs),
    /// P_EA against P*, and the binodals predicted against measured.
    Compare(compare::CompareArgs),
    /// P against cell size L at fixed mean density.
    Sizes(sizes::SizesArgs),
}

pub fn run(cmd: &AnalyzeCommand) -> anyhow::Result<()> {
    match cmd {
        AnalyzeCommand::Eos(a) => eos::run(a),
        AnalyzeCommand::Maxwell(a) => maxwell::run(a),
        AnalyzeCommand::Coexistence(a) => coexistence::run(a),
        AnalyzeCommand::Lever(a) => lever::run(a),
        AnalyzeCommand::Phases(a) => phases::run(a),
        AnalyzeCommand::Correlate(a) => correlate::run(a),
        AnalyzeCommand::Work(a) => work::run(a),
        AnalyzeCommand::Compare(a) => compare::run(a),
        AnalyzeCommand::Sizes(a) => sizes::run(a),
    }
}


/// `granlog analyzer-flags` (hidden): every analyzer's long flags as JSON,
/// from clap's own definitions, for `sweep collect` to know what each takes.
pub fn flags_json() -> anyhow::Result<()> {
    use clap::CommandFactory;
    let cli = crate::cli::Cli::command();
    let analyze = cli.find_subcommand("analyze").ok_or_else(|| anyhow::anyhow!("no analyze subcommand"))?;
    let flags: std::collections::BTreeMap<&str, Vec<String>> = analyze
        .get_subcommands()
        .map(|s| (s.get_name(), s.get_arguments().filter_map(|a| a.get_long().map(|l| format!("--{l}"))).collect()))
        .collect();
    print_json(&flags)
}

fn print_json(v: &impl serde::Serialize) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

fn check_outputs(paths: &[Option<&PathBuf>], force: bool) -> anyhow::Result<()> {
    for p in paths.iter().flatten() {
        granlog::report::check_output(p, force)?;
    }
    Ok(())
}

/// An estimate as `value ± error` (docs/glossary.md, "Numbers on stdout").
fn pm(e: &Estimate) -> String {
    pm::pm(e.value, e.err)
}

fn read_longs(paths: &[PathBuf], opts: &LongOptions) -> anyhow::Result<Vec<LongRun>> {
    Ok(par_map(paths, |p| read_long(p, opts))?)
}

/// The small-cell EOS table at `path`, its rows with φ = 1/v ≤ `phi_max`
/// only where given (as `maxwell --phi-max` fits them: every analyzer of a
/// reproduction reads the EOS over the same range as its equal areas).
fn read_eos(path: &Path, phi_max: Option<f64>, analyzer: &str) -> anyhow::Result<EosTable> {
    let t = EosTable::read(path)?;
    let Some(phi_max) = phi_max else { return Ok(t) };
    let (kept, left_out) = t.densest(phi_max);
    eprintln!("granlog: {analyzer} uses {} of {} rows of {} (φ ≤ {phi_max})", kept.v.len(), t.v.len(), path.display());
    if left_out > 0 && kept.v.is_empty() {
        anyhow::bail!("{}: no row has φ ≤ {phi_max}", path.display());
    }
    Ok(kept)
}

fn eos_fit(path: &Path, phi_max: Option<f64>, analyzer: &str) -> anyhow::Result<(EosTable, SmoothEos)> {
    let t = read_eos(path, phi_max, analyzer)?;
    let e = SmoothEos::fit(&t.v, &t.p, t.p_err.as_deref()).with_context(|| format!("fitting the EOS in {}", path.display()))?;
    Ok((t, e))
}



/// `--method` of `analyze maxwell`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    Gp,
    Chebyshev,
}

impl From<&MethodArg> for EosMethod {
    fn from(m: &MethodArg) -> EosMethod {
        match m {
            MethodArg::Gp => EosMethod::Gp,
            MethodArg::Chebyshev => EosMethod::Chebyshev,
        }
    }
}


fn print_maxwell(r: &MaxwellResult) {
    // The nine quantities by their JSON keys (docs/glossary.md), in `Quantities` order.
    let labels = [
        ("p_ea_pa", "Pa"),
        ("v_liquid", ""),
        ("v_gas", ""),
        ("phi_liquid", ""),
        ("phi_gas", ""),
        ("v_spinodal_liquid", ""),
        ("v_spinodal_gas", ""),
        ("p_spinodal_liquid_pa", "Pa"),
        ("p_spinodal_gas_pa", "Pa"),
    ];
    let rows = r.value.quantities().named().into_iter().zip(r.errors.named()).zip(r.stat_errors.named()).zip(r.model_errors.named());
    for ((n, u), ((((_, v), (_, e)), (_, stat)), (_, model))) in labels.iter().zip(rows) {
        println!("{n:<21} {:>24}  (statistical {}, model {})", pm::pm_unit(v, e, u), pm::sig(stat, 2), pm::sig(model, 2));
    }
    println!(
        "fit: {} ({}), {} points, chi2/dof {:.3} with {:.1} effective parameters; errors from {} {} ({}; {} without a loop)",
        r.eos.method(),
        r.eos.label(),
        r.n_points,
        r.chi2_per_dof,
        r.effective_parameters,
        r.bootstrap_samples,
        if r.eos.degree().is_some() { "bootstrap replicates" } else { "posterior curves" },
        r.error_source,
        r.bootstrap_failures
    );
    for (k, p) in &r.alternatives {
        match p {
            Some(p) => println!("model check: {} gives p_ea_pa = {} Pa", k.name(), pm::sig(*p, 6)),
            None => println!("model check: {} finds no loop", k.name()),
        }
    }
    if let Some(s0) = r.linear_p_coex_err {
        println!("suggested new densities (σ(P_EA) now {} Pa, linearised):", pm::sig(s0, 3));
        for s in &r.suggest {
            println!("  phi = {:.5}  (v = {:.3}): σ(P_EA) -> {} Pa", s.phi, s.v, pm::sig(s.expected_p_coex_err, 3));
        }
    }
}


