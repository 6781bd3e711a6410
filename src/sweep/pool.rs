//! `sweep run DIR --jobs N`: the sweep's tasks on a local pool of worker
//! threads, in-process, the same `run_task` as `sweep task` on Slurm. One
//! progress bar for the whole sweep, weighted by particle-steps.

use super::check::State;
use super::manifest::Sweep;
use super::status;
use super::task::{self, Outcome};
use crate::error::Error;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PoolReport {
    pub ran: Vec<usize>,
    pub already_complete: Vec<usize>,
    pub failed: Vec<(usize, String)>,
    /// Unstable outputs left from earlier runs, not run again.
    pub unstable: Vec<usize>,
    /// Tasks another live process is writing, not started here.
    pub running_elsewhere: Vec<usize>,
    pub wall_time_s: f64,
    pub particle_steps: f64,
}

pub struct PoolOptions {
    pub jobs: usize,
    pub quiet: bool,
    pub force: bool,
}

pub fn run_pool(sweep: &Sweep, opts: &PoolOptions) -> PoolReport {
    let started = Instant::now();
    let st = status::status(sweep, None, false);
    let mut report = PoolReport::default();
    let mut pending = Vec::new();
    for t in &st.per_task {
        match t.inspection.state {
            State::Complete if !opts.force => report.already_complete.push(t.index),
            State::Unstable if !opts.force => report.unstable.push(t.index),
            State::Running if !opts.force => report.running_elsewhere.push(t.index),
            _ => pending.push(t.index),
        }
    }
    let tasks = &sweep.manifest.tasks;
    // Longest first: the makespan of a greedy pool is shortest that way.
    pending.sort_by(|a, b| tasks[*b].cost().total_cmp(&tasks[*a].cost()).then(a.cmp(b)));
    let total_cost: f64 = pending.iter().map(|&i| tasks[i].cost()).sum();
    report.particle_steps = total_cost;
    let threads_per_task = pending.iter().map(|&i| sweep.task_config(&tasks[i]).map_or(1, |c| c.run.threads)).max().unwrap_or(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = opts.jobs.max(1).min(pending.len().max(1));
    if !opts.quiet {
        eprintln!(
            "granlog: sweep {}: {} tasks to run ({:.3e} particle-steps), {} already complete, {} jobs",
            sweep.manifest.name,
            pending.len(),
            total_cost,
            report.already_complete.len(),
            jobs
        );
        if jobs * threads_per_task > cores {
            eprintln!("granlog: warning: {jobs} jobs x {threads_per_task} threads exceed the {cores} cores here");
        }
    }
    if pending.is_empty() {
        report.wall_time_s = started.elapsed().as_secs_f64();
        return report;
    }
    let terminal = std::io::stderr().is_terminal();
    // The bar counts thousands of particle-steps (u64 headroom for any sweep).
    let bar = if opts.quiet || !terminal {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new((total_cost / 1e3).ceil() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}%  {msg}  ETA {eta}")
                .expect("valid template"),
        );
        b
    };
    let say = |msg: String| {
        if opts.quiet {
            return;
        }
        if bar.is_hidden() { eprintln!("{msg}") } else { bar.println(msg) }
    };
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<Outcome, String>)>> = Mutex::new(Vec::new());
    let n = pending.len();
    bar.set_message(format!("0/{n} tasks"));
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&index) = pending.get(k) else { break };
                    let t = &tasks[index];
                    let t0 = Instant::now();
                    let mut credited = 0u64;
                    let np = t.n_particles;
                    let mut progress = |steps: u64, _total: u64, _t: f64| {
                        let now = steps.saturating_mul(np) / 1000;
                        if now > credited {
                            bar.inc(now - credited);
                            credited = now;
                        }
                    };
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task::run_task(sweep, index, opts.force, &mut progress)));
                    let full = (t.cost() / 1e3) as u64;
                    if full > credited {
                        bar.inc(full - credited);
                    }
                    let r = match r {
                        Ok(Ok(o)) => Ok(o),
                        Ok(Err(e)) => Err(match &e {
                            Error::Unstable { .. } => format!("unstable: {e}"),
                            _ => e.to_string(),
                        }),
                        Err(p) => Err(format!(
                            "panicked: {}",
                            p.downcast_ref::<String>().map(String::as_str).or(p.downcast_ref::<&str>().copied()).unwrap_or("?")
                        )),
                    };
                    let k_done = done.fetch_add(1, Ordering::SeqCst) + 1;
                    match &r {
                        Ok(_) if !terminal => say(format!(
                            "granlog: task {index} done in {:.1} s ({k_done}/{n}, {:.0}% of the work)",
                            t0.elapsed().as_secs_f64(),
                            100.0 * bar_fraction(&bar, total_cost)
                        )),
                        Ok(_) => {}
                        Err(e) => say(format!("granlog: task {index} failed: {e}")),
                    }
                    let failed = results.lock().unwrap().iter().filter(|r| r.1.is_err()).count() + usize::from(r.is_err());
                    bar.set_message(format!("{k_done}/{n} tasks{}", if failed > 0 { format!(", {failed} failed") } else { String::new() }));
                    results.lock().unwrap().push((index, r));
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    for (i, r) in results {
        match r {
            Ok(Outcome::Ran(_)) => report.ran.push(i),
            Ok(Outcome::AlreadyComplete) => report.already_complete.push(i),
            Err(e) => report.failed.push((i, e)),
        }
    }
    report.already_complete.sort_unstable();
    report.wall_time_s = started.elapsed().as_secs_f64();
    report
}

fn bar_fraction(bar: &indicatif::ProgressBar, total_cost: f64) -> f64 {
    // A hidden bar still counts its position.
    (bar.position() as f64 * 1e3 / total_cost.max(1.0)).min(1.0)
}
