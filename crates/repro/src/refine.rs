//! Adaptive EOS sampling for `reproduce`: once a protocol's EOS runs are
//! done, `analyze maxwell --suggest N` names the densities whose new runs
//! would most reduce σ(P_EA) on each curve. They are written to
//! DIR/refine.json and appended to the sweep as groups that `refines` the EOS
//! group, so collect pools their runs into the same curves. refine.json is
//! the decision: once written it is replayed, never recomputed, so a rerun of
//! `reproduce` plans the same sweep.

use super::collect::Curve;
use super::summary::inputs::{self, Maxwell};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A curve's fixed config parameters (by dotted key), as collect types them.
pub use granlog_sweep::manifest::Params;

pub const REFINE_FILE: &str = "refine.json";
pub const REFINE_FORMAT: &str = "granlog-refine-1";
/// Seeds of refinement runs start here, apart from the grid's 1..=N, so a
/// suggested density that equals a grid density adds runs instead of
/// repeating them.
pub const SEED_BASE: u64 = 1001;

/// The refinement of one EOS curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveRefinement {
    /// The collect curve id (`eos`, `eos-0`, ...).
    pub curve: String,
    /// The sweep group the new runs form.
    pub group: String,
    /// The curve's fixed parameters (its drive, contacts, ...).
    pub parameters: Params,
    pub suggest_phi: Vec<f64>,
    pub seeds: Vec<u64>,
    /// The equal-areas result the suggestion was made from (the aliases:
    /// the keys a refine.json of an older granlog has).
    #[serde(rename = "p_ea_pa_before", alias = "p_coex_pa_before")]
    pub p_coex_pa_before: f64,
    #[serde(rename = "p_ea_err_pa_before", alias = "p_coex_err_pa_before")]
    pub p_coex_err_pa_before: f64,
    /// Linearised σ(P_EA) before, and expected once all suggestions are run.
    #[serde(rename = "linear_p_ea_err_pa_before", alias = "linear_p_coex_err_pa_before")]
    pub linear_p_coex_err_pa_before: Option<f64>,
    #[serde(rename = "expected_p_ea_err_pa_after", alias = "expected_p_coex_err_pa_after")]
    pub expected_p_coex_err_pa_after: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    pub curve: String,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinePlan {
    pub format: String,
    /// The EOS group refined.
    pub from_group: String,
    pub points_per_curve: usize,
    pub curves: Vec<CurveRefinement>,
    #[serde(default)]
    pub skipped: Vec<Skipped>,
}

impl RefinePlan {
    pub fn read(dir: &Path) -> Result<Option<RefinePlan>> {
        let path = dir.join(REFINE_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(&path, e)),
        };
        let plan: RefinePlan = serde_json::from_str(&text)
            .map_err(|e| Error::ConfigFile { path: path.clone(), message: format!("not a granlog refinement plan: {e}") })?;
        if plan.format != REFINE_FORMAT {
            return Err(Error::ConfigFile { path, message: format!("format '{}' is not '{REFINE_FORMAT}'", plan.format) });
        }
        Ok(Some(plan))
    }

    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join(REFINE_FILE);
        let tmp = dir.join(format!(".{REFINE_FILE}.tmp"));
        let mut text = serde_json::to_string_pretty(self).map_err(|e| Error::config("refine", e.to_string()))?;
        text.push('\n');
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))
    }
}


/// Rounds a suggested density for a readable config (4 significant digits
/// move φ by < 0.05 %, far below the GP's resolution in ln v).
fn round_phi(phi: f64) -> f64 {
    let scale = 10f64.powi(3 - phi.abs().log10().floor() as i32);
    (phi * scale).round() / scale
}

/// Decides the refinement from a finished collect (its curves, and the
/// maxwell JSON it wrote in DIR/collect): per curve of `group`, the first
/// `points` distinct densities of its `suggest` list, each with `seeds` new
/// seeds.
pub fn decide(dir: &Path, all_curves: &[Curve], group: &str, points: usize, seeds: usize) -> RefinePlan {
    let mut curves = Vec::new();
    let mut skipped = Vec::new();
    let eos: Vec<_> = all_curves.iter().filter(|c| c.group == group).collect();
    let many = eos.len() > 1;
    for (k, c) in eos.into_iter().enumerate() {
        let skip = |reason: String| Skipped { curve: c.id.clone(), reason };
        let name = format!("maxwell-{}.json", c.id);
        let Some(json) = inputs::read::<Maxwell>(dir, &name) else {
            let path = dir.join(super::collect::COLLECT_DIR).join(&name);
            skipped.push(skip(format!("no equal-areas result ({} missing or unreadable)", path.display())));
            continue;
        };
        let Some(suggest) = &json.suggest else {
            skipped.push(skip("maxwell suggested no densities (no `suggest` list)".into()));
            continue;
        };
        // Distinct densities only: each becomes one config per seed.
        let mut unique: Vec<f64> = Vec::new();
        let mut expected = None;
        for s in suggest {
            let Some(phi) = inputs::finite_value(s.phi).filter(|x| *x > 0.0).map(round_phi) else { continue };
            if unique.len() < points && !unique.contains(&phi) {
                unique.push(phi);
                expected = inputs::finite_value(s.expected_p_coex_err);
            }
        }
        let (Some(p), Some(err)) = (json.p_ea_pa.get(), json.p_ea_err_pa.get()) else {
            skipped.push(skip("the equal-areas construction found no loop".into()));
            continue;
        };
        if unique.is_empty() {
            skipped.push(skip("maxwell suggested no densities".into()));
            continue;
        }
        curves.push(CurveRefinement {
            curve: c.id.clone(),
            group: if many { format!("{group}-refine-{k}") } else { format!("{group}-refine") },
            parameters: c.parameters.clone(),
            suggest_phi: unique,
            seeds: (0..seeds as u64).map(|i| SEED_BASE + i).collect(),
            p_coex_pa_before: p,
            p_coex_err_pa_before: err,
            linear_p_coex_err_pa_before: json.linear_p_ea_err_pa.flatten(),
            expected_p_coex_err_pa_after: expected,
        });
    }
    RefinePlan { format: REFINE_FORMAT.into(), from_group: group.into(), points_per_curve: points, curves, skipped }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_keeps_four_significant_digits() {
        assert_eq!(round_phi(0.018094036974241716), 0.01809);
        assert_eq!(round_phi(0.2345678), 0.2346);
        assert_eq!(round_phi(0.005), 0.005);
    }
}
