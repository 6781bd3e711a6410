#![forbid(unsafe_code)]
mod analyze_cli;
mod cli;

use anyhow::Context;
use clap::Parser;
use cli::{Cli, Command, ConfigSource};
use granlog::config::{self, RunConfig};
use granlog::live::LiveSink;
use granlog::record::{McapSink, Recorder, Sink};
use granlog::step::Simulation;
use granlog::{Error, checkpoint, replay, run};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Duration;

fn resolve(source: &ConfigSource, extra: &[String]) -> granlog::Result<RunConfig> {
    let mut sets = source.sets.clone();
    sets.extend_from_slice(extra);
    let raw = config::load(source.preset.as_deref(), source.config.as_deref(), &sets)?;
    config::resolve(raw)
}

fn cmd_presets(json: bool) -> anyhow::Result<()> {
    if json {
        let v: Vec<_> = config::PRESETS.iter().map(|p| serde_json::json!({"name": p.name, "summary": p.summary})).collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for p in config::PRESETS {
            println!("{:<12} {}", p.name, p.summary);
        }
    }
    Ok(())
}

fn cmd_config(source: &ConfigSource, json: bool) -> anyhow::Result<()> {
    let cfg = resolve(source, &[])?;
    if json {
        let derived: serde_json::Map<String, serde_json::Value> = cfg
            .derived_summary()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.parse::<f64>().map(serde_json::Value::from).unwrap_or(serde_json::Value::String(v))))
            .collect();
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({"config": cfg.raw, "derived": derived}))?);
    } else {
        print!("{}", config::to_toml(&cfg)?);
    }
    Ok(())
}

