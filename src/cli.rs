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
        /// Print {config, derived} as JSON instead.
        #[arg(long)]
        json: bool,
    },
    /// Run a simulation and record it into an MCAP log.
    Run {
        #[command(flatten)]
        source: ConfigSource,
        /// Output MCAP file.
        #[arg(long, short, value_name = "RUN.mcap")]
        output: PathBuf,
        /// Simulated time, s (overrides run.duration_s).
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// Random seed (overrides run.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (overrides run.threads).
        #[arg(long)]
        threads: Option<usize>,
        /// Viewer channels (overrides viewer.level): off, light (/points, /plates,
        /// /tf, /log) or full (light plus /scene spheres).
        #[arg(long, value_name = "LEVEL", value_parser = ["off", "light", "full"])]
        viewer: Option<String>,
        /// Overwrite an existing output.
        #[arg(long)]
        force: bool,
        /// No progress on stderr.
        #[arg(long)]
        quiet: bool,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// What to record: every channel (default), or /stats only, observed
        /// 8 times per window (minimal: long production runs that need the
        /// energy budget and temperatures only).
        #[arg(long, default_value = "default", value_parser = record_level)]
        record: granlog::run::RecordLevel,
        /// Serve the run live over the Foxglove WebSocket protocol, on ADDR
        /// (default 127.0.0.1:8765; port 0 picks a free one). The log is the
        /// same with or without it (docs/live-and-viewers.md).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = granlog::live::DEFAULT_ADDR)]
        live: Option<String>,
        /// The contact-search kernel: auto (time the available ones on this
        /// run's neighbour list and keep the fastest), scalar, gather-avx2 or
        /// packed-avx2. Every kernel gives the same trajectory.
        #[arg(long, value_name = "KERNEL", default_value = "auto")]
        contact_search: String,
        /// Wall-clock time of t = 0 for log times and viewer timestamps:
        /// `now` or UTC RFC 3339 (2026-12-17T09:30:00Z). Without it log
        /// times start at 0 (1970 in a viewer) and logs are bit-identical
        /// run to run; with it the `run` metadata holds `start_time` and
        /// `start_time_ns`, which granlog's readers subtract again.
        #[arg(long, value_name = "TIME")]
        start_time: Option<String>,
        #[command(flatten)]
        restart: RestartArgs,
    },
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
    /// Particle-steps per second on the LAMMPS comparison cases.
    Bench {
        /// Cases to run (default: all): small-0.08, small-0.2, long-0.08.
        #[arg(long = "case")]
        cases: Vec<String>,
        /// Thread counts to measure (default: 1 and 2).
        #[arg(long = "threads")]
        threads: Vec<usize>,
        /// Particle-steps per measurement (steps = this / N).
        #[arg(long, default_value_t = 2e8)]
        particle_steps: f64,
        /// Steps before timing starts.
        #[arg(long, default_value_t = 2000)]
        warmup: u64,
        /// Also time the run loop with recording (off = stepping only).
        #[arg(long, value_delimiter = ',', default_value = "off")]
        record: Vec<String>,
        /// Extra config overrides for every case.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Ensemble mode: this many independent single-threaded cells at once.
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
        ensemble: Option<u16>,
        /// Measurements per case; the median is reported (a shared or
        /// virtual machine varies by 10-20% between runs).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
        repeat: u32,
        /// Contact-search kernels to measure, side by side (auto, scalar,
        /// gather-avx2, packed-avx2; comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "auto", value_name = "KERNEL")]
        contact_search: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Analyse recorded logs (EOS, equal areas, coexistence, lever, ...).
    Analyze {
        #[command(subcommand)]
        cmd: crate::analyze_cli::AnalyzeCommand,
    },
    /// Sweeps: plan (Slurm arrays), task, run (local pool), status, collect.
    Sweep(granlog::sweep::cli::SweepArgs),
    /// The paper's pipeline as one sweep, analysed into DIR/REPORT.md.
    Reproduce(granlog::sweep::cli::ReproduceArgs),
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

/// `--record`: one of `RecordLevel::NAMES` (the sim crate knows no clap).
fn record_level(s: &str) -> Result<granlog::run::RecordLevel, String> {
    s.parse()
}
