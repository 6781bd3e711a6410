//! Built-in presets. Each is a complete `RawConfig`.

use super::raw::*;

pub const GLASS_DIAMETER_M: f64 = 610e-6;
pub const GLASS_DENSITY_KG_PER_M3: f64 = 2500.0;

pub struct PresetInfo {
    pub name: &'static str,
    pub summary: &'static str,
}

pub const PRESETS: &[PresetInfo] = &[
    PresetInfo { name: "small-cell", summary: "20 d x 20 d x 16.4 d, periodic x and y, plates at A = 2.1 d, 60 Hz, eps 0.8, phi 0.08" },
    PresetInfo { name: "long-cell", summary: "460 d x 20 d x 16.4 d, end walls in x, periodic y, same drive, phi 0.08" },
    PresetInfo { name: "cooling", summary: "periodic cube, no gravity or plates, eps 0.9, phi 0.1, Maxwellian start; 3.3 Haff times" },
    PresetInfo { name: "elastic", summary: "periodic cube, eps 1, no gravity, phi 0.1, stiff contacts (hard-sphere limit)" },
    PresetInfo { name: "pair", summary: "two spheres meeting head-on at 1 m/s, no gravity; one collision" },
];

fn base() -> RawConfig {
    RawConfig {
        preset: None,
        particles: RawParticles {
            diameter_m: GLASS_DIAMETER_M,
            density_kg_per_m3: GLASS_DENSITY_KG_PER_M3,
            volume_fraction: Some(0.08),
            count: None,
        },
        contact: RawContact {
            restitution: 0.8,
            contact_time_s: Some(2e-5),
            max_overlap_fraction: None,
            reference_speed_m_per_s: None,
            wall_restitution: None,
        },
        cell: RawCell {
            size_d: [20.0, 20.0, 16.4],
            boundary_x: Boundary::Periodic,
            boundary_y: Boundary::Periodic,
            boundary_z: Boundary::Plates,
        },
        drive: RawDrive { amplitude_d: 2.1, frequency_hz: 60.0 },
        gravity: RawGravity { g_m_per_s2: 9.81 },
        init: RawInit {
            placement: Placement::Random,
            velocity_std_m_per_s: 0.3,
            slab_phi_liquid: 0.2,
            slab_phi_gas: 0.02,
            pair_speed_m_per_s: 1.0,
            pair_gap_d: 1.0,
            start_log: None,
            slab_velocity_std_liquid_m_per_s: None,
            slab_velocity_std_gas_m_per_s: None,
        },
        integration: RawIntegration { steps_per_contact: 50.0, neighbour_skin_d: 0.25, abort_overlap_d: None },
        run: RawRun { duration_s: 0.5, seed: 1, threads: None },
        sampling: RawSampling {
            window_s: 0.0,
            observe_every_steps: 25,
            observe_interval_s: None,
            snapshot_interval_s: 0.05,
            wall_interval_s: 1.0 / 960.0,
            flush_interval_s: 2.0,
        },
        viewer: RawViewer::default(),
        engine: RawEngine::default(),
    }
}

fn undriven(mut c: RawConfig) -> RawConfig {
    c.cell.boundary_x = Boundary::Periodic;
    c.cell.boundary_y = Boundary::Periodic;
    c.cell.boundary_z = Boundary::Periodic;
    c.drive.amplitude_d = 0.0;
    c.gravity.g_m_per_s2 = 0.0;
    c.sampling.wall_interval_s = 0.0;
    c
}

/// A 17.4 d periodic cube at φ̄ = 0.1 (≈ 1000 particles) with a Maxwellian
/// start at σ = 1 m/s.
fn maxwellian_cube(c: RawConfig, restitution: f64, contact_time_s: f64, duration_s: f64, window_s: f64, snapshot_s: f64) -> RawConfig {
    let mut c = undriven(c);
    c.cell.size_d = [17.4, 17.4, 17.4];
    c.particles.volume_fraction = Some(0.1);
    c.contact.restitution = restitution;
    c.contact.contact_time_s = Some(contact_time_s);
    c.init.velocity_std_m_per_s = 1.0;
    c.run.duration_s = duration_s;
    c.sampling.window_s = window_s;
    c.sampling.snapshot_interval_s = snapshot_s;
    c
}

/// The preset called `name`, or None.
pub fn preset(name: &str) -> Option<RawConfig> {
    let mut c = base();
    match name {
        "small-cell" => {}
        "long-cell" => {
            c.cell.size_d = [460.0, 20.0, 16.4];
            c.cell.boundary_x = Boundary::Walls;
            c.run.duration_s = 2.0;
            c.sampling.snapshot_interval_s = 0.1;
        }
        "cooling" => {
            // τ ≈ 11 ms for σ = 1 m/s (docs/physics.md §4). Soft spheres cool slower
            // than Haff by O(t_c / t_free) (t_free ≈ 0.35 ms): measured +5% at
            // 2τ with t_c = 5 µs, within ±1% at t_c = 2.5 µs.
            c = maxwellian_cube(c, 0.9, 2.5e-6, 0.036, 1e-3, 0.006);
        }
        "elastic" => {
            c = maxwellian_cube(c, 1.0, 2e-6, 0.01, 5e-4, 0.0025);
        }
        "pair" => {
            c = undriven(c);
            c.cell.size_d = [10.0, 10.0, 10.0];
            c.particles.volume_fraction = None;
            c.particles.count = Some(2);
            c.init.placement = Placement::Pair;
            c.run.duration_s = 2e-3;
            c.sampling.window_s = 5e-5;
            c.sampling.observe_every_steps = 1;
            c.sampling.snapshot_interval_s = 1e-4;
        }
        _ => return None,
    }
    c.preset = Some(name.to_string());
    Some(c)
}
