//! `granlog._granlog`: the Rust reader and analyzers for Python. Thin on
//! purpose: each function reads through `granlog_analysis` exactly as the
//! CLI does and hands back plain data (little-endian f64 bytes for arrays,
//! JSON text for the analyzers' typed results, serialised as `--json`
//! serialises them); `granlog/__init__.py` makes numpy arrays and pandas
//! frames of it. Long work runs with the GIL released.
#![forbid(unsafe_code)]

mod analyzers;

use granlog_analysis::replay::columns::{self, Bins, Values};
use granlog_analysis::replay::typed::{Log, Message, Topic};
use granlog_analysis::replay::{embedded, info};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::PathBuf;

pyo3::create_exception!(_granlog, GranlogError, PyException, "A log or table granlog cannot read, or an analysis without an answer.");

/// A granlog error as a Python exception: a missing file is
/// FileNotFoundError, everything else GranlogError with the CLI's message.
pub(crate) fn py_err(e: granlog_analysis::Error) -> PyErr {
    use granlog_analysis::Error as E;
    let io = match &e {
        E::Io { source, .. } | E::Log(granlog_schema::Error::Io { source, .. }) => Some(source.kind()),
        _ => None,
    };
    let message = granlog_schema::error::with_causes(&e);
    if io == Some(std::io::ErrorKind::NotFound) {
        return pyo3::exceptions::PyFileNotFoundError::new_err(message);
    }
    GranlogError::new_err(message)
}

pub(crate) fn json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| GranlogError::new_err(format!("serialising the result: {e}")))
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    PyBytes::new(py, &b)
}

/// `granlog info --json` of a log, as JSON text.
#[pyfunction]
fn info_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    let i = py.detach(|| info::info(&path)).map_err(py_err)?;
    json(&i)
}

/// The log's parsed `run` metadata (numbers as numbers), as JSON text.
#[pyfunction]
fn meta_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    let log = py.detach(|| Log::open(&path)).map_err(py_err)?;
    json(log.meta())
}

/// The log's embedded config (config.toml), as TOML text.
#[pyfunction]
fn config_toml(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    py.detach(|| embedded::embedded_config(&path)).map_err(py_err)
}

/// The log's embedded config as JSON text (TOML tables as objects).
#[pyfunction]
fn config_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    let text = config_toml(py, path.clone())?;
    let t: toml::Table = toml::from_str(&text).map_err(|e| GranlogError::new_err(format!("{}: config.toml: {e}", path.display())))?;
    json(&t)
}

/// Scalar columns of a topic: a list of (name, unit, kind, data) with kind
/// "f64" or "u64" (data: little-endian bytes), "bool" or "list" (data: a list).
#[pyfunction]
fn scalar_table<'py>(py: Python<'py>, path: PathBuf, topic: String) -> PyResult<Bound<'py, PyList>> {
    let t = py.detach(|| columns::scalar_table(&path, &topic)).map_err(py_err)?;
    let out = PyList::empty(py);
    for c in t.columns {
        let (kind, data): (&str, Bound<'py, PyAny>) = match c.values {
            Values::F64(v) => ("f64", f64_bytes(py, &v).into_any()),
            Values::U64(v) => ("u64", PyBytes::new(py, &v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>()).into_any()),
            Values::Bool(v) => ("bool", PyList::new(py, v)?.into_any()),
            Values::ListF64(v) => ("list", PyList::new(py, v)?.into_any()),
        };
        out.append((c.name, c.unit, kind, data))?;
    }
    Ok(out)
}

/// Binned fields of a profile topic: a dict with t_s, window_s, x_m,
/// x_edges_m (bytes), n_windows, n_bins and fields [(name, unit, bytes)].
#[pyfunction]
#[pyo3(signature = (path, topic, bins = "fine"))]
fn profiles<'py>(py: Python<'py>, path: PathBuf, topic: String, bins: &str) -> PyResult<Bound<'py, PyDict>> {
    let bins = match bins {
        "fine" => Bins::Fine,
        "coarse" => Bins::Coarse,
        other => return Err(GranlogError::new_err(format!("bins '{other}': expected 'fine' or 'coarse'"))),
    };
    let p = py.detach(|| columns::profiles(&path, &topic, bins)).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("topic", &p.topic)?;
    d.set_item("t_s", f64_bytes(py, &p.t_s))?;
    d.set_item("window_s", f64_bytes(py, &p.window_s))?;
    d.set_item("x_m", f64_bytes(py, &p.x_m))?;
    d.set_item("x_edges_m", f64_bytes(py, &p.x_edges_m))?;
    d.set_item("n_windows", p.t_s.len())?;
    d.set_item("n_bins", p.x_m.len())?;
    let fields = PyList::empty(py);
    for (name, unit, v) in &p.fields {
        fields.append((name, unit, f64_bytes(py, v)))?;
    }
    d.set_item("fields", fields)?;
    Ok(d)
}

