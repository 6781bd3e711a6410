//! `granlog export`: a log's topics as files other tools open. Tables
//! (scalar topics, one row per message; profiles, one row per window and
//! bin) as CSV or Parquet, with the columns of `replay::columns` (the
//! Python package's); particle snapshots as LAMMPS dumps or extended XYZ
//! for OVITO, ASE and MDAnalysis (docs/export.md).

mod particles;
mod table;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use granlog::replay::columns::{self, Bins};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated table, header row of `<quantity>_<unit>` names.
    Csv,
    /// Parquet table (zstd), each field's unit in its Arrow field metadata.
    Parquet,
    /// LAMMPS text dump (`dump custom`): every snapshot, box and plates as the bounds.
    LammpsDump,
    /// Extended XYZ: every snapshot, Lattice/Origin/pbc and plate heights per frame.
    Extxyz,
}

impl Format {
    /// The name `--format` takes.
    fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
            Format::LammpsDump => "lammps-dump",
            Format::Extxyz => "extxyz",
        }
    }
    fn particles(self) -> bool {
        matches!(self, Format::LammpsDump | Format::Extxyz)
    }
    /// The extension a default output name gets, and the ones accepted.
    fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::Csv => &["csv"],
            Format::Parquet => &["parquet", "pq"],
            Format::LammpsDump => &["dump", "lammpstrj"],
            Format::Extxyz => &["extxyz", "xyz"],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BinsArg {
    /// /density's 1 d bins (/pressure has only its 5 d bins).
    Fine,
    /// /density's 5 d bins.
    Coarse,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[arg(value_name = "RUN.mcap")]
    pub input: PathBuf,
    #[arg(long, value_enum)]
    pub format: Format,
    /// Topic: /pressure, /stats, /wall, /interface (scalar, one row per
    /// message) or /density (profile) for csv and parquet (default
    /// /pressure); /particles for lammps-dump and extxyz.
    #[arg(long, value_name = "TOPIC")]
    pub topic: Option<String>,
    /// The binned fields of the topic (/pressure's 5 d profile), one row per window and bin.
    #[arg(long)]
    pub profile: bool,
    /// Which /density bins.
    #[arg(long, value_enum, default_value = "fine")]
    pub bins: BinsArg,
    /// Output file (default: RUN.<topic>.<ext> beside the log).
    #[arg(long, short, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    pub force: bool,
}

/// What to export: a table or the particle snapshots.
enum Source {
    Scalar(String),
    Profile(String, Bins),
    Particles,
}

fn source(a: &ExportArgs) -> anyhow::Result<Source> {
    if a.format.particles() {
        match a.topic.as_deref() {
            None | Some("/particles") => return Ok(Source::Particles),
            Some(t) => bail!(granlog::Error::config("--topic", format!("{t}: --format {} exports /particles only", a.format.name()))),
        }
    }
    let topic = a.topic.clone().unwrap_or_else(|| "/pressure".into());
    let bins = if a.bins == BinsArg::Coarse { Bins::Coarse } else { Bins::Fine };
    let names = |list: &[granlog::replay::Topic]| list.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ");
    if topic == "/density" || a.profile {
        if !columns::PROFILE_TOPICS.iter().any(|t| t.name() == topic) {
            bail!(granlog::Error::config("--topic", format!("{topic} has no profile (profiles: {})", names(&columns::PROFILE_TOPICS))));
        }
        return Ok(Source::Profile(topic, bins));
    }
    if topic == "/particles" {
        bail!(granlog::Error::config("--topic", "/particles are exported with --format lammps-dump or extxyz"));
    }
    if !columns::SCALAR_TOPICS.iter().any(|t| t.name() == topic) {
        bail!(granlog::Error::config(
            "--topic",
            format!("'{topic}' is not a table topic (scalar: {}; profiles: {})", names(&columns::SCALAR_TOPICS), names(&columns::PROFILE_TOPICS))
        ));
    }
    Ok(Source::Scalar(topic))
}

fn default_output(a: &ExportArgs, src: &Source) -> PathBuf {
    let stem = a.input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
    let what = match src {
        Source::Scalar(t) => t.trim_start_matches('/').to_string(),
        Source::Profile(t, b) => format!("{}-profile{}", t.trim_start_matches('/'), if *b == Bins::Coarse { "-coarse" } else { "" }),
        Source::Particles => "particles".into(),
    };
    a.input.with_file_name(format!("{stem}.{what}.{}", a.format.extensions()[0]))
}

/// Refuses, before any work, an output that cannot or should not be written.
fn check_output(out: &Path, a: &ExportArgs) -> anyhow::Result<()> {
    let cfg = |m: String| granlog::Error::config("--output", m);
    if out.is_dir() {
        bail!(cfg(format!("{} is a directory; give a file name", out.display())));
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        bail!(cfg(format!("directory {} does not exist", parent.display())));
    }
    if let (Ok(i), Ok(o)) = (a.input.canonicalize(), out.canonicalize()) {
        if i == o {
            bail!(cfg(format!("{} is the input log", out.display())));
        }
    }
    let ext = out.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    let all = [Format::Csv, Format::Parquet, Format::LammpsDump, Format::Extxyz];
    if ext == "mcap" {
        bail!(cfg(format!("{} ends in .mcap, but --format {} does not write a log", out.display(), a.format.name())));
    }
    if let Some(other) = all.iter().find(|f| **f != a.format && f.extensions().contains(&ext.as_str())) {
        bail!(cfg(format!(
            "{} has the extension of {}, but --format is {} (use .{})",
            out.display(),
            other.name(),
            a.format.name(),
            a.format.extensions()[0]
        )));
    }
    if out.exists() && !a.force {
        bail!(granlog::Error::OutputExists(out.to_path_buf()));
    }
    Ok(())
}

pub fn run(a: &ExportArgs) -> anyhow::Result<()> {
    let src = source(a)?;
    let out = a.output.clone().unwrap_or_else(|| default_output(a, &src));
    check_output(&out, a)?;
    // Open the log first: a wrong kind of input is named before anything is written.
    let log = granlog::replay::Log::open(&a.input)?;
    let meta = log.meta().clone();
    drop(log);
    let ctx = || format!("exporting {} to {}", a.input.display(), out.display());
    let what = match &src {
        Source::Particles => {
            let n = particles::write(&a.input, &meta, a.format, &out, a.force).with_context(ctx)?;
            format!("{n} snapshots of {} particles", meta.n_particles)
        }
        Source::Scalar(t) => {
            let tab = columns::scalar_table(&a.input, t)?;
            table::write(&tab, &meta, t, &a.input, a.format, &out, a.force).with_context(ctx)?;
            format!("{} rows of {t}, {} columns", tab.rows(), tab.columns.len())
        }
        Source::Profile(t, b) => {
            let p = columns::profiles(&a.input, t, *b)?;
            let tab = p.long_table();
            table::write(&tab, &meta, t, &a.input, a.format, &out, a.force).with_context(ctx)?;
            format!("{} windows × {} bins of {t}", p.t_s.len(), p.x_m.len())
        }
    };
    eprintln!("granlog: wrote {} ({what})", out.display());
    Ok(())
}
