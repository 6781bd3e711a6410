//! `granlog bench --engines`: simulated seconds per wall second of the
//! soft engine (t_c = 2e-5 s) and the event engine on the same cells,
//! measured alternately so that a shared host's drift hits both alike.

use crate::config::{self, RunConfig};
use crate::error::Result;
use crate::event::EventSim;
use crate::step::Simulation;
use std::time::Instant;

/// The engine cases: name, preset, volume fraction.
pub const ENGINE_CASES: &[(&str, &str, f64)] =
    &[("small-0.08", "small-cell", 0.08), ("small-0.2", "small-cell", 0.2), ("long-0.1", "long-cell", 0.1)];

#[derive(Debug, Clone, serde::Serialize)]
pub struct EngineRound {
    pub case: String,
    pub n_particles: usize,
    pub soft_simulated_s_per_wall_s: f64,
    pub event_simulated_s_per_wall_s: f64,
    pub speedup: f64,
    pub events_per_s: f64,
    pub collisions_per_particle_per_s: f64,
    pub event_bytes_per_particle: f64,
}

fn case_config(preset: &str, phi: f64, engine: &str) -> Result<RunConfig> {
    let sets = [
        format!("particles.volume_fraction={phi}"),
        "contact.contact_time_s=2e-5".to_string(),
        format!("engine.kind={engine}"),
        // The threshold BENCHMARKS.md's table was measured with.
        "engine.tc_time_s=1e-6".to_string(),
    ];
    Ok(config::resolve(config::load(Some(preset), None, &sets)?)?)
}

/// One round of a case: the soft engine for `soft_s` simulated seconds,
/// then the event engine for `event_s`, each after `warmup_s` untimed.
pub fn round(name: &str, preset: &str, phi: f64, warmup_s: f64, soft_s: f64, event_s: f64) -> Result<EngineRound> {
    let soft = case_config(preset, phi, "soft")?;
    let mut sim = Simulation::new(soft.clone())?;
    sim.advance((warmup_s / soft.dt_s).round() as u64);
    let steps = ((soft_s / soft.dt_s).round() as u64).max(1);
    let t0 = Instant::now();
    sim.advance(steps);
    let soft_rate = steps as f64 * soft.dt_s / t0.elapsed().as_secs_f64();

    let ev = case_config(preset, phi, "event")?;
    let mut es = EventSim::new(ev.clone())?;
    let warm = (warmup_s / ev.dt_s).round() as u64;
    es.advance_to_step(warm);
    let (events0, pairs0) = (es.counts.events, es.counts.pair_collisions);
    let end = warm + ((event_s / ev.dt_s).round() as u64).max(1);
    let t0 = Instant::now();
    for k in warm + 1..=end {
        es.advance_to_step(k);
    }
    let wall = t0.elapsed().as_secs_f64();
    let simulated = (end - warm) as f64 * ev.dt_s;
    Ok(EngineRound {
        case: name.to_string(),
        n_particles: ev.n_particles,
        soft_simulated_s_per_wall_s: soft_rate,
        event_simulated_s_per_wall_s: simulated / wall,
        speedup: simulated / wall / soft_rate,
        events_per_s: (es.counts.events - events0) as f64 / wall,
        collisions_per_particle_per_s: 2.0 * (es.counts.pair_collisions - pairs0) as f64 / (ev.n_particles as f64 * simulated),
        event_bytes_per_particle: es.bytes_per_particle(),
    })
}
