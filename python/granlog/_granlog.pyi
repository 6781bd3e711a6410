"""Type stubs of the compiled module granlog._granlog (python/src/lib.rs, analyzers.rs).

Arrays come as little-endian float64 (or uint64) bytes; granlog/__init__.py
turns them into numpy arrays. The analyzers return the JSON text that
`granlog analyze ... --json` prints.
"""

from os import PathLike
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

_Path = Union[str, PathLike[str]]

__version__: str

class GranlogError(Exception):
    """A log or table granlog cannot read, or an analysis without an answer."""

class Snapshots(Iterator[Dict[str, Any]]):
    """The /particles snapshots of a log, one at a time."""
    def __init__(self, path: _Path) -> None: ...
    def __iter__(self) -> "Snapshots": ...
    def __next__(self) -> Dict[str, Any]: ...

def info_json(path: _Path) -> str: ...
def meta_json(path: _Path) -> str: ...
def config_toml(path: _Path) -> str: ...
def config_json(path: _Path) -> str: ...
def scalar_table(path: _Path, topic: str) -> List[Tuple[str, str, str, Any]]: ...
def profiles(path: _Path, topic: str, bins: str = "fine") -> Dict[str, Any]: ...
def nearest_snapshot(path: _Path, t_s: Optional[float] = None) -> Optional[Dict[str, Any]]: ...
def plates_at(path: _Path, t_s: float) -> Optional[Tuple[float, float]]: ...

_Eos = Tuple[List[float], List[float], Optional[List[float]]]

def eos(paths: Sequence[_Path], skip: Optional[float] = None) -> str: ...
def sizes(paths: Sequence[_Path], skip: Optional[float] = None) -> str: ...
def read_eos_table(path: _Path) -> _Eos: ...
def maxwell(
    v: Sequence[float], p: Sequence[float], p_err: Optional[Sequence[float]] = None, bootstrap: int = 200, method_name: str = "gp", suggest: int = 0
) -> str: ...
def coexistence_runs(
    paths: Sequence[_Path],
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
    min_interface_fraction: float = 0.7,
    min_contrast: float = 2.5,
) -> str: ...
def lever(
    paths: Sequence[_Path],
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
    min_interface_fraction: float = 0.7,
    min_contrast: float = 2.5,
) -> str: ...
def correlate(
    path: _Path,
    max_lag_s: Optional[float] = None,
    surrogates: int = 999,
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
) -> str: ...
def work(
    path: _Path,
    v: Sequence[float],
    p: Sequence[float],
    p_err: Optional[Sequence[float]] = None,
    bins: int = 15,
    bootstrap: int = 200,
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
) -> str: ...
def compare(
    v: Sequence[float],
    p: Sequence[float],
    p_err: Optional[Sequence[float]],
    paths: Sequence[_Path],
    bootstrap: int = 200,
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
    min_interface_fraction: float = 0.7,
    min_contrast: float = 2.5,
) -> str: ...
def phases(
    path: _Path,
    eos: Optional[_Eos] = None,
    periods: int = 5,
    skip: Optional[float] = None,
    margin_d: Optional[float] = None,
    thermal_tolerance: float = 5e-4,
    wall_margin_d: float = 5.0,
    all_spans: bool = False,
) -> str: ...
