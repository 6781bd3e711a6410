//! Validation and derived quantities: k, γ and dt for every kind of contact,
//! N from φ̄, step counts of every sampling interval.

use super::raw::*;
use crate::error::{Error, Result};
use crate::physics::contact::{self, ContactCoeffs, MIN_RESTITUTION};
use crate::physics::Drive;
use std::f64::consts::PI;

/// The validated run: the raw config it came from plus everything derived.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub raw: RawConfig,
    pub diameter_m: f64,
    pub mass_kg: f64,
    pub n_particles: usize,
    /// Cell size [x, y, z], m; z is the plate gap.
    pub box_m: [f64; 3],
    pub boundaries: [Boundary; 3],
    /// Actual φ̄ = N v_p / V.
    pub volume_fraction: f64,
    /// Damping ratio β/ω0, the same for every kind of contact.
    pub damping_ratio: f64,
    /// Sphere–sphere contacts (m_eff = m/2).
    pub pair: ContactCoeffs,
    /// Sphere–plate and sphere–end-wall contacts (m_eff = m, same k as pairs).
    pub wall: ContactCoeffs,
    pub contact_time_s: f64,
    pub wall_contact_time_s: f64,
    pub dt_s: f64,
    pub drive: Option<Drive>,
    pub gravity_m_per_s2: f64,
    pub skin_m: f64,
    pub steps_total: u64,
    pub steps_per_window: u64,
    pub observe_every_steps: u64,
    /// 0 when disabled.
    pub snapshot_every_steps: u64,
    /// 0 when disabled.
    pub wall_every_steps: u64,
    /// /scene interval in steps (viewer level full); 0 when disabled.
    pub scene_every_steps: u64,
    pub threads: usize,
    pub seed: u64,
    pub flush_interval_s: f64,
    /// Overlap past which the run stops as unstable, m (`integration.abort_overlap_d`).
    pub abort_overlap_m: f64,
    /// `engine.kind`. With `Event`, `dt_s` is the observation interval and
    /// every `*_steps` count is in observations (`event_times`).
    pub engine: EngineKind,
    /// `engine.tc_time_s` (event engine), s.
    pub tc_time_s: f64,
    /// Restitution of pair collisions and of plate and wall collisions.
    pub restitution: f64,
    pub wall_restitution: f64,
}

fn finite_positive(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(Error::config(key, format!("{v} must be a finite number > 0"))) }
}

fn finite_non_negative(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(Error::config(key, format!("{v} must be a finite number >= 0"))) }
}

fn steps_for(interval_s: f64, dt: f64) -> u64 {
    if interval_s <= 0.0 { 0 } else { ((interval_s / dt).round() as u64).max(1) }
}

/// Largest φ̄ granlog will try to place (random placement falls back to a
/// jittered lattice above ≈ 0.35).
pub const MAX_VOLUME_FRACTION: f64 = 0.5;

/// Default of `integration.abort_overlap_d`.
pub const DEFAULT_ABORT_OVERLAP_D: f64 = 0.2;

