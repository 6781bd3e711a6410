//! Equation of state P(v) from small-cell (homogeneous) runs.
//!
//! Each /pressure message of a driven run is the average over one drive
//! period (or a whole number of them), so averaging messages averages whole
//! periods. Windows starting before the transient cut are dropped. Runs at
//! the same φ̄ (different seeds) are pooled: P is the mean of the run means.
//! P_err is the larger of two estimates of its error, so that neither a lucky
//! agreement of few seeds nor an underestimated within-run error hides the
//! other: P_err_seeds, the standard error of the run means (NaN for one run),
//! and P_err_blocks = sqrt(Σ σ_i²)/n, σ_i each run's own error of its mean
//! from its correlated per-window series ([`super::runs::run_error`]: blocks
//! of at least 2τ_int windows). A φ̄ with one run gets its block error.

use crate::error::{Error, Result};
use super::runs::run_error;
use crate::stats::{mean, std_error};
use crate::replay::typed::{Log, Message, RunMeta, Topic};
use crate::report::table::Table;
use std::path::{Path, PathBuf};

/// Default transient, in drive periods (or windows for undriven runs).
pub const DEFAULT_SKIP_PERIODS: f64 = 10.0;

/// The transient to skip, s: `skip` if given, else 10 drive periods.
pub fn skip_s(meta: &RunMeta, skip: Option<f64>) -> f64 {
    skip.unwrap_or_else(|| DEFAULT_SKIP_PERIODS * meta.drive_period_s().unwrap_or(meta.window_s))
}

/// Drive periods per window (1 for undriven runs, counting windows).
pub fn periods_per_window(meta: &RunMeta) -> f64 {
    meta.drive_period_s().map_or(1.0, |t| meta.window_s / t)
}

/// Warns when windows are not whole drive periods (a phase bias).
pub fn check_whole_periods(path: &Path, meta: &RunMeta) {
    let k = periods_per_window(meta);
    if meta.drive_period_s().is_some() && (k - k.round()).abs() > 1e-3 {
        eprintln!(
            "granlog: warning: {}: window_s = {} s is {k:.3} drive periods, not a whole number; averages carry a phase bias",
            path.display(),
            meta.window_s
        );
    }
}

/// The per-window pressure and temperature of one run after the transient.
#[derive(Debug, Clone)]
pub struct RunPressure {
    pub path: PathBuf,
    pub meta: RunMeta,
    pub p_pa: Vec<f64>,
    pub t_j: Vec<f64>,
    pub skip_s: f64,
    pub windows_skipped: usize,
}

impl RunPressure {
    pub fn periods(&self) -> f64 {
        self.p_pa.len() as f64 * periods_per_window(&self.meta)
    }
    pub fn mean_p(&self) -> f64 {
        mean(&self.p_pa)
    }
}

