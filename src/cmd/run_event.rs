//! `granlog run` with `engine.kind = "event"`: the same output, live view
//! and summary as a soft run, from the event engine's loop.

use super::run::RunArgs;
use granlog::checkpoint;
use granlog::event::EventSim;
use granlog::live::LiveSink;
use granlog::record::{McapSink, Recorder, Sink};
use std::time::Duration;

pub fn run(a: &RunArgs, sim: EventSim, mut hooks: checkpoint::Hooks, origin_ns: Option<u64>) -> anyhow::Result<()> {
    let output = a.output.as_path();
    granlog::schema::atomic::check_output(output, a.force)?;
    let cfg = sim.cfg.clone();
    let live_opts = granlog::live::LiveOptions::default();
    let server = a.live.as_deref().map(|addr| granlog::live::LiveServer::start(addr, &live_opts)).transpose()?;
    let mcap = McapSink::create(output, a.force)?;
    let mut sink: Box<dyn Sink> = match server {
        Some(server) => {
            eprintln!("granlog: live view on ws://{}", server.local_addr());
            Box::new(LiveSink::new(mcap, server, &live_opts))
        }
        None => Box::new(mcap),
    };
    // Thermo lines are read from the recorded messages, as in a soft run.
    let mut thermo_sink;
    let target: &mut dyn Sink = match a.thermo {
        Some(every) => {
            thermo_sink = super::thermo::ThermoSink::new(&mut *sink, every, indicatif::ProgressBar::hidden());
            &mut thermo_sink
        }
        None => &mut *sink,
    };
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
    let result = granlog::event::run::run_with(sim, rec, &mut progress, Some(&mut hooks)).map(|(s, _)| s);
    drop(sink);
    let summary = match result {
        Ok(s) => s,
        Err(e @ granlog_sim::Error::Unstable { .. }) => {
            if a.json {
                let v = serde_json::json!({"status": "unstable", "output": output.display().to_string(), "dt_s": cfg.dt_s, "error": e.to_string()});
                println!("{v}");
            }
            eprintln!("granlog: the log {} is finished and readable up to the failure", output.display());
            return Err(e.into());
        }
        Err(e) => return Err(e.into()),
    };
    if a.json {
        let mut v = serde_json::to_value(&summary)?;
        v["output"] = serde_json::Value::String(output.display().to_string());
        v["status"] = serde_json::Value::String("complete".into());
        // The event engine's clock is the observation grid (docs/config.md).
        v["dt_s"] = serde_json::json!(cfg.dt_s);
        println!("{}", serde_json::to_string(&v)?);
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
