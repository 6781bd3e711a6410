"""Read granlog's MCAP logs into numpy and pandas, and run its analyzers.

The reading and the analyses are granlog's own Rust code (the extension
module ``granlog._granlog``), so Python and the command line read a log the
same way and the analyzers return what ``granlog analyze ... --json``
prints. Units are SI and every column name ends in its unit (``t_s``,
``p_pa``, ``x_m``); docs/python.md lists them.

    >>> import granlog
    >>> log = granlog.open("small-cell.mcap")
    >>> log.status
    'complete'
    >>> df = log.frame("/pressure")          # one row per window
    >>> snap = log.particles()               # the last snapshot
    >>> snap["position_m"].shape
    (1000, 3)
"""

from __future__ import annotations

import json as _json
import os
from typing import Any, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _granlog
from ._granlog import GranlogError

__version__: str = _granlog.__version__

__all__ = [
    "GranlogError",
    "Log",
    "__version__",
    "coexistence",
    "compare",
    "correlate",
    "eos",
    "lever",
    "maxwell",
    "open",
    "phases",
    "read_eos_table",
    "sizes",
    "work",
]

PathLike = Union[str, "os.PathLike[str]"]


def _f64(b: bytes) -> np.ndarray:
    return np.frombuffer(b, dtype="<f8").copy()


def _snapshot(raw: Dict[str, Any], plates: Optional[tuple]) -> Dict[str, Any]:
    n = len(raw["x_m"]) // 8
    pos = np.column_stack([_f64(raw["x_m"]), _f64(raw["y_m"]), _f64(raw["z_m"])]).reshape(n, 3)
    vel = np.column_stack([_f64(raw["vx_m_per_s"]), _f64(raw["vy_m_per_s"]), _f64(raw["vz_m_per_s"])]).reshape(n, 3)
    out: Dict[str, Any] = {
        "t_s": raw["t_s"],
        "step": raw["step"],
        "id": np.arange(n, dtype=np.int64),
        "position_m": pos,
        "velocity_m_per_s": vel,
    }
    if plates is not None:
        out["bottom_z_m"], out["top_z_m"] = plates
    return out


