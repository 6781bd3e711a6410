//! The analyzers, called as `granlog analyze <sub>` calls them (same
//! library calls, same options and defaults, same checks), their typed
//! results returned as the JSON text `--json` prints.

use crate::{GranlogError, json, py_err};
use granlog_analysis::analysis::coexistence::{Classify, Coexistence, CoexistenceReport, coexistence, lever_runs};
use granlog_analysis::analysis::eos::{EosTable, RunPressure, check_consistent, pool, read_run};
use granlog_analysis::analysis::long::{LongOptions, LongRun, THERMAL_TOLERANCE, read_long};
use granlog_analysis::analysis::maxwell::{EosMethod, MaxwellOptions, SmoothEos, maxwell_with};
use granlog_analysis::analysis::runs::check_distinct;
use granlog_analysis::analysis::{self as an, par_map};
use granlog_analysis::{Error, Result};
use pyo3::prelude::*;
use std::path::PathBuf;

/// An EOS as points: v, P (Pa) and, when every one is usable, P's errors.
type EosPoints = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);

/// The long-cell options of `analyze coexistence` and the others.
#[derive(Clone, Copy)]
struct Long {
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
}

impl Long {
    fn options(&self, block_windows: usize) -> LongOptions {
        LongOptions {
            skip: self.skip,
            margin_d: self.margin_d,
            wall_margin_d: self.wall_margin_d,
            block_windows,
            keep_without_interface: false,
            thermal_tolerance: self.thermal_tolerance,
            all_spans: self.all_spans,
        }
    }
    fn pooling(&self) -> LongOptions {
        LongOptions { keep_without_interface: true, ..self.options(5) }
    }
    fn check(self) -> PyResult<Self> {
        if !(self.thermal_tolerance > 0.0 && self.thermal_tolerance < 1.0) {
            return Err(GranlogError::new_err(format!("thermal_tolerance {} is not between 0 and 1", self.thermal_tolerance)));
        }
        Ok(self)
    }
}

fn classified(lr: &[LongRun], wall_margin: f64, min_interface_fraction: f64, min_contrast: f64) -> Vec<Coexistence> {
    let k = Classify { min_single_interface_fraction: min_interface_fraction, min_plateau_contrast: min_contrast };
    lr.iter()
        .map(|r| {
            let mut c = coexistence(r, wall_margin);
            c.classify(&k);
            c
        })
        .collect()
}

fn method(name: &str) -> PyResult<EosMethod> {
    match name {
        "gp" => Ok(EosMethod::Gp),
        "chebyshev" => Ok(EosMethod::Chebyshev),
        other => Err(GranlogError::new_err(format!("method '{other}': expected 'gp' or 'chebyshev'"))),
    }
}

fn runs_pressure(paths: &[PathBuf], skip: Option<f64>, allow_box: bool) -> Result<Vec<RunPressure>> {
    check_distinct(paths)?;
    let rs: Vec<RunPressure> = par_map(paths, |p| read_run(p, skip))?;
    check_consistent(&rs, allow_box)?;
    Ok(rs)
}

/// `analyze eos`: the pooled EOS points (the rows of eos.csv), as JSON.
#[pyfunction]
#[pyo3(signature = (paths, skip = None))]
fn eos(py: Python<'_>, paths: Vec<PathBuf>, skip: Option<f64>) -> PyResult<String> {
    let pts = py.detach(|| runs_pressure(&paths, skip, false).map(|rs| pool(&rs, 1e-6))).map_err(py_err)?;
    json(&pts)
}

/// `analyze sizes --json`.
#[pyfunction]
#[pyo3(signature = (paths, skip = None))]
fn sizes(py: Python<'_>, paths: Vec<PathBuf>, skip: Option<f64>) -> PyResult<String> {
    let pts = py.detach(|| runs_pressure(&paths, skip, true).map(|rs| an::sizes::sizes(&rs))).map_err(py_err)?;
    json(&pts)
}

/// An EOS table (v, P, P_err) read as `analyze maxwell` reads it.
#[pyfunction]
fn read_eos_table(path: PathBuf) -> PyResult<EosPoints> {
    let t = EosTable::read(&path).map_err(py_err)?;
    Ok((t.v, t.p, t.p_err))
}

/// `analyze maxwell --json` on the points v, p (and p_err).
#[pyfunction]
#[pyo3(signature = (v, p, p_err = None, bootstrap = 200, method_name = "gp", suggest = 0))]
fn maxwell(py: Python<'_>, v: Vec<f64>, p: Vec<f64>, p_err: Option<Vec<f64>>, bootstrap: usize, method_name: &str, suggest: usize) -> PyResult<String> {
    let opts = MaxwellOptions { method: method(method_name)?, samples: bootstrap, seed: 1, suggest };
    let r = py.detach(|| maxwell_with(&v, &p, p_err.as_deref(), opts)).map_err(py_err)?;
    json(&r)
}

fn read_longs(paths: &[PathBuf], opts: &LongOptions) -> Result<Vec<LongRun>> {
    par_map(paths, |p| read_long(p, opts))
}

/// `analyze coexistence --json`.
#[pyfunction]
#[pyo3(signature = (paths, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false, min_interface_fraction = 0.7, min_contrast = 2.5))]
fn coexistence_runs(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
    min_interface_fraction: f64,
    min_contrast: f64,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let cs = py
        .detach(|| -> Result<Vec<Coexistence>> {
            check_distinct(&paths)?;
            let lr = read_longs(&paths, &long.pooling())?;
            Ok(classified(&lr, wall_margin_d, min_interface_fraction, min_contrast))
        })
        .map_err(py_err)?;
    json(&CoexistenceReport::new(&cs))
}

