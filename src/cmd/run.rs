//! `granlog run`: resolve the config (or a checkpoint), record into MCAP
//! (and serve it live with `--live`), print the summary.

use super::resolve;
use crate::cli::{ConfigSource, RestartArgs};
use clap::Args;
use granlog::live::LiveSink;
use granlog::record::{McapSink, Recorder, Sink};
use granlog::step::Simulation;
use granlog::analysis::json::to_string_sorted;
use granlog::{Error, checkpoint, run};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

/// `granlog run`: its flags.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Output MCAP file.
    #[arg(long, short, value_name = "RUN.mcap")]
    pub output: PathBuf,
    /// Simulated time, s (overrides run.duration_s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Random seed (overrides run.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (overrides run.threads; default: as many as the CPUs
    /// this process may run on, its CPU affinity set).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Viewer channels (overrides viewer.level): off, light (/points, /plates,
    /// /tf, /log) or full (light plus /scene spheres).
    #[arg(long, value_name = "LEVEL", value_parser = ["off", "light", "full"])]
    pub viewer: Option<String>,
    /// Overwrite an existing output.
    #[arg(long)]
    pub force: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object (with `status` and `dt_s`).
    #[arg(long)]
    pub json: bool,
    /// Thermo lines every S simulated seconds (at the first window end at
    /// or after each multiple): step, time_s, temperature_j, p_pa,
    /// kinetic_energy_j, max_overlap_d, aligned as LAMMPS prints them, on
    /// stderr (diagnostics; the log is unchanged). Printed with --quiet too.
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::cli::parse::positive)]
    pub thermo: Option<f64>,
    /// What to record: every channel (default), or /stats only, observed
    /// 8 times per window (minimal: long production runs that need the
    /// energy budget and temperatures only).
    #[arg(long, default_value = "default", value_parser = record_level)]
    pub record: granlog::run::RecordLevel,
    /// Serve the run live over the Foxglove WebSocket protocol, on ADDR
    /// (default 127.0.0.1:8765; port 0 picks a free one). The log is the
    /// same with or without it (docs/live-and-viewers.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = granlog::live::DEFAULT_ADDR)]
    pub live: Option<String>,
    /// The contact-search kernel: auto (time the available ones on this
    /// run's neighbour list and keep the fastest), scalar, gather-avx2 or
    /// packed-avx2. Every kernel gives the same trajectory.
    #[arg(long, value_name = "KERNEL", default_value = "auto")]
    pub contact_search: String,
    /// The dynamics (overrides engine.kind): soft (spring-dashpot DEM) or
    /// event (event-driven hard spheres).
    #[arg(long, value_name = "ENGINE", value_parser = ["soft", "event"])]
    pub engine: Option<String>,
    /// Wall-clock time of t = 0 for log times and viewer timestamps:
    /// `now` or UTC RFC 3339 (2026-12-17T09:30:00Z). Without it log
    /// times start at 0 (1970 in a viewer) and logs are bit-identical
    /// run to run; with it the `run` metadata holds `start_time` and
    /// `start_time_ns`, which granlog's readers subtract again.
    #[arg(long, value_name = "TIME")]
    pub start_time: Option<String>,
    #[command(flatten)]
    pub restart: RestartArgs,
}

/// `--record`: one of `RecordLevel::NAMES` (the sim crate knows no clap).
fn record_level(s: &str) -> Result<granlog::run::RecordLevel, String> {
    s.parse()
}

/// `--start-time` as ns since 1970: `now`, or UTC RFC 3339.
fn start_time_ns(s: &str) -> Result<u64, Error> {
    let t = if s == "now" {
        std::time::SystemTime::now()
    } else {
        humantime::parse_rfc3339_weak(s).map_err(|e| {
            Error::config("--start-time", format!("'{s}' is not `now` or a UTC RFC 3339 time such as 2026-12-17T09:30:00Z ({e})"))
        })?
    };
    let ns = t.duration_since(std::time::UNIX_EPOCH).map_err(|_| Error::config("--start-time", format!("'{s}' is before 1970")))?.as_nanos();
    u64::try_from(ns).map_err(|_| Error::config("--start-time", format!("'{s}' is beyond 2554")))
}