class Log:
    """An open granlog log. Reading is lazy: each call streams the file.

    Attributes:
        path: the file.
        topics: topic name -> {"schema", "messages", "first_time_s", "last_time_s", "rate_hz", ...}.
        metadata: the MCAP metadata records as written ({"run": {...}, "run_end": {...}}, strings).
        meta: the "run" record parsed (numbers as numbers; box_m, boundaries as lists).
        config: the run's resolved config (config.toml) as a dict.
        status: "complete", "recovered", "unstable" or "unfinished" (a killed run, read to its last chunk).
    """

    def __init__(self, path: PathLike):
        self.path: str = os.fspath(path)
        info = _json.loads(_granlog.info_json(self.path))
        self._info = info
        self.topics: Dict[str, Dict[str, Any]] = {t["topic"]: t for t in info["topics"]}
        self.metadata: Dict[str, Dict[str, str]] = info["metadata"]
        self.meta: Dict[str, Any] = _json.loads(_granlog.meta_json(self.path))
        self.status: str = info["status"]
        self._config: Optional[Dict[str, Any]] = None

    def __repr__(self) -> str:
        return f"granlog.Log({self.path!r}, status={self.status!r}, topics={sorted(self.topics)})"

    @property
    def config(self) -> Dict[str, Any]:
        """The run's resolved config (its config.toml attachment) as a dict."""
        if self._config is None:
            self._config = _json.loads(_granlog.config_json(self.path))
        return self._config

    @property
    def config_toml(self) -> str:
        """The same config as TOML text, as `granlog config --from-log` prints it."""
        return _granlog.config_toml(self.path)

    def frame(self, topic: str) -> pd.DataFrame:
        """A scalar topic (/pressure, /stats, /wall, /interface) as a DataFrame, one row per message.

        Column names end in their SI unit; ``df.attrs["units"]`` maps each to its unit.
        For /pressure, ``p_pa`` is the whole cell's (P_xx + P_yy)/2 as recorded, and
        ``p_xx_pa`` ... ``p_yz_pa``, ``p_kinetic_*_pa``, ``p_contact_*_pa`` its tensors.
        """
        cols: Dict[str, Any] = {}
        units: Dict[str, str] = {}
        for name, unit, kind, data in _granlog.scalar_table(self.path, topic):
            if kind == "f64":
                cols[name] = _f64(data)
            elif kind == "u64":
                cols[name] = np.frombuffer(data, dtype="<u8").copy()
            elif kind == "bool":
                cols[name] = np.asarray(data, dtype=bool)
            else:
                cols[name] = pd.Series([np.asarray(x, dtype=float) for x in data], dtype=object)
            units[name] = unit
        df = pd.DataFrame(cols)
        df.attrs["units"] = units
        df.attrs["topic"] = topic
        return df

    def profiles(self, topic: str, bins: str = "fine") -> Dict[str, np.ndarray]:
        """The binned fields of /pressure (5 d bins) or /density (``bins="fine"``: 1 d, ``"coarse"``: 5 d).

        Returns a dict: ``t_s`` and ``window_s`` (n_windows,), ``x_m`` (bin centres) and
        ``x_edges_m`` (n_bins + 1,), and each field as an (n_windows, n_bins) array:
        /pressure ``p_pa`` (per bin (P_xx + P_yy)/2), ``p_xx_pa``, ``p_yy_pa``, ``p_zz_pa``,
        ``p_kinetic_xx_pa``; /density ``phi``.
        """
        raw = _granlog.profiles(self.path, topic, bins)
        nw, nb = raw["n_windows"], raw["n_bins"]
        out: Dict[str, np.ndarray] = {k: _f64(raw[k]) for k in ("t_s", "window_s", "x_m", "x_edges_m")}
        for name, _unit, data in raw["fields"]:
            out[name] = _f64(data).reshape(nw, nb)
        return out

    def particles(self, t: Optional[float] = None) -> Dict[str, Any]:
        """The /particles snapshot nearest to simulated time ``t`` s (the last one by default).

        A dict of ``position_m`` (N×3), ``velocity_m_per_s`` (N×3), ``id`` (N,; particle
        indices are stable for the whole run), ``t_s``, ``step`` and, in cells with plates,
        ``bottom_z_m`` and ``top_z_m`` (the plates' inner surfaces at ``t_s``).
        """
        raw = _granlog.nearest_snapshot(self.path, t)
        if raw is None:
            raise GranlogError(f"{self.path}: no /particles snapshot")
        return _snapshot(raw, _granlog.plates_at(self.path, raw["t_s"]))

    def snapshots(self) -> Iterator[Dict[str, Any]]:
        """Every /particles snapshot in log order, one at a time (as :meth:`particles` returns them)."""
        for raw in _granlog.Snapshots(self.path):
            yield _snapshot(raw, _granlog.plates_at(self.path, raw["t_s"]))


def open(path: PathLike) -> Log:  # noqa: A001 - the package's entry point, as in granlog.open
    """Opens a granlog log (a killed run's too: it is read to its last complete chunk)."""
    return Log(path)


