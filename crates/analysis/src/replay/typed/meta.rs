//! The "run" metadata of a log, parsed from its flat string map
//! (docs/log-format.md) by the schema's [`RunMetadata`], with the format
//! version checked. The "run_end" record is the schema's `RunEnd`.

use crate::error::{Error, Result};
use crate::schema;
use crate::schema::meta::{Boundary, RunMetadata};
use std::collections::BTreeMap;
use std::path::Path;

/// The "run" metadata of a log, parsed into the type the simulator wrote it
/// from ([`RunMetadata`], whose fields it derefs to), with the map it was
/// read from: keys this build does not know stay available in `raw`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunMeta {
    #[serde(flatten)]
    pub run: RunMetadata,
    pub raw: BTreeMap<String, String>,
}

impl std::ops::Deref for RunMeta {
    type Target = RunMetadata;
    fn deref(&self) -> &RunMetadata {
        &self.run
    }
}

impl RunMeta {
    /// Parses the flat string map of the "run" metadata record.
    pub fn from_map(path: &Path, raw: &BTreeMap<String, String>) -> Result<RunMeta> {
        let bad = |key: &str, why: String| Error::BadLog {
            path: path.to_path_buf(),
            message: format!("run metadata key '{key}': {why}"),
        };
        // The version first: a newer log may have changed any other key.
        let fv = raw.get("format_version").ok_or_else(|| bad("format_version", "missing".into()))?;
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
        let run = RunMetadata::from_map(raw).map_err(|e| bad(&e.key, e.why))?;
        if !(run.diameter_m > 0.0 && run.box_m.iter().all(|&l| l > 0.0) && run.window_s > 0.0) {
            return Err(bad("diameter_m/box_m/window_s", "must be positive".into()));
        }
        Ok(RunMeta { run, raw: raw.clone() })
    }

    /// Drive period 1/f, s, for driven runs.
    pub fn drive_period_s(&self) -> Option<f64> {
        (self.frequency_hz > 0.0 && self.amplitude_m > 0.0).then(|| 1.0 / self.frequency_hz)
    }

    /// True for cells with reflecting walls at both x ends (long cells).
    pub fn has_end_walls(&self) -> bool {
        self.boundaries[0] == Boundary::Walls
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