/// The CPUs this process may run on: the size of its CPU affinity set
/// (`taskset`, a Slurm job's cpuset), or less under a cgroup CPU quota;
/// `std::thread::available_parallelism` reads both (sched_getaffinity on
/// Linux). The default of `run.threads`: more threads than this only take
/// turns on the same CPUs.
pub fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Validates `raw` and derives the run from it. Each part is checked in
/// the order a config file reads, so the first error named is the first
/// one a reader of the file meets.
pub fn resolve(raw: RawConfig) -> Result<RunConfig> {
    let p = &raw.particles;
    let d = finite_positive("particles.diameter_m", p.diameter_m)?;
    let rho = finite_positive("particles.density_kg_per_m3", p.density_kg_per_m3)?;
    let v_p = PI * d.powi(3) / 6.0;
    let mass = rho * v_p;
    let cell = cell(&raw.cell, &raw.integration, d)?;
    let volume = cell.box_m[0] * cell.box_m[1] * cell.box_m[2];
    let n = particle_number(p, volume, v_p)?;
    let volume_fraction = n as f64 * v_p / volume;
    let contacts = contacts(&raw.contact, mass, d)?;
    let (g, drive) = drive_and_gravity(&raw, d)?;
    let (dt, abort_overlap_d) = time_step(&raw.integration, contacts.contact_time_s, drive)?;
    let sampling = sampling(&raw, dt, drive)?;
    let threads = raw.run.threads.unwrap_or_else(available_cpus);
    if threads == 0 || threads > 1024 {
        return Err(Error::config("run.threads", format!("{threads} must be in [1, 1024]")));
    }
    check_init(&raw.init, &raw.cell, n, volume_fraction)?;
    let engine = raw.engine.kind;
    let tc_time_s = finite_non_negative("engine.tc_time_s", raw.engine.tc_time_s)?;
    let mut run = RunConfig {
        engine,
        tc_time_s,
        restitution: contacts.restitution,
        wall_restitution: contacts.wall_restitution,
        diameter_m: d,
        mass_kg: mass,
        n_particles: n,
        box_m: cell.box_m,
        boundaries: cell.boundaries,
        volume_fraction,
        damping_ratio: contacts.damping_ratio,
        pair: contacts.pair,
        wall: contacts.wall,
        contact_time_s: contacts.contact_time_s,
        wall_contact_time_s: contacts.wall_contact_time_s,
        dt_s: dt,
        drive,
        gravity_m_per_s2: g,
        skin_m: cell.skin_d * d,
        steps_total: sampling.steps_total,
        steps_per_window: sampling.steps_per_window,
        observe_every_steps: sampling.observe_every,
        snapshot_every_steps: sampling.snapshot_every,
        wall_every_steps: sampling.wall_every,
        scene_every_steps: sampling.scene_every,
        threads,
        seed: raw.run.seed,
        flush_interval_s: sampling.flush_s,
        abort_overlap_m: abort_overlap_d * d,
        raw,
    };
    if engine == EngineKind::Event {
        event_times(&mut run, sampling.duration_s, sampling.window_s)?;
    }
    Ok(run)
}

/// The cell: sizes, boundaries and the neighbour skin they must hold.
struct Cell {
    box_m: [f64; 3],
    boundaries: [Boundary; 3],
    skin_d: f64,
}

fn cell(c: &RawCell, integration: &RawIntegration, d: f64) -> Result<Cell> {
    for (i, &s) in c.size_d.iter().enumerate() {
        if !(s.is_finite() && s > 1.0) {
            return Err(Error::config(
                format!("cell.size_d[{i}]"),
                format!("{s} d is not larger than a particle; every cell size must be > 1 d"),
            ));
        }
    }
    let boundaries = [c.boundary_x, c.boundary_y, c.boundary_z];
    for (i, b) in boundaries.iter().enumerate().take(2) {
        if *b == Boundary::Plates {
            return Err(Error::config(["cell.boundary_x", "cell.boundary_y"][i], "plates vibrate along z only; use periodic or walls"));
        }
    }
    let skin_d = integration.neighbour_skin_d;
    if !(skin_d.is_finite() && skin_d > 0.0 && skin_d <= 1.0) {
        return Err(Error::config("integration.neighbour_skin_d", format!("{skin_d} must be in (0, 1]")));
    }
    for (i, b) in boundaries.iter().enumerate() {
        let min = 2.0 * (1.0 + skin_d);
        if *b == Boundary::Periodic && c.size_d[i] < min {
            return Err(Error::config(
                format!("cell.size_d[{i}]"),
                format!("{} d is too small for a periodic axis; it must be >= 2 (1 + skin) = {min} d", c.size_d[i]),
            ));
        }
    }
    Ok(Cell { box_m: c.size_d.map(|s| s * d), boundaries, skin_d })
}