def _paths(paths: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    if isinstance(paths, (str, os.PathLike)):
        return [os.fspath(paths)]
    return [os.fspath(p) for p in paths]


def read_eos_table(path: PathLike) -> pd.DataFrame:
    """An EOS CSV (``analyze eos --output``) read as ``analyze maxwell`` reads it.

    Columns ``v``, ``p_pa``, ``p_err_pa`` (NaN throughout when the table has no usable
    errors, as maxwell then infers a noise level), sorted by v.
    """
    v, p, e = _granlog.read_eos_table(os.fspath(path))
    return pd.DataFrame({"v": v, "p_pa": p, "p_err_pa": e if e is not None else [np.nan] * len(v)})


def _eos_points(table: Any) -> tuple:
    """(v, p, p_err) of an EOS: a CSV path, a DataFrame or dict with v and p_pa (or the older P), optional p_err_pa (or P_err)."""
    if isinstance(table, (str, os.PathLike)):
        return _granlog.read_eos_table(os.fspath(table))
    cols = {k: np.asarray(table[k], dtype=float) for k in (table.columns if hasattr(table, "columns") else table.keys())}

    def pick(*names: str) -> Optional[np.ndarray]:
        return next((cols[n] for n in names if n in cols), None)

    v, p, e = pick("v"), pick("p_pa", "P", "p"), pick("p_err_pa", "P_err", "p_err")
    if v is None or p is None:
        raise GranlogError(f"not an EOS table: no columns v and P (have: {', '.join(cols)})")
    keep = np.isfinite(v) & np.isfinite(p)
    order = np.argsort(v[keep], kind="stable")
    v, p = v[keep][order], p[keep][order]
    if e is not None:
        e = e[keep][order]
        # As the CLI: errors are used only when every one is finite and positive.
        e = e if np.all(np.isfinite(e) & (e > 0)) else None
    return list(v), list(p), (list(e) if e is not None else None)


def eos(paths: Union[PathLike, Sequence[PathLike]], skip: Optional[float] = None) -> List[Dict[str, Any]]:
    """``analyze eos``: small-cell logs pooled by mean density, one dict per EOS point (the rows of eos.csv)."""
    return _json.loads(_granlog.eos(_paths(paths), skip))


def sizes(paths: Union[PathLike, Sequence[PathLike]], skip: Optional[float] = None) -> List[Dict[str, Any]]:
    """``analyze sizes --json``: P against cell size at fixed mean density."""
    return _json.loads(_granlog.sizes(_paths(paths), skip))


def maxwell(table: Any, bootstrap: int = 200, method: str = "gp", suggest: int = 0) -> Dict[str, Any]:
    """``analyze maxwell --json``: the equal-areas construction on an EOS (CSV path, DataFrame or dict)."""
    v, p, e = _eos_points(table)
    return _json.loads(_granlog.maxwell(v, p, e, bootstrap, method, suggest))


def coexistence(paths: Union[PathLike, Sequence[PathLike]], **options: Any) -> Dict[str, Any]:
    """``analyze coexistence --json`` of long-cell logs.

    Options (the CLI's, in SI or d as there): skip, margin_d, thermal_tolerance,
    wall_margin_d, all_spans, min_interface_fraction, min_contrast.
    """
    return _json.loads(_granlog.coexistence_runs(_paths(paths), **options))


def lever(paths: Union[PathLike, Sequence[PathLike]], **options: Any) -> Dict[str, Any]:
    """``analyze lever --json``; options as :func:`coexistence`."""
    return _json.loads(_granlog.lever(_paths(paths), **options))


def correlate(path: PathLike, max_lag_s: Optional[float] = None, surrogates: int = 999, **options: Any) -> Dict[str, Any]:
    """``analyze correlate --json`` of one long-cell log; options skip, margin_d, thermal_tolerance, wall_margin_d."""
    return _json.loads(_granlog.correlate(os.fspath(path), max_lag_s, surrogates, **options))


def work(path: PathLike, eos_table: Any, bins: int = 15, bootstrap: int = 200, **options: Any) -> Dict[str, Any]:
    """``analyze work --json`` of one long-cell log against an EOS (CSV path, DataFrame or dict);
    ``bootstrap`` posterior EOS curves give the prediction's EOS error (0: not computed)."""
    v, p, e = _eos_points(eos_table)
    return _json.loads(_granlog.work(os.fspath(path), v, p, e, bins, bootstrap, **options))


def compare(eos_table: Any, paths: Union[PathLike, Sequence[PathLike]], bootstrap: int = 200, **options: Any) -> Dict[str, Any]:
    """``analyze compare --json``: P_EA of the EOS against P* of the long-cell logs."""
    v, p, e = _eos_points(eos_table)
    return _json.loads(_granlog.compare(v, p, e, _paths(paths), bootstrap, **options))


def phases(path: PathLike, eos_table: Any = None, periods: int = 5, **options: Any) -> pd.DataFrame:
    """``analyze phases``: the per-phase series (the rows of phases.csv) as a DataFrame."""
    e = _eos_points(eos_table) if eos_table is not None else None
    t = _json.loads(_granlog.phases(os.fspath(path), e, periods, **options))
    return pd.DataFrame([[np.nan if x is None else x for x in r] for r in t["rows"]], columns=t["columns"])
