//! `granlog bench`: particle-steps per second on the LAMMPS comparison cases
//! and what recording costs on top of stepping.

pub mod engines;

use crate::config::{self, RunConfig};
use crate::error::Result;
use crate::record::{McapSink, Recorder};
use crate::run::{self, RecordLevel};
use crate::step::kernels::{KernelRequest, Kernels};
use crate::step::{PhaseTimings, Simulation};
use std::path::Path;
use std::time::{Duration, Instant};

/// The comparison cases: name, preset, volume fraction.
pub const CASES: &[(&str, &str, f64)] =
    &[("small-0.08", "small-cell", 0.08), ("small-0.2", "small-cell", 0.2), ("long-0.08", "long-cell", 0.08)];

/// The system of the LAMMPS anchor (bench/lammps/in.vibrated):
/// k = 4000 N/m, dt = (1/60 s)/43400, skin 0.25 d. LAMMPS's gran/hooke and
/// wall/gran do not clip the dashpot, so the anchor's γ_n (23251.6 /s pairs,
/// 16441.4 /s plates, from the ξ = 0 formula) give ε = 0.799 and 0.803 there
/// (measured), not 0.806; granlog's clipped contacts with ε = 0.8 and
/// t_c = 1.82891e-5 s have the same k and the same restitution.
pub fn lammps_matched(preset: &str, phi: f64, extra: &[String]) -> Result<RunConfig> {
    let mut sets: Vec<String> = [
        "contact.restitution=0.8",
        // k = m_eff (ω0 t_c)^2 / t_c^2 = 4000 N/m for ε = 0.8 (ω0 t_c = 3.001053).
        "contact.contact_time_s=1.8289114126852036e-5",
        // 43400 steps per period: dt = t_c / 47.6248 rounded down to the period.
        "integration.steps_per_contact=47.6248",
        "integration.neighbour_skin_d=0.25",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.push(format!("particles.volume_fraction={phi}"));
    sets.extend_from_slice(extra);
    Ok(config::resolve(config::load(Some(preset), None, &sets)?)?)
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchResult {
    pub case: String,
    pub n_particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub record: String,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    pub timings: PhaseTimings,
    /// Particle-steps per second of every repeat (the result is their median).
    pub repeats: Vec<f64>,
    /// Throughput over that of the first variant measured with it (one
    /// thread, or one cell), as the median of the ratios of runs made back
    /// to back; None for the first variant itself.
    pub speedup: Option<f64>,
    pub paired_speedups: Vec<f64>,
    /// The kernels of the (first) simulation, and how they were chosen.
    pub kernels: Kernels,
}

/// The median of `runs` by throughput, carrying every run's figure.
pub fn median(mut runs: Vec<BenchResult>) -> Option<BenchResult> {
    let rates: Vec<f64> = runs.iter().map(|r| r.particle_steps_per_s).collect();
    runs.sort_by(|a, b| a.particle_steps_per_s.total_cmp(&b.particle_steps_per_s));
    let mut m = runs.swap_remove(runs.len().checked_sub(1)? / 2);
    m.repeats = rates;
    Some(m)
}

/// Measures `variants` variants of a case `repeat` times each, round-robin,
/// so that a speed-up compares runs made seconds apart (on a shared machine
/// the speed drifts over minutes), forward in even rounds and backward in
/// odd ones, so that no variant is always the first run of the process.
/// Returns each variant's median with its speed-up (`with_speedups`).
pub fn round_robin(repeat: u32, variants: usize, mut measure: impl FnMut(usize) -> Result<BenchResult>) -> Result<Vec<BenchResult>> {
    let mut runs: Vec<Vec<BenchResult>> = vec![Vec::new(); variants];
    for round in 0..repeat {
        let order: Vec<usize> = if round % 2 == 0 { (0..variants).collect() } else { (0..variants).rev().collect() };
        for k in order {
            runs[k].push(measure(k)?);
        }
    }
    Ok(with_speedups(runs))
}

/// The median of each variant's runs, and for every variant after the first
/// its speed-up over the first: the median of the ratios of the runs made
/// in the same round (`runs[v][r]` is variant v's run in round r).
pub fn with_speedups(runs: Vec<Vec<BenchResult>>) -> Vec<BenchResult> {
    let base: Vec<f64> = runs.first().map_or(Vec::new(), |b| b.iter().map(|r| r.particle_steps_per_s).collect());
    runs.into_iter()
        .enumerate()
        .filter_map(|(v, rs)| {
            let ratios: Vec<f64> = rs.iter().zip(&base).map(|(r, b)| r.particle_steps_per_s / b).collect();
            let mut m = median(rs)?;
            if v > 0 {
                let mut sorted = ratios.clone();
                sorted.sort_by(f64::total_cmp);
                m.speedup = sorted.get((sorted.len().max(1) - 1) / 2).copied();
                m.paired_speedups = ratios;
            }
            Some(m)
        })
        .collect()
}

/// Steps `steps` times after `warmup` steps. `record` None: bare stepping;
/// Some(level): the full run loop recording into `dir`.
pub fn bench_case(
    cfg: RunConfig,
    kernels: KernelRequest,
    warmup: u64,
    steps: u64,
    record: Option<RecordLevel>,
    dir: &Path,
    name: &str,
) -> Result<BenchResult> {
    let n = cfg.n_particles;
    let threads = cfg.threads;
    let mut sim = Simulation::new(cfg)?;
    if kernels != KernelRequest::Auto {
        sim.set_kernels(kernels);
    }
    // The warm-up holds at least the whole-step trial of `auto`, so that
    // the measured steps run the chosen kernel.
    sim.advance(warmup.max(sim.kernel_trial_steps_left()));
    let chosen = sim.kernels().clone();
    sim.timings = PhaseTimings::default();
    let label = record.map_or("off", RecordLevel::name).to_string();
    let started = Instant::now();
    let timings = match record {
        None => {
            // As the run loop steps between observations.
            sim.advance(steps);
            sim.timings
        }
        Some(level) => {
            let mut cfg = sim.cfg.clone();
            // Run exactly `steps` more steps from the warmed-up state.
            cfg.steps_total = sim.state.step + steps;
            sim.cfg = cfg.clone();
            let path = dir.join(format!("bench-{name}-{label}-{threads}.mcap"));
            let sink = McapSink::create(&path, true)?;
            let rec = Recorder::new(sink, run::channels_for(&cfg, level), Duration::from_secs_f64(cfg.flush_interval_s))?;
            let (summary, _) = run::run(sim, rec, &mut |_, _, _| {})?;
            std::fs::remove_file(&path).ok();
            summary.timings
        }
    };
    let wall = started.elapsed().as_secs_f64();
    Ok(BenchResult {
        case: name.to_string(),
        n_particles: n,
        threads,
        steps,
        record: label,
        wall_s: wall,
        particle_steps_per_s: n as f64 * steps as f64 / wall,
        timings,
        repeats: Vec::new(),
        speedup: None,
        paired_speedups: Vec::new(),
        kernels: chosen,
    })
}

/// Ensemble mode: `copies` independent cells (seeds 1..=copies), one per OS
/// thread of this process, each single-threaded. (`granlog sweep run --jobs
/// N` runs its tasks as processes instead; `bench/sweep-scaling.py`
/// measures that pool.) Returns the combined particle-steps per second while all the
/// copies run: each stops as soon as the first has done `steps`, and the
/// copies' own rates are summed. A sweep's pool starts the next run on a
/// core that finishes, so the copies' spread in speed (10-20% on a shared
/// host) is no idle time there, while waiting for the slowest copy would
/// count it as such. `wall_s` is the window's length.
pub fn bench_ensemble(cfgs: Vec<RunConfig>, warmup: u64, steps: u64, name: &str) -> Result<BenchResult> {
    let copies = cfgs.len();
    let n = cfgs.first().map_or(0, |c| c.n_particles);
    // Each copy is built, warmed up and run on its own thread, as a process
    // would be: its memory then comes from that thread's allocator arena and
    // its Simulation lives on that thread's stack. Built side by side on one
    // thread, the copies shared cache lines at the seams (one Simulation's
    // force totals, written every step, and the next one's config, read every
    // step), which then moved between the cores every step.
    let ready = std::sync::Barrier::new(copies);
    let first_done = std::sync::atomic::AtomicBool::new(false);
    let started = std::sync::OnceLock::new();
    type Run = (f64, f64, PhaseTimings, Kernels);
    let runs: Vec<Result<Run>> = std::thread::scope(|scope| {
        let handles: Vec<_> = cfgs
            .into_iter()
            .map(|cfg| {
                let (ready, first_done, started) = (&ready, &first_done, &started);
                scope.spawn(move || -> Result<Run> {
                    use std::sync::atomic::Ordering::Relaxed;
                    let built = Simulation::new(cfg).map(|mut sim| {
                        sim.advance(warmup.max(sim.kernel_trial_steps_left()));
                        sim.timings = PhaseTimings::default();
                        sim
                    });
                    // Every copy reaches the barrier, built or not, so none waits forever.
                    ready.wait();
                    let mut sim = built?;
                    let t0 = *started.get_or_init(Instant::now);
                    let taken = sim.advance_with(steps, |_| {
                        if first_done.load(Relaxed) { std::ops::ControlFlow::Break(()) } else { std::ops::ControlFlow::Continue(()) }
                    });
                    first_done.store(true, Relaxed);
                    let secs = t0.elapsed().as_secs_f64();
                    Ok((n as f64 * taken as f64 / secs, secs, sim.timings, sim.kernels().clone()))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))).collect()
    });
    let runs = runs.into_iter().collect::<Result<Vec<Run>>>()?;
    let wall = runs.iter().fold(0.0f64, |m, r| m.max(r.1));
    Ok(BenchResult {
        case: name.to_string(),
        n_particles: n,
        threads: copies,
        steps,
        record: format!("off, ensemble of {copies}"),
        wall_s: wall,
        particle_steps_per_s: runs.iter().map(|r| r.0).sum(),
        timings: runs[0].2,
        repeats: Vec::new(),
        speedup: None,
        paired_speedups: Vec::new(),
        kernels: runs[0].3.clone(),
    })
}