/// `--contact-search` as a request, or a config error naming the flag.
pub fn kernel_request(name: &str) -> Result<granlog::step::kernels::KernelRequest, Error> {
    granlog::step::kernels::KernelRequest::parse(name).map_err(|e| Error::config("--contact-search", e))
}

/// More threads than CPUs take turns on them: warn, and say why.
fn warn_if_oversubscribed(threads: usize) {
    let cpus = granlog::config::available_cpus();
    if threads > cpus {
        eprintln!(
            "granlog: warning: {threads} threads, but this process may run on {cpus} CPU{} (its CPU affinity set: \
             taskset, a Slurm job's cpuset): the threads take turns, so the run is no faster than on {cpus} (the log is the same)",
            if cpus == 1 { "" } else { "s" }
        );
    }
}

/// Seconds as h:mm:ss (or "?" before the first step).
pub(super) fn clock(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let s = s.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// A run shorter than one sampling window records no /pressure, /density
/// or /interface window, which the analyzers would only report later.
fn warn_if_shorter_than_a_window(cfg: &granlog::config::RunConfig) {
    if cfg.steps_total < cfg.steps_per_window {
        let window_s = cfg.steps_per_window as f64 * cfg.dt_s;
        eprintln!(
            "granlog: warning: the run ({:.4} s) is shorter than one sampling window ({window_s:.4} s): the log will hold no /pressure, /density or /interface window; give --duration {window_s:.4} or more (the analyzers also skip a transient, 10 drive periods by default)",
            cfg.steps_total as f64 * cfg.dt_s
        );
    }
}

/// The `--set`s the run's own flags stand for, after the user's.
fn flag_overrides(a: &RunArgs) -> anyhow::Result<Vec<String>> {
    let mut extra = Vec::new();
    if let Some(d) = a.duration {
        extra.push(format!("run.duration_s={d:?}"));
    }
    if let Some(s) = a.seed {
        extra.push(format!("run.seed={s}"));
    }
    if let Some(t) = a.threads {
        extra.push(format!("run.threads={t}"));
    }
    if let Some(e) = &a.engine {
        extra.push(format!("engine.kind={e}"));
    }
    if let Some(v) = a.viewer.as_deref() {
        if v != "off" && a.record == run::RecordLevel::Minimal {
            return Err(Error::config("--viewer", format!("'{v}' needs --record default: --record minimal writes /stats only")).into());
        }
        extra.push(format!("viewer.level={v}"));
    }
    Ok(extra)
}

/// Refuses an existing output without --force, after the config and the
/// checkpoint settings were checked (their errors come first).
fn refuse_existing(a: &RunArgs) -> anyhow::Result<()> {
    if a.output.exists() && !a.force {
        return Err(Error::OutputExists(a.output.clone()).into());
    }
    Ok(())
}

/// The soft-engine simulation to run, fresh or resumed from a checkpoint,
/// with its checkpoint hooks; None when the event engine was asked for
/// (by config or by its checkpoint) and has run already.
fn soft_start(a: &RunArgs, extra: &[String], origin_ns: Option<u64>) -> anyhow::Result<Option<(Simulation, checkpoint::Hooks)>> {
    let (output, restart, force) = (a.output.as_path(), &a.restart, a.force);
    let hooks = |cfg: &granlog::config::RunConfig| checkpoint::Hooks::new(cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force);
    if let Some(ck) = restart.resume.as_deref().filter(|ck| checkpoint::is_event(ck).unwrap_or(false)) {
        let resumed = checkpoint::resume_event(ck, extra)?;
        let h = hooks(&resumed.sim.cfg)?.resumed_from_event(&resumed);
        super::run_event::run(a, resumed.sim, h, origin_ns)?;
        return Ok(None);
    }
    if let Some(ck) = &restart.resume {
        let resumed = checkpoint::resume(ck, extra)?;
        let h = hooks(&resumed.sim.cfg)?.resumed_from(&resumed);
        refuse_existing(a)?;
        return Ok(Some((resumed.sim, h)));
    }
    let cfg = resolve(&a.source, extra)?;
    let h = hooks(&cfg)?;
    refuse_existing(a)?;
    // Place particles before touching the output: a refused run writes nothing.
    if cfg.engine == granlog::config::EngineKind::Event {
        super::run_event::run(a, granlog::event::EventSim::new(cfg)?, h, origin_ns)?;
        return Ok(None);
    }
    Ok(Some((Simulation::new(cfg)?, h)))
}

/// The output sink, behind a live view if `--live` asked for one. The
/// server listens before the output is created: a taken port leaves no file
/// behind.
pub(super) fn open_sink(a: &RunArgs, live_note: &str) -> anyhow::Result<Box<dyn Sink>> {
    let live_opts = granlog::live::LiveOptions::default();
    let server = a.live.as_deref().map(|addr| granlog::live::LiveServer::start(addr, &live_opts)).transpose()?;
    let mcap = McapSink::create(&a.output, a.force)?;
    Ok(match server {
        Some(server) => {
            eprintln!("granlog: live view on ws://{}{live_note}", server.local_addr());
            Box::new(LiveSink::new(mcap, server, &live_opts))
        }
        None => Box::new(mcap),
    })
}

/// Calls `f` with `sink`, or with `sink` behind the `--thermo` printer,
/// which reads the thermo lines from the recorded messages.
pub(super) fn with_thermo<R>(sink: &mut dyn Sink, a: &RunArgs, bar: &indicatif::ProgressBar, f: impl FnOnce(&mut dyn Sink) -> R) -> R {
    match a.thermo {
        Some(every) => f(&mut super::thermo::ThermoSink::new(sink, every, bar.clone())),
        None => f(sink),
    }
}

/// A progress bar on a terminal, hidden otherwise or with --quiet.
fn progress_bar(quiet: bool, steps: u64) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(steps);
    b.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}%  t = {msg}  ETA {eta}")
            .expect("valid template"),
    );
    b
}

