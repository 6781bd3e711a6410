//! `granlog run` with `engine.kind = "event"`: the same output, live view
//! and summary as a soft run, from the event engine's loop.

use super::run::{RunArgs, RunJson};
use granlog::analysis::json::to_string_sorted;
use granlog::checkpoint;
use granlog::event::EventSim;
use granlog::record::Recorder;
use std::time::Duration;

pub fn run(a: &RunArgs, sim: EventSim, mut hooks: checkpoint::Hooks, origin_ns: Option<u64>) -> anyhow::Result<()> {
    let output = a.output.as_path();
    granlog::schema::atomic::check_output(output, a.force)?;
    let cfg = sim.cfg.clone();
    let mut sink = super::run::open_sink(a, "")?;
    // Thermo lines are read from the recorded messages, as in a soft run.
    let result = super::run::with_thermo(&mut *sink, a, &indicatif::ProgressBar::hidden(), |target| -> anyhow::Result<_> {
        let mut rec = Recorder::new(target, granlog::run::channels_for(&cfg, a.record), Duration::from_secs_f64(cfg.flush_interval_s))?;
        if let Some(ns) = origin_ns {
            rec.set_time_origin_ns(ns);
        }
        if !a.quiet {
            eprintln!(
                "granlog: event engine, {} particles, {} observations of {:.3e} s, writing {}",
                cfg.n_particles,
                cfg.steps_total,
                cfg.dt_s,
                output.display()
            );
        }
        let quiet = a.quiet;
        let mut next = 0.1;
        let started = std::time::Instant::now();
        let mut progress = |done: u64, total: u64, t: f64| {
            let frac = done as f64 / total as f64;
            if !quiet && frac >= next {
                let elapsed = started.elapsed().as_secs_f64();
                let eta = elapsed * (1.0 - frac) / frac;
                eprintln!("granlog: {:>3.0}%  t = {t:.4} s  elapsed {}  ETA {}", frac * 100.0, super::run::clock(elapsed), super::run::clock(eta));
                next += 0.1;
            }
        };
        Ok(granlog::event::run::run_with(sim, rec, &mut progress, Some(&mut hooks)).map(|(s, _)| s))
    })?;
    drop(sink);
    let summary = super::run::unless_unstable(result, a, cfg.dt_s)?;
    print_summary(&summary, a, cfg.dt_s)
}

/// The event run's summary: one JSON line with --json, a table otherwise.
fn print_summary(summary: &granlog::event::run::EventRunSummary, a: &RunArgs, dt_s: f64) -> anyhow::Result<()> {
    let output = a.output.as_path();
    if a.json {
        // The event engine's clock is the observation grid (docs/config.md): dt_s is its interval.
        println!("{}", to_string_sorted(&RunJson { summary, output: output.display().to_string(), status: "complete", dt_s })?);
    } else {
        println!("output               {}", output.display());
        println!("engine               event");
        println!("particles            {}", summary.n_particles);
        println!("simulated time       {:.6} s", summary.sim_time_s);
        println!("wall time            {:.3} s", summary.wall_time_s);
        println!("simulated s/wall s   {:.4}", summary.simulated_s_per_wall_s);
        println!("events               {}  ({:.3e}/s)", summary.events, summary.events_per_s);
        println!("collisions/particle/s {:.1}", summary.collisions_per_particle_per_s);
        println!("TC elastic           {}", summary.tc_elastic_collisions);
        println!("messages             {}", summary.messages);
    }
    Ok(())
}
