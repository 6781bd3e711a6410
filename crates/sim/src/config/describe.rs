//! What a resolved config says about itself: the derived values `granlog
//! config` prints and the log's `run` record.

use super::{EngineKind, RunConfig};
use crate::physics::Drive;
use crate::schema::meta::{EventKeys, RunMetadata};
use std::collections::BTreeMap;

impl RunConfig {
    /// Derived values for `granlog config` and the log metadata.
    pub fn derived_summary(&self) -> Vec<(&'static str, String)> {
        let mut v = vec![
            ("n_particles", self.n_particles.to_string()),
            ("volume_fraction", format!("{}", self.volume_fraction)),
            ("mass_kg", format!("{:e}", self.mass_kg)),
            ("pair_stiffness_n_per_m", format!("{}", self.pair.stiffness_n_per_m)),
            ("pair_damping_kg_per_s", format!("{:e}", self.pair.damping_kg_per_s)),
            ("wall_stiffness_n_per_m", format!("{}", self.wall.stiffness_n_per_m)),
            ("wall_damping_kg_per_s", format!("{:e}", self.wall.damping_kg_per_s)),
            ("damping_ratio", format!("{}", self.damping_ratio)),
            ("contact_time_s", format!("{:e}", self.contact_time_s)),
            ("wall_contact_time_s", format!("{:e}", self.wall_contact_time_s)),
            ("dt_s", format!("{:e}", self.dt_s)),
            ("steps_total", self.steps_total.to_string()),
            ("steps_per_window", self.steps_per_window.to_string()),
        ];
        if self.engine == EngineKind::Event {
            v.push(("engine", "event (dt_s and steps count observations)".into()));
            v.push(("tc_time_s", format!("{:e}", self.tc_time_s)));
        }
        if let Some(dr) = self.drive {
            v.push(("drive_gamma", format!("{:.4}", dr.gamma(self.gravity_m_per_s2.max(1e-300)))));
        }
        v
    }

    /// The MCAP `run` record: what this config says. The run adds the
    /// kernels, where it was made, its start time and its hooks' keys.
    pub fn metadata(&self) -> RunMetadata {
        let drive = |f: fn(&Drive) -> f64| self.drive.as_ref().map_or(0.0, f);
        RunMetadata {
            granlog_version: env!("CARGO_PKG_VERSION").to_string(),
            format_version: crate::schema::FORMAT_VERSION.parse().expect("FORMAT_VERSION is an integer"),
            preset: self.preset_name().to_string(),
            seed: self.seed,
            n_particles: self.n_particles,
            diameter_m: self.diameter_m,
            mass_kg: self.mass_kg,
            restitution: self.raw.contact.restitution,
            wall_restitution: (self.wall_restitution != self.restitution).then_some(self.wall_restitution),
            contact_time_s: self.contact_time_s,
            wall_contact_time_s: Some(self.wall_contact_time_s),
            dt_s: self.dt_s,
            box_m: self.box_m,
            boundaries: self.boundaries,
            volume_fraction: self.volume_fraction,
            amplitude_m: drive(|d| d.amplitude_m),
            frequency_hz: drive(|d| d.frequency_hz),
            gravity_m_per_s2: self.gravity_m_per_s2,
            pair_stiffness_n_per_m: Some(self.pair.stiffness_n_per_m),
            pair_damping_kg_per_s: Some(self.pair.damping_kg_per_s),
            wall_damping_kg_per_s: Some(self.wall.damping_kg_per_s),
            window_s: self.window_s(),
            duration_s: self.steps_total as f64 * self.dt_s,
            placement: Some(self.raw.init.placement),
            threads: Some(self.threads),
            viewer: Some(self.raw.viewer.level),
            // Soft logs keep the keys they always had; an event log says what it is.
            event: (self.engine == EngineKind::Event).then_some(EventKeys { tc_time_s: self.tc_time_s, observe_interval_s: self.dt_s }),
            kernels: None,
            provenance: None,
            start: None,
            extra: BTreeMap::new(),
        }
    }
}