/// N from φ̄ or given.
fn particle_number(p: &RawParticles, volume: f64, v_p: f64) -> Result<usize> {
    match (p.volume_fraction, p.count) {
        (Some(_), Some(_)) => Err(Error::config("particles", "give volume_fraction or count, not both")),
        (None, None) => Err(Error::config("particles", "give volume_fraction or count")),
        (Some(phi), None) => {
            if !(phi.is_finite() && phi > 0.0 && phi <= MAX_VOLUME_FRACTION) {
                return Err(Error::config(
                    "particles.volume_fraction",
                    format!("{phi} is outside (0, {MAX_VOLUME_FRACTION}]: too high to place"),
                ));
            }
            let n = (phi * volume / v_p).round() as usize;
            if n == 0 {
                return Err(Error::config("particles.volume_fraction", format!("{phi} gives no particle in this cell")));
            }
            Ok(n)
        }
        (None, Some(n)) => {
            if n == 0 || n > 50_000_000 {
                return Err(Error::config("particles.count", format!("{n} must be in [1, 50000000]")));
            }
            let phi = n as f64 * v_p / volume;
            if phi > MAX_VOLUME_FRACTION {
                return Err(Error::config(
                    "particles.count",
                    format!("{n} particles fill phi = {phi:.3} > {MAX_VOLUME_FRACTION}: too high to place"),
                ));
            }
            Ok(n as usize)
        }
    }
}

/// The contact laws of pairs and of plates and walls.
struct Contacts {
    restitution: f64,
    wall_restitution: f64,
    damping_ratio: f64,
    pair: ContactCoeffs,
    wall: ContactCoeffs,
    contact_time_s: f64,
    wall_contact_time_s: f64,
}

fn restitution(key: &str, eps: f64) -> Result<f64> {
    if !(eps.is_finite() && eps > 0.0 && eps <= 1.0) {
        return Err(Error::config(key, format!("{eps} is outside (0, 1]")));
    }
    Ok(eps)
}

fn damping_ratio(key: &str, eps: f64) -> Result<f64> {
    contact::damping_ratio_for_restitution(eps).ok_or_else(|| {
        Error::config(key, format!("{eps} needs an overdamped contact; the allowed range is ({MIN_RESTITUTION:.4}, 1]"))
    })
}

/// ω0 of a pair contact, from its duration or from the largest overlap at a reference speed.
fn pair_omega0(ct: &RawContact, b: f64, d: f64) -> Result<f64> {
    let tau = contact::contact_duration_omega0(b);
    match (ct.contact_time_s, ct.max_overlap_fraction, ct.reference_speed_m_per_s) {
        (Some(tc), None, None) => Ok(tau / finite_positive("contact.contact_time_s", tc)?),
        (None, Some(frac), Some(v)) => {
            let frac = finite_positive("contact.max_overlap_fraction", frac)?;
            if frac >= 0.2 {
                return Err(Error::config("contact.max_overlap_fraction", format!("{frac} must be < 0.2")));
            }
            let v = finite_positive("contact.reference_speed_m_per_s", v)?;
            Ok(v * contact::max_overlap_omega0_per_speed(b) / (frac * d))
        }
        (None, Some(_), None) => Err(Error::config("contact.reference_speed_m_per_s", "needed with max_overlap_fraction")),
        _ => Err(Error::config("contact", "give contact_time_s, or max_overlap_fraction with reference_speed_m_per_s")),
    }
}

fn contacts(ct: &RawContact, mass: f64, d: f64) -> Result<Contacts> {
    let eps = restitution("contact.restitution", ct.restitution)?;
    let b = damping_ratio("contact.restitution", eps)?;
    let omega0 = pair_omega0(ct, b, d)?;
    let pair = contact::coeffs_from(mass / 2.0, b, omega0);
    // Same spring for walls (a plate is the same glass, infinitely heavy); the
    // dashpot follows from m_eff = m so that the wall ε is the configured one.
    let eps_wall = restitution("contact.wall_restitution", ct.wall_restitution.unwrap_or(eps))?;
    let b_wall = if eps_wall == eps { b } else { damping_ratio("contact.wall_restitution", eps_wall)? };
    let omega0_wall = (pair.stiffness_n_per_m / mass).sqrt();
    Ok(Contacts {
        restitution: eps,
        wall_restitution: eps_wall,
        damping_ratio: b,
        pair,
        wall: contact::coeffs_from(mass, b_wall, omega0_wall),
        contact_time_s: contact::contact_duration_omega0(b) / omega0,
        wall_contact_time_s: contact::contact_duration_omega0(b_wall) / omega0_wall,
    })
}