/// Streams /pressure and /stats of one log.
pub fn read_run(path: &Path, skip: Option<f64>) -> Result<RunPressure> {
    let mut log = Log::open(path)?.topics(&[Topic::Pressure, Topic::Stats]);
    let meta = log.meta().clone();
    check_whole_periods(path, &meta);
    if meta.has_end_walls() {
        eprintln!(
            "granlog: warning: {}: a cell with end walls (long cell); its whole-cell P is not that of a homogeneous state",
            path.display()
        );
    }
    let cut = skip_s(&meta, skip);
    let tol = 1e-9 + 1e-6 * meta.window_s;
    let (mut p, mut t, mut skipped) = (Vec::new(), Vec::new(), 0);
    log.each(|m| {
        match m.message {
            Message::Pressure(x) => {
                // A window shorter than configured would not span whole periods.
                if (x.window_s - meta.window_s).abs() > 1e-6 * meta.window_s {
                    skipped += 1;
                } else if x.time_s - x.window_s >= cut - tol {
                    p.push(x.p_pa);
                } else {
                    skipped += 1;
                }
            }
            Message::Stats(s) => {
                if s.time_s - meta.window_s >= cut - tol {
                    t.push(s.temperature_j);
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    if p.is_empty() {
        // A log without any window needs a longer run, not a shorter --skip.
        let message = if skipped == 0 {
            format!(
                "no /pressure window at all: the run is shorter than one window ({:.4} s); record a longer run (--duration), at least {:.4} s for the default --skip",
                meta.window_s,
                cut + meta.window_s
            )
        } else {
            format!("no /pressure window after the transient cut at {cut:.4} s (log has {skipped} windows before it); use a shorter --skip")
        };
        return Err(Error::BadLog { path: path.to_path_buf(), message });
    }
    Ok(RunPressure { path: path.to_path_buf(), meta, p_pa: p, t_j: t, skip_s: cut, windows_skipped: skipped })
}

/// One EOS row. Its JSON keys are the CSV columns ([`COLUMNS`]); non-finite
/// values are null (empty in the CSV).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct EosPoint {
    /// Volume per particle in units of the particle volume, 1/phi.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub v: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub phi: f64,
    /// Mean pressure ½(P_xx + P_yy) over the runs, Pa.
    #[serde(rename = "p_pa", alias = "p", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p: f64,
    /// Its error, Pa: the larger of `p_err_seeds_pa` and `p_err_blocks_pa`.
    #[serde(rename = "p_err_pa", alias = "p_err", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_err: f64,
    /// Granular temperature (mean kinetic energy per translational degree of freedom), J.
    #[serde(rename = "temperature_j", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub t: f64,
    pub n_runs: usize,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub periods: f64,
    /// Standard error of the run means (NaN for a single run), Pa.
    #[serde(rename = "p_err_seeds_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_err_seeds: f64,
    /// sqrt(Σ σ_i²)/n from each run's own error of its mean, Pa.
    #[serde(rename = "p_err_blocks_pa", with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub p_err_blocks: f64,
    /// Mean over the runs of the integrated autocorrelation time of P, windows.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub tau_windows: f64,
}

/// What `analyze eos --json` prints: the pooled points and what went in.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EosReport {
    /// The CSV written (--output), if any.
    pub output: Option<String>,
    pub points: Vec<EosPoint>,
    /// Runs pooled.
    pub runs: usize,
    /// Transient skipped, s (the first run's: 10 drive periods unless --skip).
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub skip_s: f64,
}

/// Parameters that runs pooled into one EOS must share.
const SAME_KEYS: [&str; 7] =
    ["diameter_m", "restitution", "amplitude_m", "frequency_hz", "gravity_m_per_s2", "contact_time_s", "boundaries"];

/// Fails when two runs differ in a parameter other than seed and φ̄ (and,
/// unless `allow_box`, the cell size).
pub fn check_consistent(runs: &[RunPressure], allow_box: bool) -> Result<()> {
    let Some(first) = runs.first() else { return Ok(()) };
    for r in &runs[1..] {
        let mut keys: Vec<&str> = SAME_KEYS.to_vec();
        if !allow_box {
            keys.push("box_m");
        }
        for k in keys {
            let (a, b) = (first.meta.raw.get(k), r.meta.raw.get(k));
            if a != b {
                return Err(Error::Analysis(format!(
                    "runs differ in '{k}': {} has {}, {} has {}; analyse them separately",
                    first.path.display(),
                    a.map_or("(none)", |s| s.as_str()),
                    r.path.display(),
                    b.map_or("(none)", |s| s.as_str())
                )));
            }
        }
    }
    Ok(())
}

/// Pools runs of equal φ̄ (relative tolerance `phi_tol`) into EOS points, sorted by v.
pub fn pool(runs: &[RunPressure], phi_tol: f64) -> Vec<EosPoint> {
    let mut groups: Vec<Vec<&RunPressure>> = Vec::new();
    let mut order: Vec<&RunPressure> = runs.iter().collect();
    order.sort_by(|a, b| a.meta.volume_fraction.total_cmp(&b.meta.volume_fraction));
    for r in order {
        match groups.last_mut() {
            Some(g) if (g[0].meta.volume_fraction - r.meta.volume_fraction).abs() <= phi_tol * g[0].meta.volume_fraction => {
                g.push(r)
            }
            _ => groups.push(vec![r]),
        }
    }
    let mut out: Vec<EosPoint> = groups.iter().map(|g| point(g)).collect();
    out.sort_by(|a, b| a.v.total_cmp(&b.v));
    out
}

fn point(g: &[&RunPressure]) -> EosPoint {
    let means: Vec<f64> = g.iter().map(|r| r.mean_p()).collect();
    let errs: Vec<_> = g.iter().map(|r| run_error(&r.p_pa)).collect();
    let n = g.len() as f64;
    let p_err_blocks = errs.iter().map(|e| e.err * e.err).sum::<f64>().sqrt() / n;
    let p_err_seeds = if g.len() >= 2 { std_error(&means) } else { f64::NAN };
    // NaN-aware max: one run has no seed error; a 1-window run has no block error.
    let p_err = match (p_err_seeds.is_finite(), p_err_blocks.is_finite()) {
        (true, true) => p_err_seeds.max(p_err_blocks),
        (true, false) => p_err_seeds,
        _ => p_err_blocks,
    };
    let taus: Vec<f64> = errs.iter().map(|e| e.tau).filter(|t| t.is_finite()).collect();
    let phi = mean(&g.iter().map(|r| r.meta.volume_fraction).collect::<Vec<_>>());
    let temps: Vec<f64> = g.iter().filter(|r| !r.t_j.is_empty()).map(|r| mean(&r.t_j)).collect();
    EosPoint {
        v: 1.0 / phi,
        phi,
        p: mean(&means),
        p_err,
        t: if temps.is_empty() { f64::NAN } else { mean(&temps) },
        n_runs: g.len(),
        periods: g.iter().map(|r| r.periods()).sum(),
        p_err_seeds,
        p_err_blocks,
        tau_windows: if taus.is_empty() { f64::NAN } else { mean(&taus) },
    }
}

/// The CSV columns (docs/glossary.md); the first seven are a contract, new
/// ones go at the end.
pub const COLUMNS: [&str; 10] =
    ["v", "phi", "p_pa", "p_err_pa", "temperature_j", "n_runs", "periods", "p_err_seeds_pa", "p_err_blocks_pa", "tau_windows"];

/// The column names tables written before the glossary used (`P`, `P_err`,
/// ...), which readers still accept.
pub const LEGACY_COLUMNS: [(&str, &str); 5] =
    [("p_pa", "P"), ("p_err_pa", "P_err"), ("temperature_j", "T"), ("p_err_seeds_pa", "P_err_seeds"), ("p_err_blocks_pa", "P_err_blocks")];

/// A column of `t` by its name, or by the name it had before the glossary.
pub fn column_or_legacy(t: &Table, name: &str) -> Option<Vec<f64>> {
    t.column(name).or_else(|| LEGACY_COLUMNS.iter().find(|(n, _)| *n == name).and_then(|(_, old)| t.column(old)))
}

pub fn to_table(points: &[EosPoint]) -> Table {
    let mut t = Table::new(&COLUMNS);
    for p in points {
        t.push(vec![p.v, p.phi, p.p, p.p_err, p.t, p.n_runs as f64, p.periods, p.p_err_seeds, p.p_err_blocks, p.tau_windows]);
    }
    t
}

/// EOS points from a table with columns v and P (P_err optional), sorted by v.
pub struct EosTable {
    pub v: Vec<f64>,
    pub p: Vec<f64>,
    pub p_err: Option<Vec<f64>>,
}

impl EosTable {
    pub fn read(path: &Path) -> Result<EosTable> {
        let t = Table::read(path)?;
        Self::from_table(path, &t)
    }

    pub fn from_table(path: &Path, t: &Table) -> Result<EosTable> {
        let need = |c: &str| {
            t.column(c).ok_or_else(|| Error::BadLog {
                path: path.to_path_buf(),
                message: format!("not an EOS table: no column '{c}' (have: {})", t.columns.join(", ")),
            })
        };
        let v = need("v")?;
        let p = column_or_legacy(t, "p_pa").map_or_else(|| need("p_pa"), Ok)?;
        let e = column_or_legacy(t, "p_err_pa");
        let mut idx: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite() && p[i].is_finite()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let p_err = e.and_then(|e| {
            let s: Vec<f64> = idx.iter().map(|&i| e[i]).collect();
            s.iter().all(|x| x.is_finite() && *x > 0.0).then_some(s)
        });
        Ok(EosTable { v: idx.iter().map(|&i| v[i]).collect(), p: idx.iter().map(|&i| p[i]).collect(), p_err })
    }

    /// The rows with φ = 1/v ≤ `phi_max`, and how many were left out. A
    /// near-packed bed (φ̄ ≳ 0.3) makes P(v) so steep that a stationary
    /// smoother bends through the loop to follow it; the construction
    /// needs only the densities around the loop.
    pub fn densest(&self, phi_max: f64) -> (EosTable, usize) {
        let keep: Vec<usize> = (0..self.v.len()).filter(|&i| 1.0 / self.v[i] <= phi_max).collect();
        let pick = |x: &[f64]| keep.iter().map(|&i| x[i]).collect::<Vec<f64>>();
        let t = EosTable { v: pick(&self.v), p: pick(&self.p), p_err: self.p_err.as_deref().map(pick) };
        (t, self.v.len() - keep.len())
    }
}

#[cfg(test)]
mod densest_tests {
    use super::EosTable;

    #[test]
    fn densest_keeps_rows_up_to_phi_max_and_counts_the_rest() {
        let t = EosTable { v: vec![3.125, 4.0, 10.0, 100.0], p: vec![60.0, 20.0, 12.0, 13.0], p_err: Some(vec![2.0, 0.1, 0.1, 0.1]) };
        let (k, left) = t.densest(0.25);
        assert_eq!(left, 1);
        assert_eq!(k.v, vec![4.0, 10.0, 100.0]);
        assert_eq!(k.p, vec![20.0, 12.0, 13.0]);
        assert_eq!(k.p_err, Some(vec![0.1, 0.1, 0.1]));
    }
}