/// `analyze lever --json`.
#[pyfunction]
#[pyo3(signature = (paths, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false, min_interface_fraction = 0.7, min_contrast = 2.5))]
fn lever(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
    min_interface_fraction: f64,
    min_contrast: f64,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let l = py
        .detach(|| {
            check_distinct(&paths)?;
            let lr = read_longs(&paths, &long.pooling())?;
            lever_runs(&classified(&lr, wall_margin_d, min_interface_fraction, min_contrast))
        })
        .map_err(py_err)?;
    json(&l)
}

/// `analyze correlate --json`.
#[pyfunction]
#[pyo3(signature = (path, max_lag_s = None, surrogates = an::correlate::DEFAULT_SURROGATES, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false))]
fn correlate(
    py: Python<'_>,
    path: PathBuf,
    max_lag_s: Option<f64>,
    surrogates: usize,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let c = py.detach(|| an::correlate::correlate_with(&read_long(&path, &long.options(5))?, max_lag_s, surrogates)).map_err(py_err)?;
    json(&c)
}

fn smooth(v: &[f64], p: &[f64], p_err: Option<&[f64]>) -> Result<SmoothEos> {
    SmoothEos::fit(v, p, p_err).map_err(|e| Error::Analysis(format!("fitting the EOS: {}", granlog_schema::error::with_causes(&e))))
}

/// `analyze work --json` against the EOS points v, p (and p_err).
#[pyfunction]
#[pyo3(signature = (path, v, p, p_err = None, bins = 15, bootstrap = 200, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false))]
fn work(
    py: Python<'_>,
    path: PathBuf,
    v: Vec<f64>,
    p: Vec<f64>,
    p_err: Option<Vec<f64>>,
    bins: usize,
    bootstrap: usize,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let w = py
        .detach(|| -> Result<_> {
            let r = read_long(&path, &long.options(5))?;
            let w = an::work::work(&r, &smooth(&v, &p, p_err.as_deref())?, bins)?;
            // The prediction's EOS error, as `analyze work --bootstrap N`.
            if bootstrap == 0 {
                return Ok(w);
            }
            Ok(w.with_eos_error(&an::work::prediction_error(&r, &v, &p, p_err.as_deref(), bootstrap, 1)?))
        })
        .map_err(py_err)?;
    json(&w)
}

/// `analyze compare --json` of the EOS points v, p (and p_err) and long-cell logs.
#[pyfunction]
#[pyo3(signature = (v, p, p_err, paths, bootstrap = 200, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false, min_interface_fraction = 0.7, min_contrast = 2.5))]
fn compare(
    py: Python<'_>,
    v: Vec<f64>,
    p: Vec<f64>,
    p_err: Option<Vec<f64>>,
    paths: Vec<PathBuf>,
    bootstrap: usize,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
    min_interface_fraction: f64,
    min_contrast: f64,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let out = py
        .detach(|| {
            check_distinct(&paths)?;
            let mx = an::maxwell::maxwell(&v, &p, p_err.as_deref(), bootstrap, 1)?;
            let lr = read_longs(&paths, &long.pooling())?;
            let cs = classified(&lr, wall_margin_d, min_interface_fraction, min_contrast);
            if !cs.iter().any(|c| c.separated) {
                let why: Vec<String> = cs.iter().map(|c| format!("{}: {}", c.path, c.classification_reason)).collect();
                return Err(Error::Analysis(format!(
                    "none of the {} long-cell runs is separated, so there is no P* or binodal to compare ({})",
                    cs.len(),
                    why.join("; ")
                )));
            }
            Ok(an::compare::compare(&mx, &cs))
        })
        .map_err(py_err)?;
    json(&out)
}

/// `analyze phases` (the rows of phases.csv) as JSON {columns, rows}, non-finite values null.
#[pyfunction]
#[pyo3(signature = (path, eos = None, periods = 5, skip = None, margin_d = None, thermal_tolerance = THERMAL_TOLERANCE, wall_margin_d = 5.0, all_spans = false))]
fn phases(
    py: Python<'_>,
    path: PathBuf,
    eos: Option<EosPoints>,
    periods: usize,
    skip: Option<f64>,
    margin_d: Option<f64>,
    thermal_tolerance: f64,
    wall_margin_d: f64,
    all_spans: bool,
) -> PyResult<String> {
    let long = Long { skip, margin_d, thermal_tolerance, wall_margin_d, all_spans }.check()?;
    let t = py
        .detach(|| -> Result<_> {
            let r = read_long(&path, &long.options(periods))?;
            let fit = eos.as_ref().map(|(v, p, e)| smooth(v, p, e.as_deref())).transpose()?;
            Ok(an::phases::table(&r, fit.as_ref()))
        })
        .map_err(py_err)?;
    json(&BlockTable { columns: &t.columns, rows: &t.rows })
}

/// `phases`' blocks as JSON: the column names, then each block's values
/// in that order (null where not finite).
#[derive(serde::Serialize)]
struct BlockTable<'a> {
    columns: &'a [String],
    rows: &'a [Vec<f64>],
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    for f in [
        wrap_pyfunction!(eos, m)?,
        wrap_pyfunction!(sizes, m)?,
        wrap_pyfunction!(read_eos_table, m)?,
        wrap_pyfunction!(maxwell, m)?,
        wrap_pyfunction!(coexistence_runs, m)?,
        wrap_pyfunction!(lever, m)?,
        wrap_pyfunction!(correlate, m)?,
        wrap_pyfunction!(work, m)?,
        wrap_pyfunction!(compare, m)?,
        wrap_pyfunction!(phases, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
