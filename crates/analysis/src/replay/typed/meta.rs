//! The "run" and "run_end" metadata of a log, parsed from their flat
//! string maps (docs/log-format.md), with the format version checked.

use crate::error::{Error, Result};
use crate::schema;
use std::collections::BTreeMap;
use std::path::Path;

/// The "run" metadata of a log, parsed. Keys this build does not know stay
/// available in `raw`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunMeta {
    pub granlog_version: String,
    pub format_version: u32,
    pub preset: String,
    pub seed: u64,
    pub n_particles: usize,
    pub diameter_m: f64,
    pub mass_kg: f64,
    pub restitution: f64,
    pub contact_time_s: f64,
    pub dt_s: f64,
    pub box_m: [f64; 3],
    /// "periodic", "walls" or "plates" along x, y, z.
    pub boundaries: [String; 3],
    pub volume_fraction: f64,
    pub amplitude_m: f64,
    pub frequency_hz: f64,
    pub gravity_m_per_s2: f64,
    pub window_s: f64,
    pub duration_s: f64,
    pub placement: String,
    pub raw: BTreeMap<String, String>,
}

impl RunMeta {
    /// Parses the flat string map of the "run" metadata record.
    pub fn from_map(path: &Path, raw: &BTreeMap<String, String>) -> Result<RunMeta> {
        let bad = |key: &str, why: String| Error::BadLog {
            path: path.to_path_buf(),
            message: format!("run metadata key '{key}': {why}"),
        };
        let get = |key: &str| raw.get(key).ok_or_else(|| bad(key, "missing".into()));
        let num = |key: &str| -> Result<f64> {
            let s = get(key)?;
            s.trim().parse::<f64>().map_err(|_| bad(key, format!("'{s}' is not a number")))
        };
        let int = |key: &str| -> Result<u64> {
            let s = get(key)?;
            s.trim().parse::<u64>().map_err(|_| bad(key, format!("'{s}' is not an integer")))
        };
        let fv = get("format_version")?;
        let format_version: u32 = fv.trim().parse().map_err(|_| bad("format_version", format!("'{fv}' is not an integer")))?;
        let supported: u32 = schema::FORMAT_VERSION.parse().expect("FORMAT_VERSION is an integer");
        if format_version > supported {
            return Err(Error::BadLog {
                path: path.to_path_buf(),
                message: format!(
                    "log format_version {format_version} is newer than this granlog reads ({supported}); \
                     upgrade granlog (log written by granlog {})",
                    raw.get("granlog_version").map_or("?", |s| s.as_str())
                ),
            });
        }
        let triple = |key: &str| -> Result<Vec<String>> {
            let s = get(key)?;
            let parts: Vec<String> = s.split(',').map(|p| p.trim().to_string()).collect();
            if parts.len() != 3 {
                return Err(bad(key, format!("'{s}' is not three comma-separated values")));
            }
            Ok(parts)
        };
        let b = triple("box_m")?;
        let mut box_m = [0.0; 3];
        for (k, p) in b.iter().enumerate() {
            box_m[k] = p.parse().map_err(|_| bad("box_m", format!("'{p}' is not a number")))?;
        }
        let bnd = triple("boundaries")?;
        let opt_num = |key: &str, default: f64| -> Result<f64> { if raw.contains_key(key) { num(key) } else { Ok(default) } };
        let meta = RunMeta {
            granlog_version: raw.get("granlog_version").cloned().unwrap_or_default(),
            format_version,
            preset: raw.get("preset").cloned().unwrap_or_default(),
            seed: if raw.contains_key("seed") { int("seed")? } else { 0 },
            n_particles: int("n_particles")? as usize,
            diameter_m: num("diameter_m")?,
            mass_kg: num("mass_kg")?,
            restitution: opt_num("restitution", f64::NAN)?,
            contact_time_s: opt_num("contact_time_s", f64::NAN)?,
            dt_s: opt_num("dt_s", f64::NAN)?,
            box_m,
            boundaries: [bnd[0].clone(), bnd[1].clone(), bnd[2].clone()],
            volume_fraction: num("volume_fraction")?,
            amplitude_m: opt_num("amplitude_m", 0.0)?,
            frequency_hz: opt_num("frequency_hz", 0.0)?,
            gravity_m_per_s2: opt_num("gravity_m_per_s2", 0.0)?,
            window_s: num("window_s")?,
            duration_s: opt_num("duration_s", f64::NAN)?,
            placement: raw.get("placement").cloned().unwrap_or_default(),
            raw: raw.clone(),
        };
        if !(meta.diameter_m > 0.0 && meta.box_m.iter().all(|&l| l > 0.0) && meta.window_s > 0.0) {
            return Err(bad("diameter_m/box_m/window_s", "must be positive".into()));
        }
        Ok(meta)
    }

    /// Drive period 1/f, s, for driven runs.
    pub fn drive_period_s(&self) -> Option<f64> {
        (self.frequency_hz > 0.0 && self.amplitude_m > 0.0).then(|| 1.0 / self.frequency_hz)
    }

    /// True for cells with reflecting walls at both x ends (long cells).
    pub fn has_end_walls(&self) -> bool {
        self.boundaries[0] == "walls"
    }

    /// Volume of one particle, m³.
    pub fn particle_volume_m3(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m.powi(3) / 6.0
    }

    /// Dimensionless volume per particle v = 1/φ̄.
    pub fn v(&self) -> f64 {
        1.0 / self.volume_fraction
    }

    /// Cell length along x in diameters.
    pub fn length_d(&self) -> f64 {
        self.box_m[0] / self.diameter_m
    }
}

/// The "run_end" metadata, when the writer got to it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunEnd {
    pub status: String,
    pub steps: Option<u64>,
    pub sim_time_s: Option<f64>,
}
