//! `granlog run`: resolve the config (or a checkpoint), record into MCAP
//! (and serve it live with `--live`), print the summary.

use super::resolve;
use crate::cli::{ConfigSource, RestartArgs};
use clap::Args;
use granlog::live::LiveSink;
use granlog::record::{McapSink, Recorder, Sink};
use granlog::step::Simulation;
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

/// Runs and records one simulation (`granlog run`).
pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    let (source, output, restart) = (&a.source, a.output.as_path(), &a.restart);
    let (duration, seed, threads, viewer) = (a.duration, a.seed, a.threads, a.viewer.as_deref());
    let (force, quiet, json, record, live) = (a.force, a.quiet, a.json, a.record, a.live.as_deref());
    let (contact_search, start_time) = (a.contact_search.as_str(), a.start_time.as_deref());
    // The output is checked before any work: a directory, a missing
    // directory or an existing file is refused at once.
    granlog::schema::atomic::check_output(output, force)?;
    let kernels = kernel_request(contact_search)?;
    let origin_ns = start_time.map(start_time_ns).transpose()?;
    let mut extra = Vec::new();
    if let Some(d) = duration {
        extra.push(format!("run.duration_s={d:?}"));
    }
    if let Some(s) = seed {
        extra.push(format!("run.seed={s}"));
    }
    if let Some(t) = threads {
        extra.push(format!("run.threads={t}"));
    }
    if let Some(e) = &a.engine {
        extra.push(format!("engine.kind={e}"));
    }
    if let Some(v) = viewer {
        if v != "off" && record == run::RecordLevel::Minimal {
            return Err(Error::config("--viewer", format!("'{v}' needs --record default: --record minimal writes /stats only")).into());
        }
        extra.push(format!("viewer.level={v}"));
    }
    if let Some(ck) = restart.resume.as_deref().filter(|ck| checkpoint::is_event(ck).unwrap_or(false)) {
        let resumed = checkpoint::resume_event(ck, &extra)?;
        let h = checkpoint::Hooks::new(&resumed.sim.cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force)?;
        let h = h.resumed_from_event(&resumed);
        return super::run_event::run(a, resumed.sim, h, origin_ns);
    }
    let (sim, mut hooks) = if let Some(ck) = &restart.resume {
        let resumed = checkpoint::resume(ck, &extra)?;
        let h = checkpoint::Hooks::new(&resumed.sim.cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force)?;
        let h = h.resumed_from(&resumed);
        (resumed.sim, h)
    } else {
        let cfg = resolve(source, &extra)?;
        if cfg.engine == granlog::config::EngineKind::Event {
            let h = checkpoint::Hooks::new(&cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force)?;
            if output.exists() && !force {
                return Err(Error::OutputExists(output.to_path_buf()).into());
            }
            // Place particles before touching the output: a refused run writes nothing.
            let sim = granlog::event::EventSim::new(cfg)?;
            return super::run_event::run(a, sim, h, origin_ns);
        }
        let h = checkpoint::Hooks::new(&cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force)?;
        if output.exists() && !force {
            return Err(Error::OutputExists(output.to_path_buf()).into());
        }
        // Place particles before touching the output: a refused run writes nothing.
        (Simulation::new(cfg)?, h)
    };
    if output.exists() && !force {
        return Err(Error::OutputExists(output.to_path_buf()).into());
    }
    let mut sim = sim;
    if kernels != granlog::step::kernels::KernelRequest::Auto {
        sim.set_kernels(kernels);
    }
    let cfg = sim.cfg.clone();
    warn_if_oversubscribed(cfg.threads);
    if restart.resume.is_none() && !quiet {
        warn_if_shorter_than_a_window(&cfg);
    }
    // Listen before creating the output: a taken port leaves no file behind.
    let live_opts = granlog::live::LiveOptions::default();
    let server = live.map(|addr| granlog::live::LiveServer::start(addr, &live_opts)).transpose()?;
    let mcap = McapSink::create(output, force)?;
    let mut sink: Box<dyn Sink> = match server {
        Some(server) => {
            eprintln!(
                "granlog: live view on ws://{} (Foxglove WebSocket: in Foxglove or Lichtblick, Open connection)",
                server.local_addr()
            );
            Box::new(LiveSink::new(mcap, server, &live_opts))
        }
        None => Box::new(mcap),
    };
    let bar = if quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(cfg.steps_total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}%  t = {msg}  ETA {eta}",
            )
            .expect("valid template"),
        );
        b
    };
    let mut thermo_sink;
    let target: &mut dyn Sink = match a.thermo {
        Some(every) => {
            thermo_sink = super::thermo::ThermoSink::new(&mut *sink, every, bar.clone());
            &mut thermo_sink
        }
        None => &mut *sink,
    };
    let mut rec = Recorder::new(target, run::channels_for(&cfg, record), Duration::from_secs_f64(cfg.flush_interval_s))?;
    if let Some(ns) = origin_ns {
        rec.set_time_origin_ns(ns);
    }
    let plain = !quiet && !std::io::stderr().is_terminal();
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
    eprintln!(
        "granlog: {} particles, dt = {:.3e} s, {} steps, writing {}",
        cfg.n_particles,
        cfg.dt_s,
        cfg.steps_total,
        output.display()
    );
    let result = run::run_with(sim, rec, &mut progress, &mut hooks).map(|(summary, _)| summary);
    bar.finish_and_clear();
    // Closes the live view (after at most about a second of sending the last messages).
    drop(sink);
    let summary = match result {
        Ok(r) => r,
        Err(e @ granlog_sim::Error::Unstable { .. }) => {
            eprintln!("granlog: the log {} is finished and readable up to the failure", output.display());
            if json {
                let v = serde_json::json!({"status": "unstable", "output": output.display().to_string(), "dt_s": cfg.dt_s, "error": e.to_string()});
                println!("{v}");
            }
            return Err(e.into());
        }
        Err(e) => return Err(e.into()),
    };
    if json {
        let mut v = serde_json::to_value(&summary)?;
        v["output"] = serde_json::Value::String(output.display().to_string());
        v["status"] = serde_json::Value::String("complete".into());
        v["dt_s"] = serde_json::json!(cfg.dt_s);
        println!("{}", serde_json::to_string(&v)?);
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