/// The run's result, or its error once the user was told that the log is
/// finished up to an instability (with the `--json` line for it).
pub(super) fn unless_unstable<T>(result: Result<T, granlog_sim::Error>, a: &RunArgs, dt_s: f64) -> anyhow::Result<T> {
    match result {
        Ok(r) => Ok(r),
        Err(e @ granlog_sim::Error::Unstable { .. }) => {
            eprintln!("granlog: the log {} is finished and readable up to the failure", a.output.display());
            if a.json {
                println!("{}", serde_json::to_string(&UnstableJson::new(&a.output, dt_s, &e))?);
            }
            Err(e.into())
        }
        Err(e) => Err(e.into()),
    }
}

/// Runs and records one simulation (`granlog run`).
pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    // The output is checked before any work: a directory, a missing
    // directory or an existing file is refused at once.
    granlog::schema::atomic::check_output(&a.output, a.force)?;
    let kernels = kernel_request(&a.contact_search)?;
    let origin_ns = a.start_time.as_deref().map(start_time_ns).transpose()?;
    let extra = flag_overrides(a)?;
    let Some((mut sim, mut hooks)) = soft_start(a, &extra, origin_ns)? else { return Ok(()) };
    if kernels != granlog::step::kernels::KernelRequest::Auto {
        sim.set_kernels(kernels);
    }
    let cfg = sim.cfg.clone();
    warn_if_oversubscribed(cfg.threads);
    if a.restart.resume.is_none() && !a.quiet {
        warn_if_shorter_than_a_window(&cfg);
    }
    let mut sink = open_sink(a, " (Foxglove WebSocket: in Foxglove or Lichtblick, Open connection)")?;
    let bar = progress_bar(a.quiet, cfg.steps_total);
    let result = with_thermo(&mut *sink, a, &bar, |target| -> anyhow::Result<_> {
        let mut rec = Recorder::new(target, run::channels_for(&cfg, a.record), Duration::from_secs_f64(cfg.flush_interval_s))?;
        if let Some(ns) = origin_ns {
            rec.set_time_origin_ns(ns);
        }
        let plain = !a.quiet && !std::io::stderr().is_terminal();
        let mut next_report = 0.1;
        let started = std::time::Instant::now();
        let mut progress = |done: u64, total: u64, t: f64| {
            let rate = done as f64 / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_position(done);
            bar.set_message(format!("{t:.4} s  {:.3e} steps/s", rate));
            let frac = done as f64 / total as f64;
            if plain && frac >= next_report {
                // A log file or a batch job's stderr: elapsed time and ETA as the bar shows them.
                let elapsed = started.elapsed().as_secs_f64();
                let eta = if done > 0 { elapsed * (total - done) as f64 / done as f64 } else { f64::NAN };
                eprintln!("granlog: {:>3.0}%  t = {t:.4} s  {rate:.3e} steps/s  elapsed {}  ETA {}", frac * 100.0, clock(elapsed), clock(eta));
                next_report += 0.1;
            }
        };
        eprintln!("granlog: {} particles, dt = {:.3e} s, {} steps, writing {}", cfg.n_particles, cfg.dt_s, cfg.steps_total, a.output.display());
        Ok(run::run_with(sim, rec, &mut progress, &mut hooks).map(|(summary, _)| summary))
    })?;
    bar.finish_and_clear();
    // Closes the live view (after at most about a second of sending the last messages).
    drop(sink);
    let summary = unless_unstable(result, a, cfg.dt_s)?;
    print_summary(&summary, a, cfg.dt_s)
}