/// One /particles snapshot as a dict (arrays as little-endian f64 bytes).
fn snapshot_dict<'py>(py: Python<'py>, p: &granlog_schema::v1::Particles) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", p.step)?;
    d.set_item("t_s", p.time_s)?;
    for (k, v) in [("x_m", &p.x_m), ("y_m", &p.y_m), ("z_m", &p.z_m), ("vx_m_per_s", &p.vx_m_per_s), ("vy_m_per_s", &p.vy_m_per_s), ("vz_m_per_s", &p.vz_m_per_s)] {
        d.set_item(k, f64_bytes(py, v))?;
    }
    Ok(d)
}

/// The /particles snapshots of a log, one at a time (bounded memory).
#[pyclass(module = "granlog._granlog")]
struct Snapshots {
    // A pyclass is shared between threads; the log is read by one at a time.
    log: std::sync::Mutex<Option<Log>>,
}

#[pymethods]
impl Snapshots {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let log = py.detach(|| Log::open(&path)).map_err(py_err)?.topics(&[Topic::Particles]);
        Ok(Snapshots { log: std::sync::Mutex::new(Some(log)) })
    }
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }
    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let mut guard = self.log.lock().map_err(|_| GranlogError::new_err("a snapshot reader that failed before"))?;
        let Some(log) = guard.as_mut() else { return Ok(None) };
        let next = py.detach(|| log.next_message()).map_err(py_err)?;
        match next {
            Some(s) => match s.message {
                Message::Particles(p) => Ok(Some(snapshot_dict(py, &p)?)),
                _ => Err(GranlogError::new_err("a non-/particles message from a /particles stream")),
            },
            None => {
                *guard = None;
                Ok(None)
            }
        }
    }
}

/// The snapshot nearest to `t_s` (the last one when None); None if the log has no snapshot.
#[pyfunction]
#[pyo3(signature = (path, t_s = None))]
fn nearest_snapshot<'py>(py: Python<'py>, path: PathBuf, t_s: Option<f64>) -> PyResult<Option<Bound<'py, PyDict>>> {
    let best = py
        .detach(|| -> granlog_analysis::Result<Option<granlog_schema::v1::Particles>> {
            let mut best: Option<granlog_schema::v1::Particles> = None;
            for item in Log::open(&path)?.stream::<granlog_schema::v1::Particles>() {
                let (_, p) = item?;
                let closer = match (&best, t_s) {
                    (None, _) | (Some(_), None) => true,
                    // Ties go to the earlier snapshot.
                    (Some(b), Some(t)) => (p.time_s - t).abs() < (b.time_s - t).abs(),
                };
                if closer {
                    best = Some(p);
                }
            }
            Ok(best)
        })
        .map_err(py_err)?;
    best.map(|p| snapshot_dict(py, &p)).transpose()
}

/// Heights of the bottom and top plates' inner surfaces at `t_s`, m (None without plates).
#[pyfunction]
fn plates_at(py: Python<'_>, path: PathBuf, t_s: f64) -> PyResult<Option<(f64, f64)>> {
    let log = py.detach(|| Log::open(&path)).map_err(py_err)?;
    Ok(columns::plates_at(log.meta(), t_s))
}

#[pymodule]
fn _granlog(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GranlogError", m.py().get_type::<GranlogError>())?;
    m.add_class::<Snapshots>()?;
    for f in [
        wrap_pyfunction!(info_json, m)?,
        wrap_pyfunction!(meta_json, m)?,
        wrap_pyfunction!(config_toml, m)?,
        wrap_pyfunction!(config_json, m)?,
        wrap_pyfunction!(scalar_table, m)?,
        wrap_pyfunction!(profiles, m)?,
        wrap_pyfunction!(nearest_snapshot, m)?,
        wrap_pyfunction!(plates_at, m)?,
    ] {
        m.add_function(f)?;
    }
    analyzers::register(m)
}
