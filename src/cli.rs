//! Command-line interface definitions.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "granlog", version, about = "Vibrated granular gases: simulate, record to MCAP, analyse from logs")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Args, Debug, Clone)]
pub struct ConfigSource {
    /// Built-in preset (see `granlog presets`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// TOML config file (complete, or `preset = "..."` plus overrides).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override any field with a dotted key, e.g. --set particles.volume_fraction=0.1
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the built-in presets.
    Presets {
        #[arg(long)]
        json: bool,
    },
    /// Print the full resolved config as TOML (derived values as comments).
    Config {
        #[command(flatten)]
        source: ConfigSource,
        /// Print the config a log embeds (its config.toml, as recorded);
        /// with --set or --json, resolved as `--config RUN.mcap` is.
        #[arg(long, value_name = "RUN.mcap", conflicts_with_all = ["preset", "config"])]
        from_log: Option<PathBuf>,
        /// Print {config, derived} as JSON instead.
        #[arg(long)]
        json: bool,
    },
    /// Run a simulation and record it into an MCAP log.
    Run(crate::cmd::run::RunArgs),
    /// Finish a killed or damaged log: copy everything up to its last
    /// complete chunk into a valid, finished MCAP.
    Recover {
        /// The unfinished or damaged log.
        input: PathBuf,
        /// The finished log to write.
        output: PathBuf,
        /// Overwrite an existing OUTPUT.
        #[arg(long)]
        force: bool,
        #[arg(long)]
        json: bool,
    },
    /// Write a log's topics as CSV or Parquet tables, or its particle
    /// snapshots as LAMMPS dumps or extended XYZ (OVITO, ASE, MDAnalysis).
    Export(crate::cmd::export::ExportArgs),
    /// Particle-steps per second on the LAMMPS comparison cases.
    Bench(crate::cmd::bench::BenchArgs),
    /// Analyse recorded logs (EOS, equal areas, coexistence, lever, ...).
    Analyze {
        #[command(subcommand)]
        cmd: crate::cmd::analyze::AnalyzeCommand,
    },
    /// Sweeps: plan (Slurm arrays), task, run (local pool), status, collect.
    Sweep(crate::cmd::sweep::SweepArgs),
    /// The paper's pipeline as one sweep, analysed into DIR/REPORT.md.
    Reproduce(crate::cmd::reproduce::ReproduceArgs),
    /// Every analyzer's flags as JSON, from clap's definitions (for `sweep collect`).
    #[command(name = "analyzer-flags", hide = true)]
    AnalyzerFlags,
    /// Topics, message counts, time span and run metadata of a log.
    Info {
        /// MCAP file.
        path: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

/// Checkpoint and resume options of `granlog run` (see docs/sweeps.md, "Checkpoints and `--resume`").
#[derive(Args, Debug, Clone)]
pub struct RestartArgs {
    /// Write a restart file every SECONDS of simulated time (at the first
    /// window end at or after each multiple).
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Restart file (default: OUTPUT.ckpt), replaced atomically each time.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Continue the run of this restart file into a new log (--output).
    /// The physics comes from the checkpoint: --preset, --config, --set and
    /// --seed are refused; --duration, --threads, --record and --viewer may
    /// be given.
    #[arg(long, value_name = "CHECKPOINT", conflicts_with_all = ["preset", "config", "sets", "seed"])]
    pub resume: Option<PathBuf>,
}

/// Value parsers for the numeric flags: a range error naming the allowed
/// range, rather than clap's "unexpected argument" (each such flag also has
/// `allow_negative_numbers`, so `--skip -1` reaches them).
pub mod parse {
    use std::path::PathBuf;

    fn number(s: &str) -> Result<f64, String> {
        s.trim().parse::<f64>().map_err(|_| format!("'{s}' is not a number"))
    }

    /// A duration or distance that may be zero: finite and >= 0.
    pub fn non_negative(s: &str) -> Result<f64, String> {
        match number(s)? {
            x if x.is_finite() && x >= 0.0 => Ok(x),
            x => Err(format!("{x} must be a finite number >= 0")),
        }
    }

    /// A positive, finite number (an interval).
    pub fn positive(s: &str) -> Result<f64, String> {
        match number(s)? {
            x if x.is_finite() && x > 0.0 => Ok(x),
            x => Err(format!("{x} must be a finite number > 0")),
        }
    }

    /// A positive count: an integer >= 1.
    pub fn count(s: &str) -> Result<usize, String> {
        match s.trim().parse::<i64>() {
            Ok(n) if n >= 1 => Ok(n as usize),
            Ok(n) => Err(format!("{n} must be at least 1")),
            Err(_) => Err(format!("'{s}' is not a whole number")),
        }
    }

    /// A count that may be zero (an option turned off by 0).
    pub fn count_or_zero(s: &str) -> Result<usize, String> {
        match s.trim().parse::<i64>() {
            Ok(n) if n >= 0 => Ok(n as usize),
            Ok(n) => Err(format!("{n} must be 0 or more")),
            Err(_) => Err(format!("'{s}' is not a whole number")),
        }
    }

    /// A volume fraction in (0, 1].
    pub fn fraction(s: &str) -> Result<f64, String> {
        match s.trim().parse::<f64>() {
            Ok(x) if x > 0.0 && x <= 1.0 => Ok(x),
            Ok(x) => Err(format!("{x} is not a volume fraction in (0, 1]")),
            Err(_) => Err(format!("'{s}' is not a number")),
        }
    }

    /// A figure path: its extension is checked here, before any work is done
    /// for a figure that could not be drawn.
    pub fn plot(s: &str) -> Result<PathBuf, String> {
        let p = PathBuf::from(s);
        granlog::report::plot::check_format(&p).map_err(|e| e.to_string())?;
        Ok(p)
    }
}