fn drive_and_gravity(raw: &RawConfig, d: f64) -> Result<(f64, Option<Drive>)> {
    let g = raw.gravity.g_m_per_s2;
    if !(g.is_finite() && g >= 0.0) {
        return Err(Error::config("gravity.g_m_per_s2", format!("{g} must be >= 0")));
    }
    if raw.cell.boundary_z != Boundary::Plates {
        return Ok((g, None));
    }
    let a = finite_non_negative("drive.amplitude_d", raw.drive.amplitude_d)?;
    let f = finite_positive("drive.frequency_hz", raw.drive.frequency_hz)?;
    Ok((g, Some(Drive { amplitude_m: a * d, frequency_hz: f })))
}

/// dt ≤ t_c / steps_per_contact, and a whole number of steps per period;
/// with the overlap, in d, past which the run stops.
fn time_step(i: &RawIntegration, contact_time_s: f64, drive: Option<Drive>) -> Result<(f64, f64)> {
    let abort_overlap_d = i.abort_overlap_d.unwrap_or(DEFAULT_ABORT_OVERLAP_D);
    if !(abort_overlap_d > 0.0 && abort_overlap_d <= 0.5) {
        return Err(Error::config("integration.abort_overlap_d", format!("{abort_overlap_d} must be in (0, 0.5]")));
    }
    let spc = i.steps_per_contact;
    if !(spc.is_finite() && spc >= 10.0) {
        return Err(Error::config(
            "integration.steps_per_contact",
            format!("{spc} gives an unstable dt; it must be >= 10 (50 is the default)"),
        ));
    }
    let dt_max = contact_time_s / spc;
    let dt = match drive {
        Some(dr) => {
            let period = 1.0 / dr.frequency_hz;
            period / (period / dt_max).ceil()
        }
        None => dt_max,
    };
    Ok((dt, abort_overlap_d))
}

/// The run's length and every sampling interval, in steps of `dt`.
struct Sampling {
    duration_s: f64,
    window_s: f64,
    steps_total: u64,
    steps_per_window: u64,
    observe_every: u64,
    snapshot_every: u64,
    wall_every: u64,
    scene_every: u64,
    flush_s: f64,
}

fn sampling(raw: &RawConfig, dt: f64, drive: Option<Drive>) -> Result<Sampling> {
    let duration = finite_positive("run.duration_s", raw.run.duration_s)?;
    let steps_total = (duration / dt).round() as u64;
    if steps_total == 0 {
        return Err(Error::config("run.duration_s", format!("{duration} s is shorter than one step ({dt:.3e} s)")));
    }
    if steps_total > 1_000_000_000_000 {
        return Err(Error::config("run.duration_s", format!("{duration} s needs more than 1e12 steps")));
    }
    let s = &raw.sampling;
    let window_s = finite_non_negative("sampling.window_s", s.window_s)?;
    let steps_per_window = match (window_s == 0.0, drive) {
        (false, _) => steps_for(window_s, dt),
        (true, Some(dr)) => ((1.0 / dr.frequency_hz) / dt).round() as u64,
        (true, None) => return Err(Error::config("sampling.window_s", "0 (one drive period) needs plates; give a window in s")),
    };
    let observe_every = s.observe_every_steps;
    if observe_every == 0 || observe_every > steps_per_window {
        return Err(Error::config(
            "sampling.observe_every_steps",
            format!("{observe_every} must be in [1, {steps_per_window}] (the steps in one window)"),
        ));
    }
    let snapshot_every = steps_for(finite_non_negative("sampling.snapshot_interval_s", s.snapshot_interval_s)?, dt);
    let wall_every = match drive {
        Some(_) => steps_for(finite_non_negative("sampling.wall_interval_s", s.wall_interval_s)?, dt),
        None => 0,
    };
    let scene_every = steps_for(finite_non_negative("viewer.scene_interval_s", raw.viewer.scene_interval_s)?, dt);
    let flush_s = finite_positive("sampling.flush_interval_s", s.flush_interval_s)?;
    Ok(Sampling { duration_s: duration, window_s, steps_total, steps_per_window, observe_every, snapshot_every, wall_every, scene_every, flush_s })
}