/// The soft run's summary: one JSON line with --json, a table otherwise.
fn print_summary(summary: &run::RunSummary, a: &RunArgs, dt_s: f64) -> anyhow::Result<()> {
    let output = a.output.as_path();
    if a.json {
        println!("{}", to_string_sorted(&RunJson { summary, output: output.display().to_string(), status: "complete", dt_s })?);
    } else {
        println!("output               {}", output.display());
        println!("particles            {}", summary.n_particles);
        println!("steps                {}", summary.steps);
        println!("simulated time       {:.6} s", summary.sim_time_s);
        println!("wall time            {:.3} s", summary.wall_time_s);
        println!("particle-steps/s     {:.3e}", summary.particle_steps_per_s);
        println!("neighbour rebuilds   {}", summary.neighbour_rebuilds);
        println!("messages             {}", summary.messages);
        let total = summary.timings.total().as_secs_f64().max(1e-12);
        for (name, d) in summary.timings.as_rows() {
            println!("  {:<18} {:>8.3} s  {:>5.1}%", name, d.as_secs_f64(), 100.0 * d.as_secs_f64() / total);
        }
    }
    Ok(())
}

/// The line `run --json` prints for a finished run: its summary, where the
/// log went and the step (keys sorted, as scripts read them).
#[derive(serde::Serialize)]
pub(crate) struct RunJson<'a, S: serde::Serialize> {
    #[serde(flatten)]
    pub summary: &'a S,
    pub output: String,
    pub status: &'static str,
    pub dt_s: f64,
}

/// The line `run --json` prints for a run stopped by an instability
/// (fields in the sorted order of their keys).
#[derive(serde::Serialize)]
pub(crate) struct UnstableJson {
    pub dt_s: f64,
    pub error: String,
    pub output: String,
    pub status: &'static str,
}

impl UnstableJson {
    pub fn new(output: &std::path::Path, dt_s: f64, e: &dyn std::error::Error) -> Self {
        UnstableJson { dt_s, error: e.to_string(), output: output.display().to_string(), status: "unstable" }
    }
}