fn cmd_bench(
    cases: &[String],
    threads: &[usize],
    particle_steps: f64,
    warmup: u64,
    record: &[String],
    sets: &[String],
    ensemble: Option<u16>,
    repeat: u32,
    contact_search: &[String],
    json: bool,
) -> anyhow::Result<()> {
    use granlog::bench;
    let kernels: Vec<_> = contact_search.iter().map(|k| kernel_request(k)).collect::<Result<_, _>>()?;
    let range = |r: &bench::BenchResult| {
        let (lo, hi) = r.repeats.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        if r.repeats.len() > 1 { format!(", median of {}: {lo:.3e}..{hi:.3e}", r.repeats.len()) } else { String::new() }
    };
    let speedup = |r: &bench::BenchResult, over: &str| match r.speedup {
        Some(x) if r.paired_speedups.len() > 1 => {
            let (lo, hi) = r.paired_speedups.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            format!("\n            speed-up over {over}: {x:.2}x (median of {} back-to-back pairs: {lo:.2}..{hi:.2})", r.paired_speedups.len())
        }
        Some(x) => format!("\n            speed-up over {over}: {x:.2}x"),
        None => String::new(),
    };
    let selected: Vec<_> = if cases.is_empty() {
        bench::CASES.to_vec()
    } else {
        cases
            .iter()
            .map(|c| {
                bench::CASES.iter().find(|k| k.0 == c).copied().ok_or_else(|| {
                    Error::config("--case", format!("unknown case '{c}'; cases: small-0.08, small-0.2, long-0.08"))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let threads = if threads.is_empty() { vec![1, 2] } else { threads.to_vec() };
    let levels: Vec<Option<run::RecordLevel>> = record
        .iter()
        .map(|r| match r.as_str() {
            "off" => Ok(None),
            other => other.parse().map(Some).map_err(|_| Error::config("--record", format!("'{other}' is not off, minimal or default"))),
        })
        .collect::<Result<_, _>>()?;
    let dir = std::env::temp_dir();
    let mut results = Vec::new();
    if let Some(copies) = ensemble.map(usize::from) {
        for (name, preset, phi) in selected {
            let cfgs = (1..=copies as u64)
                .map(|seed| {
                    let mut extra = sets.to_vec();
                    extra.extend(["run.threads=1".to_string(), format!("run.seed={seed}")]);
                    bench::lammps_matched(preset, phi, &extra)
                })
                .collect::<granlog::Result<Vec<_>>>()?;
            let steps = ((particle_steps / cfgs[0].n_particles as f64).round() as u64).max(10);
            let sizes: Vec<usize> = if copies > 1 { vec![1, copies] } else { vec![1] };
            eprintln!("bench: {name}, ensembles of {sizes:?} cells, {steps} steps each, {repeat} time(s)");
            let mut measured =
                bench::round_robin(repeat, sizes.len(), |k| bench::bench_ensemble(cfgs[..sizes[k]].to_vec(), warmup, steps, name))?;
            for r in &measured {
                if !json {
                    println!(
                        "{:<11} N = {:>6}  ensemble of {}  {:>10.3e} particle-steps/s  ({:.2} s{}){}",
                        r.case,
                        r.n_particles,
                        r.threads,
                        r.particle_steps_per_s,
                        r.wall_s,
                        range(r),
                        speedup(r, "one cell")
                    );
                }
            }
            results.append(&mut measured);
        }
        if json {
            println!("{}", serde_json::to_string_pretty(&results)?);
        }
        return Ok(());
    }
    for (name, preset, phi) in selected {
        for level in &levels {
            let label = level.map_or("off", run::RecordLevel::name);
            let mut variants = Vec::new();
            for &t in &threads {
                for (&kernel, kernel_name) in kernels.iter().zip(contact_search) {
                    let mut extra = sets.to_vec();
                    extra.push(format!("run.threads={t}"));
                    let cfg = bench::lammps_matched(preset, phi, &extra)?;
                    let steps = ((particle_steps / cfg.n_particles as f64).round() as u64).max(10);
                    eprintln!(
                        "bench: {name}, {} particles, {t} thread(s), contact search {kernel_name}, record {label}, {steps} steps, {repeat} time(s)",
                        cfg.n_particles
                    );
                    variants.push((cfg, steps, kernel));
                }
            }
            let mut measured = bench::round_robin(repeat, variants.len(), |k| {
                let (cfg, steps, kernel) = &variants[k];
                bench::bench_case(cfg.clone(), *kernel, warmup, *steps, *level, &dir, name)
            })?;
            for r in &measured {
                if !json {
                    println!(
                        "{:<11} N = {:>6}  threads {}  record {:<8} {:>10.3e} particle-steps/s  ({:.2} s{}){}",
                        r.case,
                        r.n_particles,
                        r.threads,
                        r.record,
                        r.particle_steps_per_s,
                        r.wall_s,
                        range(r),
                        speedup(r, "the first variant")
                    );
                    println!("            kernels: {}", r.kernels.summary());
                    let total = r.timings.total().as_secs_f64().max(1e-12);
                    let phases: Vec<String> = r
                        .timings
                        .as_rows()
                        .iter()
                        .map(|(k, d)| format!("{k} {:.1}%", 100.0 * d.as_secs_f64() / total))
                        .collect();
                    println!("            {}", phases.join(", "));
                }
            }
            results.append(&mut measured);
        }
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
/// The flags of `run` that override the config or choose kernels.
struct RunFlags<'a> {
    duration: Option<f64>,
    seed: Option<u64>,
    threads: Option<usize>,
    viewer: Option<&'a str>,
    contact_search: &'a str,
    start_time: Option<&'a str>,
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
fn kernel_request(name: &str) -> Result<granlog::step::kernels::KernelRequest, Error> {
    granlog::step::kernels::KernelRequest::parse(name).map_err(|e| Error::config("--contact-search", e))
}

#[allow(clippy::too_many_arguments)]
fn cmd_run(
    source: &ConfigSource,
    output: &std::path::Path,
    flags: RunFlags,
    force: bool,
    quiet: bool,
    json: bool,
    record: run::RecordLevel,
    restart: &cli::RestartArgs,
    live: Option<&str>,
) -> anyhow::Result<()> {
    let RunFlags { duration, seed, threads, viewer, contact_search, start_time } = flags;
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
    if let Some(v) = viewer {
        if v != "off" && record == run::RecordLevel::Minimal {
            return Err(Error::config("--viewer", format!("'{v}' needs --record default: --record minimal writes /stats only")).into());
        }
        extra.push(format!("viewer.level={v}"));
    }
    let (sim, mut hooks) = if let Some(ck) = &restart.resume {
        let resumed = checkpoint::resume(ck, &extra)?;
        let h = checkpoint::Hooks::new(&resumed.sim.cfg, output, restart.checkpoint_every, restart.checkpoint.clone(), force)?;
        let h = h.resumed_from(&resumed);
        (resumed.sim, h)
    } else {
        let cfg = resolve(source, &extra)?;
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
    let mut rec = Recorder::new(&mut *sink, run::channels_for(&cfg, record), Duration::from_secs_f64(cfg.flush_interval_s))?;
    if let Some(ns) = origin_ns {
        rec.set_time_origin_ns(ns);
    }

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
    let plain = !quiet && !std::io::stderr().is_terminal();
    let mut next_report = 0.1;
    let started = std::time::Instant::now();
    let mut progress = |done: u64, total: u64, t: f64| {
        let rate = done as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_position(done);
        bar.set_message(format!("{t:.4} s  {:.3e} steps/s", rate));
        let frac = done as f64 / total as f64;
        if plain && frac >= next_report {
            eprintln!("granlog: {:>3.0}%  t = {t:.4} s  {rate:.3e} steps/s", frac * 100.0);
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
        Err(e @ Error::Unstable { .. }) => {
            eprintln!("granlog: the log {} is finished and readable up to the failure", output.display());
            return Err(e.into());
        }
        Err(e) => return Err(e.into()),
    };
    if json {
        let mut v = serde_json::to_value(&summary)?;
        v["output"] = serde_json::Value::String(output.display().to_string());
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

fn cmd_info(path: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let info = replay::info::info(path)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("file        {}", info.path);
    println!("status      {}", info.status);
    if !info.finished {
        println!(
            "            unfinished: read up to the last complete chunk ({}); `granlog recover` can finish it",
            info.read.stopped_by.as_deref().unwrap_or("no footer")
        );
    }
    println!("bytes       {}", info.bytes);
    if let Some(s) = &info.storage {
        let comp = if s.compression.iter().all(|c| c.is_empty()) { "none".to_string() } else { s.compression.join(", ") };
        println!(
            "storage     {} chunks, compression {comp}, {} bytes compressed from {} ({:.1}%)",
            s.chunks,
            s.chunk_bytes_compressed,
            s.chunk_bytes_uncompressed,
            100.0 * s.chunk_bytes_compressed as f64 / (s.chunk_bytes_uncompressed as f64).max(1.0)
        );
    }
    println!("messages    {}", info.messages);
    if let (Some(a), Some(b)) = (info.start_time_s, info.end_time_s) {
        println!("time span   {a:.6} s .. {b:.6} s ({:.6} s)", b - a);
    }
    println!("topics      (payload bytes before compression; rate: messages per second of log time)");
    for t in &info.topics {
        let rate = t.rate_hz.map_or("-".to_string(), |r| format!("{} Hz", readable(&format!("{r:.4e}"))));
        println!(
            "  {:<12} {:<24} {:>8} msgs {:>12} B {:>12}  {:.6} .. {:.6} s",
            t.topic, t.schema, t.messages, t.payload_bytes, rate, t.first_time_s, t.last_time_s
        );
    }
    for (name, m) in &info.metadata {
        println!("metadata '{name}'");
        for (k, v) in m {
            println!("  {k:<24} {}", readable_list(v));
        }
    }
    if !info.attachment_sizes.is_empty() {
        println!("attachments");
        for a in &info.attachment_sizes {
            println!("  {:<24} {:<20} {} B", a.name, a.media_type, a.bytes);
        }
    }
    Ok(())
}

/// A number rounded to 10 significant digits for reading (0.28059999999999996
/// reads 0.2806); anything else unchanged. `--json` keeps the exact text.
fn readable(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() && v.contains(['.', 'e', 'E']) => {
            let r: f64 = format!("{x:.9e}").parse().unwrap_or(x);
            format!("{r}")
        }
        _ => v.to_string(),
    }
}

/// [`readable`] for each item of a comma-separated list (box_m).
fn readable_list(v: &str) -> String {
    v.split(',').map(readable).collect::<Vec<_>>().join(",")
}

fn cmd_recover(input: &std::path::Path, output: &std::path::Path, force: bool, json: bool) -> anyhow::Result<()> {
    let r = replay::recover::recover(input, output, force)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("input       {} ({} bytes, {})", r.input, r.input_bytes, if r.input_finished { "finished" } else { "unfinished" });
        if let Some(why) = &r.input_stopped_by {
            println!("            stopped by: {why}");
        }
        println!("output      {} ({} bytes, finished)", r.output, r.output_bytes);
        println!("messages    {}", r.messages);
        if let Some(t) = r.last_time_s {
            println!("last time   {t:.6} s");
        }
        println!("kept        {} schemas, {} channels, {} metadata, {} attachments", r.schemas, r.channels, r.metadata, r.attachments);
    }
    Ok(())
}

fn main() -> ExitCode {
    granlog::os::default_sigpipe();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Presets { json } => cmd_presets(*json),
        Command::Config { source, json } => cmd_config(source, *json),
        Command::Run { source, output, duration, seed, threads, viewer, force, quiet, json, record, restart, live, contact_search, start_time } => cmd_run(
            source,
            output,
            RunFlags {
                duration: *duration,
                seed: *seed,
                threads: *threads,
                viewer: viewer.as_deref(),
                contact_search,
                start_time: start_time.as_deref(),
            },
            *force,
            *quiet,
            *json,
            *record,
            restart,
            live.as_deref(),
        ),
        Command::Bench { cases, threads, particle_steps, warmup, record, sets, ensemble, repeat, contact_search, json } => {
            cmd_bench(cases, threads, *particle_steps, *warmup, record, sets, *ensemble, *repeat, contact_search, *json)
        }
        Command::Recover { input, output, force, json } => cmd_recover(input, output, *force, *json),
        Command::Analyze { cmd } => analyze_cli::run(cmd),
        Command::Sweep(args) => granlog::sweep::cli::run_sweep(args).map_err(Into::into),
        Command::Reproduce(args) => granlog::sweep::cli::run_reproduce(args).map_err(Into::into),
        Command::Info { path, json } => cmd_info(path, *json).with_context(|| format!("reading {}", path.display())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("granlog: error: {e:#}");
            let code = e.chain().find_map(|c| c.downcast_ref::<Error>()).map_or(1, Error::exit_code);
            ExitCode::from(code as u8)
        }
    }
}
