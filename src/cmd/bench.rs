//! `granlog bench`: particle-steps per second on the LAMMPS comparison
//! cases, variants side by side (threads, contact-search kernels,
//! recording, ensembles).

use clap::Args;
use granlog::bench::{self, BenchResult};
use granlog::step::kernels::KernelRequest;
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

type Case = (&'static str, &'static str, f64);

/// The cases `--case` names (all of them by default).
fn selected_cases(cases: &[String]) -> anyhow::Result<Vec<Case>> {
    use granlog::bench::CASES;
    if cases.is_empty() {
        return Ok(CASES.to_vec());
    }
    let find = |c: &String| {
        CASES.iter().find(|k| k.0 == c).copied().ok_or_else(|| {
            let names: Vec<&str> = CASES.iter().map(|k| k.0).collect();
            Error::config("--case", format!("unknown case '{c}'; cases: {}", names.join(", ")))
        })
    };
    Ok(cases.iter().map(find).collect::<Result<_, _>>()?)
}

/// `--record` as recording levels (None: stepping only).
fn record_levels(record: &[String]) -> anyhow::Result<Vec<Option<run::RecordLevel>>> {
    let level = |r: &String| match r.as_str() {
        "off" => Ok(None),
        other => other.parse().map(Some).map_err(|_| Error::config("--record", format!("'{other}' is not off, minimal or default"))),
    };
    Ok(record.iter().map(level).collect::<Result<_, _>>()?)
}

/// The spread of a result's repeats, as ", median of n: lo..hi".
fn range(r: &BenchResult) -> String {
    let (lo, hi) = r.repeats.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    if r.repeats.len() > 1 { format!(", median of {}: {lo:.3e}..{hi:.3e}", r.repeats.len()) } else { String::new() }
}

/// A result's speed-up over the first variant, with the spread of its pairs.
fn speedup(r: &BenchResult, over: &str) -> String {
    match r.speedup {
        Some(x) if r.paired_speedups.len() > 1 => {
            let (lo, hi) = r.paired_speedups.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            format!("\n            speed-up over {over}: {x:.2}x (median of {} back-to-back pairs: {lo:.2}..{hi:.2})", r.paired_speedups.len())
        }
        Some(x) => format!("\n            speed-up over {over}: {x:.2}x"),
        None => String::new(),
    }
}

/// Steps of one measurement: `particle_steps` over N, at least 10.
fn steps_for(particle_steps: f64, n_particles: usize) -> u64 {
    ((particle_steps / n_particles as f64).round() as u64).max(10)
}

/// `--ensemble`: one cell against `copies` independent single-threaded cells at once.
fn ensembles(a: &BenchArgs, selected: &[Case], copies: usize) -> anyhow::Result<Vec<BenchResult>> {
    let mut results = Vec::new();
    for &(name, preset, phi) in selected {
        let cfgs = (1..=copies as u64)
            .map(|seed| {
                let mut extra = a.sets.to_vec();
                extra.extend(["run.threads=1".to_string(), format!("run.seed={seed}")]);
                bench::lammps_matched(preset, phi, &extra)
            })
            .collect::<granlog::Result<Vec<_>>>()?;
        let steps = steps_for(a.particle_steps, cfgs[0].n_particles);
        let sizes: Vec<usize> = if copies > 1 { vec![1, copies] } else { vec![1] };
        eprintln!("bench: {name}, ensembles of {sizes:?} cells, {steps} steps each, {} time(s)", a.repeat);
        let mut measured = bench::round_robin(a.repeat, sizes.len(), |k| bench::bench_ensemble(cfgs[..sizes[k]].to_vec(), a.warmup, steps, name))?;
        for r in measured.iter().filter(|_| !a.json) {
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
        results.append(&mut measured);
    }
    Ok(results)
}

/// One case at one recording level: every thread count and kernel, side by side.
fn variants(a: &BenchArgs, (name, preset, phi): Case, level: Option<run::RecordLevel>, kernels: &[KernelRequest], threads: &[usize]) -> anyhow::Result<Vec<BenchResult>> {
    let label = level.map_or("off", run::RecordLevel::name);
    let mut variants = Vec::new();
    for &t in threads {
        for (&kernel, kernel_name) in kernels.iter().zip(&a.contact_search) {
            let mut extra = a.sets.to_vec();
            extra.push(format!("run.threads={t}"));
            let cfg = bench::lammps_matched(preset, phi, &extra)?;
            let steps = steps_for(a.particle_steps, cfg.n_particles);
            eprintln!(
                "bench: {name}, {} particles, {t} thread(s), contact search {kernel_name}, record {label}, {steps} steps, {} time(s)",
                cfg.n_particles, a.repeat
            );
            variants.push((cfg, steps, kernel));
        }
    }
    let dir = std::env::temp_dir();
    let measured = bench::round_robin(a.repeat, variants.len(), |k| {
        let (cfg, steps, kernel) = &variants[k];
        bench::bench_case(cfg.clone(), *kernel, a.warmup, *steps, level, &dir, name)
    })?;
    for r in measured.iter().filter(|_| !a.json) {
        print_variant(r);
    }
    Ok(measured)
}

fn print_variant(r: &BenchResult) {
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
    let phases: Vec<String> = r.timings.as_rows().iter().map(|(k, d)| format!("{k} {:.1}%", 100.0 * d.as_secs_f64() / total)).collect();
    println!("            {}", phases.join(", "));
}

/// Measures the LAMMPS comparison cases (`granlog bench`).
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    if a.engines {
        return engines(a);
    }
    let kernels: Vec<_> = a.contact_search.iter().map(|k| super::run::kernel_request(k)).collect::<Result<_, _>>()?;
    let selected = selected_cases(&a.cases)?;
    let threads = if a.threads.is_empty() { vec![1, 2] } else { a.threads.to_vec() };
    let levels = record_levels(&a.record)?;
    let results = match a.ensemble.map(usize::from) {
        Some(copies) => ensembles(a, &selected, copies)?,
        None => {
            let mut results = Vec::new();
            for &case in &selected {
                for &level in &levels {
                    results.append(&mut variants(a, case, level, &kernels, &threads)?);
                }
            }
            results
        }
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}