/// The initial state's settings, for the placement chosen.
fn check_init(init: &RawInit, c: &RawCell, n: usize, volume_fraction: f64) -> Result<()> {
    finite_non_negative("init.velocity_std_m_per_s", init.velocity_std_m_per_s)?;
    for (key, v) in [
        ("init.slab_velocity_std_liquid_m_per_s", init.slab_velocity_std_liquid_m_per_s),
        ("init.slab_velocity_std_gas_m_per_s", init.slab_velocity_std_gas_m_per_s),
    ] {
        if let Some(v) = v {
            finite_non_negative(key, v)?;
            if init.placement != Placement::Slab {
                return Err(Error::config(key, "applies to placement = \"slab\" only"));
            }
        }
    }
    match init.placement {
        Placement::Pair => {
            if n != 2 {
                return Err(Error::config("init.placement", format!("pair needs particles.count = 2, not {n}")));
            }
            finite_positive("init.pair_speed_m_per_s", init.pair_speed_m_per_s)?;
            let gap = finite_non_negative("init.pair_gap_d", init.pair_gap_d)?;
            if gap + 2.0 > c.size_d[0] / 2.0 {
                return Err(Error::config("init.pair_gap_d", format!("{gap} d does not fit in half the cell")));
            }
        }
        Placement::Drop => {
            if n != 1 || c.boundary_z == Boundary::Periodic {
                return Err(Error::config("init.placement", "drop needs particles.count = 1 and plates or walls along z"));
            }
            finite_positive("init.pair_speed_m_per_s", init.pair_speed_m_per_s)?;
        }
        Placement::Slab => {
            let (l, gph) = (init.slab_phi_liquid, init.slab_phi_gas);
            if !(gph >= 0.0 && gph < volume_fraction && volume_fraction < l && l <= 0.4) {
                return Err(Error::config(
                    "init.slab_phi_liquid",
                    format!("slab start needs 0 <= slab_phi_gas ({gph}) < phi ({volume_fraction:.4}) < slab_phi_liquid ({l}) <= 0.4"),
                ));
            }
        }
        Placement::Log => {
            if init.start_log.as_deref().is_none_or(str::is_empty) {
                return Err(Error::config("init.start_log", "placement = \"log\" needs the path of a log with /particles"));
            }
        }
        Placement::Random => {}
    }
    Ok(())
}

/// The event engine's clock: observations at whole multiples of
/// `dt_s` = the observation interval, a whole number of them per window;
/// every other interval rounded to whole observations. The soft step's
/// dt (from contact_time_s and steps_per_contact) plays no part.
fn event_times(run: &mut RunConfig, duration_s: f64, window_s: f64) -> Result<()> {
    let window = if window_s == 0.0 { 1.0 / run.drive.map_or(1.0, |d| d.frequency_hz) } else { window_s };
    let per_window = match run.raw.sampling.observe_interval_s {
        Some(o) => ((window / finite_positive("sampling.observe_interval_s", o)?).round() as u64).max(1),
        None => 100,
    };
    if let Some(o) = run.raw.sampling.observe_interval_s.filter(|&o| o > window * (1.0 + 1e-9)) {
        return Err(Error::config("sampling.observe_interval_s", format!("{o} s is longer than a window ({window} s)")));
    }
    let dt = window / per_window as f64;
    let steps_total = (duration_s / dt).round() as u64;
    if steps_total == 0 || steps_total > 1_000_000_000_000 {
        return Err(Error::config("run.duration_s", format!("{duration_s} s is not a whole number of observations of {dt:.3e} s")));
    }
    let s = &run.raw.sampling;
    run.dt_s = dt;
    run.steps_total = steps_total;
    run.steps_per_window = per_window;
    run.observe_every_steps = 1;
    run.snapshot_every_steps = steps_for(s.snapshot_interval_s, dt);
    run.wall_every_steps = if run.drive.is_some() { steps_for(s.wall_interval_s, dt) } else { 0 };
    run.scene_every_steps = steps_for(run.raw.viewer.scene_interval_s, dt);
    Ok(())
}


impl RunConfig {
    /// `integration.abort_overlap_d` or its default, in d.
    pub fn abort_overlap_d(&self) -> f64 {
        self.raw.integration.abort_overlap_d.unwrap_or(DEFAULT_ABORT_OVERLAP_D)
    }
    pub fn radius_m(&self) -> f64 {
        0.5 * self.diameter_m
    }
    pub fn window_s(&self) -> f64 {
        self.steps_per_window as f64 * self.dt_s
    }
    pub fn preset_name(&self) -> &str {
        self.raw.preset.as_deref().unwrap_or("custom")
    }
}
