//! `granlog bench`: particle-steps per second on the LAMMPS comparison
//! cases, variants side by side (threads, contact-search kernels,
//! recording, ensembles).

use clap::Args;
use granlog::{Error, run};

/// `granlog bench`: its flags.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Cases to run (default: all): small-0.08, small-0.2, long-0.08.
    #[arg(long = "case")]
    pub cases: Vec<String>,
    /// Thread counts to measure (default: 1 and 2).
    #[arg(long = "threads")]
    pub threads: Vec<usize>,
    /// Particle-steps per measurement (steps = this / N).
    #[arg(long, default_value_t = 2e8)]
    pub particle_steps: f64,
    /// Steps before timing starts (with `--contact-search auto`, at least
    /// the whole-step trial of the kernels).
    #[arg(long, default_value_t = 2000)]
    pub warmup: u64,
    /// Also time the run loop with recording (off = stepping only).
    #[arg(long, value_delimiter = ',', default_value = "off")]
    pub record: Vec<String>,
    /// Extra config overrides for every case.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Ensemble mode: this many independent single-threaded cells at once.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub ensemble: Option<u16>,
    /// Measurements per case; the median is reported (a shared or
    /// virtual machine varies by 10-20% between runs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Contact-search kernels to measure, side by side (auto, scalar,
    /// gather-avx2, packed-avx2; comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "auto", value_name = "KERNEL")]
    pub contact_search: Vec<String>,
    #[arg(long)]
    pub json: bool,
    /// Soft (t_c = 2e-5 s) against event engine, alternating, in
    /// simulated seconds per wall second: cases small-0.08, small-0.2,
    /// long-0.1 (--case picks among them); --repeat rounds each.
    #[arg(long)]
    pub engines: bool,
    /// With --engines: simulated seconds timed per engine and round
    /// (the soft engine gets a tenth of it).
    #[arg(long, default_value_t = 0.5)]
    pub event_seconds: f64,
}

/// `granlog bench --engines`.
fn engines(a: &BenchArgs) -> anyhow::Result<()> {
    use granlog::bench::engines::{ENGINE_CASES, round};
    let cases: Vec<_> = ENGINE_CASES.iter().filter(|c| a.cases.is_empty() || a.cases.iter().any(|n| n == c.0)).collect();
    if cases.is_empty() {
        let names: Vec<&str> = ENGINE_CASES.iter().map(|k| k.0).collect();
        return Err(Error::config("--case", format!("no engine case matches; cases: {}", names.join(", "))).into());
    }
    let mut all = Vec::new();
    for r in 0..a.repeat {
        for &&(name, preset, phi) in &cases {
            let x = round(name, preset, phi, 0.05, 0.1 * a.event_seconds, a.event_seconds)?;
            if !a.json {
                println!(
                    "round {r} {name:<11} N {:>6}  soft {:.4} s/s  event {:.4} s/s  = {:.1}x  {:.3e} events/s  {:.0} coll/particle/s  {:.0} B/particle",
                    x.n_particles,
                    x.soft_simulated_s_per_wall_s,
                    x.event_simulated_s_per_wall_s,
                    x.speedup,
                    x.events_per_s,
                    x.collisions_per_particle_per_s,
                    x.event_bytes_per_particle
                );
            }
            all.push(x);
        }
    }
    if a.json {
        println!("{}", serde_json::to_string(&all)?);
    }
    Ok(())
}

/// Measures the LAMMPS comparison cases (`granlog bench`).
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    if a.engines {
        return engines(a);
    }
    let BenchArgs { cases, threads, particle_steps, warmup, record, sets, ensemble, repeat, contact_search, json, .. } = a;
    let (particle_steps, warmup, ensemble, repeat, json) = (*particle_steps, *warmup, *ensemble, *repeat, *json);
    use granlog::bench;
    let kernels: Vec<_> = contact_search.iter().map(|k| super::run::kernel_request(k)).collect::<Result<_, _>>()?;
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
                    let names: Vec<&str> = bench::CASES.iter().map(|k| k.0).collect();
                    Error::config("--case", format!("unknown case '{c}'; cases: {}", names.join(", ")))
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
