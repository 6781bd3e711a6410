//! Plate kinematics: both plates move together as z0 + A sin(2π f t).

use std::f64::consts::TAU;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Drive {
    pub amplitude_m: f64,
    pub frequency_hz: f64,
}

/// Plate displacement and velocity at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlateState {
    /// Displacement of both plates from rest, m.
    pub z_m: f64,
    /// Velocity of both plates, m/s.
    pub v_m_per_s: f64,
}

impl PlateState {
    /// Height of the top plate, `gap_m` above the bottom one (at `z_m`).
    #[inline(always)]
    pub fn top_z_m(&self, gap_m: f64) -> f64 {
        self.z_m + gap_m
    }
}

impl Drive {
    pub fn omega(&self) -> f64 {
        TAU * self.frequency_hz
    }
    pub fn at(&self, t: f64) -> PlateState {
        let w = self.omega();
        let (s, c) = (w * t).sin_cos();
        PlateState { z_m: self.amplitude_m * s, v_m_per_s: self.amplitude_m * w * c }
    }
    /// Drive phase in [0, 2π), rad.
    pub fn phase(&self, t: f64) -> f64 {
        (self.omega() * t).rem_euclid(TAU)
    }
    /// Γ = A ω² / g.
    pub fn gamma(&self, g: f64) -> f64 {
        self.amplitude_m * self.omega().powi(2) / g
    }
}
