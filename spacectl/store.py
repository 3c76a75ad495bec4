"""The run store: one directory per run, ``<root>/<scenario>/<controller>/``, written atomically.

A run directory holds exactly four files:

``metrics.json``
    ``scenario, controller, status, diverged_at, rms_error, rms_input, peak_error, final_error,
    momentum_drift, samples, period, substeps``; the per-DOF indicators are ``{dof: value}`` and all five
    indicators are null for a diverged run.
``timeseries.parquet``
    One row per sampling instant. Columns ``t``, then ``q_d.<c>``, ``q.<c>`` for every configuration
    coordinate ``c``, then ``dq_d.<d>``, ``dq.<d>``, ``F.<d>``, ``e.<d>`` for every DOF ``d``. The
    configuration coordinates are the DOF names, except that a spatial base's rotation DOFs
    ``<p>rx, <p>ry, <p>rz`` become its unit quaternion ``<p>qx, <p>qy, <p>qz, <p>qw`` (scalar last), e.g.
    ``q.base_qw``. The schema metadata key ``spacectl`` holds JSON with the DOF and coordinate names, the
    unit of every column, the period, substeps, status and diverged_at; every field also carries its
    ``unit`` in its own metadata. Units: s, m, rad, m/s, rad/s, N, N m, 1 (quaternion components).
``scenario.yaml``
    The resolved scenario document the run was made from (every ``extends:`` applied, the robot inline):
    ``spacectl run RUN_DIR/scenario.yaml`` redoes the run from this file alone, anywhere.
``provenance.json``
    See :mod:`spacectl.provenance`.

A run written with ``timeseries_every=None`` (a sweep's ``store: metrics``) has no ``timeseries.parquet``:
it is a complete run of the three other files. With ``timeseries_every=k`` the time series keeps every
k-th sampling instant (the metrics are always those of the full run); its metadata says ``every: k``.

Atomicity: everything is written and fsynced into ``.tmp-*`` beside the target, then renamed into place,
so a reader sees either no run or a complete one. With ``force`` the new run and the old one are swapped
in one step (Linux renameat2 RENAME_EXCHANGE); where that call is missing the old run is renamed aside
first, leaving a moment with no run. Readers ignore names starting with ``.`` and directories lacking any
of the four files (what a crash can leave behind is only ``.tmp-*``).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import re
import secrets
import shutil
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .metrics import metrics
from .robot_file import MAX_NAME_LENGTH, NAME_PATTERN
from .scenario_loader import dump_yaml
from .yamlio import load_yaml

if TYPE_CHECKING:
    import pandas as pd

    from .simulate import RunResult

__all__ = [
    "METRICS_FILE",
    "PROVENANCE_FILE",
    "REQUIRED_FILES",
    "RUN_FILES",
    "SCENARIO_FILE",
    "TIMESERIES_FILE",
    "NotARunError",
    "RunExists",
    "StoredRun",
    "configuration_names",
    "dof_units",
    "find_runs",
    "is_run_dir",
    "iter_runs",
    "read_metrics",
    "read_run",
    "read_timeseries",
    "run_dir",
    "write_run",
]

METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.parquet"
SCENARIO_FILE = "scenario.yaml"
PROVENANCE_FILE = "provenance.json"
RUN_FILES = (METRICS_FILE, TIMESERIES_FILE, SCENARIO_FILE, PROVENANCE_FILE)
REQUIRED_FILES = (METRICS_FILE, SCENARIO_FILE, PROVENANCE_FILE)  # a metrics-only run has no time series
TMP_PREFIX = ".tmp-"
METADATA_KEY = b"spacectl"
FORMAT_VERSION = 1

_NAME = re.compile(NAME_PATTERN)
_LINEAR = ("base_x", "base_y", "base_z")  # every other DOF is a rotation (base attitude, revolute joints)
_ROTATION = ("rx", "ry", "rz")
_QUATERNION = ("qx", "qy", "qz", "qw")


class RunExists(FileExistsError):  # noqa: N818  (the name callers know)
    """The run directory is already there and ``force`` was not given."""

    def __init__(self, path: Path) -> None:
        self.path = path
        super().__init__(errno.EEXIST, "run already exists (force=True replaces it)", str(path))

    def __str__(self) -> str:
        return f"{self.path}: run already exists (force=True replaces it)"


class NotARunError(ValueError):
    """A path is not a complete run directory."""


# -- layout ---------------------------------------------------------------------------------------------


def run_dir(root: str | os.PathLike[str], scenario_name: str, controller_name: str) -> Path:
    """Where a run lives in a store; both names must be plain file names (letters, digits, ``_.-``)."""
    for what, name in (("scenario", scenario_name), ("controller", controller_name)):
        if not _NAME.match(name) or len(name) > MAX_NAME_LENGTH:
            raise ValueError(f"invalid {what} name for a run directory: {name!r}")
    return Path(root) / scenario_name / controller_name


def configuration_names(dof_names: Sequence[str], nq: int) -> list[str]:
    """Names of the configuration coordinates: the DOF names, with a spatial base's ``<p>rx, <p>ry, <p>rz``
    replaced by its quaternion ``<p>qx, <p>qy, <p>qz, <p>qw`` when q has one entry more than the DOFs."""
    names = list(dof_names)
    if nq == len(names):
        return names
    for i in range(len(names) - 2):
        prefix = names[i][:-2]
        if nq == len(names) + 1 and names[i : i + 3] == [prefix + r for r in _ROTATION]:
            return [*names[:i], *(prefix + c for c in _QUATERNION), *names[i + 3 :]]
    raise ValueError(f"cannot name {nq} configuration coordinates for the DOFs {', '.join(names)}")


def dof_units(name: str) -> tuple[str, str, str]:
    """(position, velocity, force) units of a DOF."""
    return ("m", "m/s", "N") if name in _LINEAR else ("rad", "rad/s", "N m")


def _coordinate_unit(name: str) -> str:
    if name.rsplit("_", 1)[-1] in _QUATERNION and name not in _LINEAR:
        return "1"
    return dof_units(name)[0]


# -- writing --------------------------------------------------------------------------------------------


def _metrics_document(scenario_name: str, controller_name: str, run: RunResult) -> dict[str, Any]:
    m = metrics(run).to_dict()
    m.update(scenario=scenario_name, controller=controller_name)
    keys = ("scenario", "controller", "status", "diverged_at", "rms_error", "rms_input", "peak_error")
    keys += ("final_error", "momentum_drift", "samples")
    return {**{k: m[k] for k in keys}, "period": float(run.period), "substeps": int(run.substeps)}


def _timeseries_table(scenario_name: str, controller_name: str, run: RunResult, every: int = 1):
    import pyarrow as pa

    dofs = list(run.dof_names)
    coords = configuration_names(dofs, run.q.shape[1])
    columns: dict[str, np.ndarray] = {"t": run.t[::every]}
    units: dict[str, str] = {"t": "s"}
    for prefix, values in (("q_d", run.q_d), ("q", run.q)):
        for j, c in enumerate(coords):
            columns[f"{prefix}.{c}"], units[f"{prefix}.{c}"] = values[::every, j], _coordinate_unit(c)
    per_dof = (("dq_d", run.dq_d, 1), ("dq", run.dq, 1), ("F", run.F, 2), ("e", run.e, 0))
    for prefix, values, unit in per_dof:
        for j, d in enumerate(dofs):
            columns[f"{prefix}.{d}"], units[f"{prefix}.{d}"] = values[::every, j], dof_units(d)[unit]
    fields = [pa.field(name, pa.float64(), nullable=False, metadata={"unit": units[name]}) for name in columns]
    meta = {
        "format": FORMAT_VERSION,
        "scenario": scenario_name,
        "controller": controller_name,
        "dof_names": dofs,
        "configuration_names": coords,
        "units": units,
        "period": float(run.period),
        "substeps": int(run.substeps),
        "status": run.status,
        "diverged_at": run.diverged_at,
        **({"every": every} if every != 1 else {}),
    }
    schema = pa.schema(fields, metadata={METADATA_KEY: json.dumps(meta).encode()})
    arrays = [_float64_array(pa, v) for v in columns.values()]
    return pa.Table.from_arrays(arrays, schema=schema)


def _float64_array(pa, values: np.ndarray):
    """A pyarrow float64 array over the numpy buffer (pa.array would import pandas to inspect its input)."""
    data = np.ascontiguousarray(values, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), len(data), [None, pa.py_buffer(data)])


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_text(path: Path, text: str) -> None:
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def _write_json(path: Path, doc: Any) -> None:
    _write_text(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


def _write_parquet(path: Path, table) -> None:
    import pyarrow.parquet as pq

    pq.write_table(table, path, compression="zstd", use_dictionary=False)  # dictionaries do not help floats
    _fsync(path)


def _write_files(
    tmp: Path, scenario_name: str, controller_name: str, run: RunResult, doc: dict, prov: dict, every: int | None
) -> None:
    _write_json(tmp / METRICS_FILE, _metrics_document(scenario_name, controller_name, run))
    if every is not None:
        _write_parquet(tmp / TIMESERIES_FILE, _timeseries_table(scenario_name, controller_name, run, every))
    header = f"# Resolved scenario {scenario_name!r} (self-contained), as run by spacectl.\n"
    _write_text(tmp / SCENARIO_FILE, header + dump_yaml(doc))
    _write_json(tmp / PROVENANCE_FILE, prov)
    _fsync(tmp)


def _new_dir(parent: Path, prefix: str) -> Path:
    """A new uniquely named directory with the usual 0o777-minus-umask permissions (mkdtemp gives 0o700),
    without touching the process umask."""
    for _ in range(100):
        path = parent / f"{prefix}{secrets.token_hex(6)}"
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise FileExistsError(f"cannot create a temporary directory in {parent}")


def write_run(
    root: str | os.PathLike[str],
    scenario_name: str,
    controller_name: str,
    run: RunResult,
    resolved_doc: dict,
    provenance: dict,
    force: bool = False,
    timeseries_every: int | None = 1,
) -> Path:
    """Store a run as ``root/<scenario>/<controller>/`` and return that directory; the time series keeps
    every ``timeseries_every``-th sample (None: no time series, a metrics-only run).

    Raises :class:`RunExists` if the directory exists, unless ``force``: then the old run is renamed
    aside, the new one renamed in and the old one deleted. Never leaves a partial run directory.
    """
    target = run_dir(root, scenario_name, controller_name)
    if not force and os.path.lexists(target):
        raise RunExists(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_dir(target.parent, f"{TMP_PREFIX}{controller_name}-")
    try:
        _write_files(tmp, scenario_name, controller_name, run, resolved_doc, provenance, timeseries_every)
        _move_into_place(tmp, target, force)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _fsync(target.parent)
    return target


_TAKEN = (errno.EEXIST, errno.ENOTEMPTY, errno.ENOTDIR)  # rename(2) onto an existing non-empty dir or a file


def _move_into_place(tmp: Path, target: Path, force: bool) -> None:
    """Rename ``tmp`` to ``target``; with ``force`` an existing ``target`` is renamed aside first, then deleted."""
    if not os.path.lexists(target):
        try:
            os.rename(tmp, target)
            return
        except OSError as exc:
            if exc.errno not in _TAKEN:
                raise
            if not force:
                raise RunExists(target) from None
    if not force:
        raise RunExists(target)
    if _exchange(tmp, target):  # one atomic step: readers see the old run or the new one, never neither
        shutil.rmtree(tmp, ignore_errors=True)
        return
    aside = _new_dir(target.parent, f"{TMP_PREFIX}old-{target.name}-")
    os.rename(target, aside / target.name)
    try:
        os.rename(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):  # put the old run back; if that fails it stays in .tmp-old-*
            os.rename(aside / target.name, target)
            aside.rmdir()
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically with Linux's renameat2(RENAME_EXCHANGE); False where it is not available."""
    if sys.platform != "linux":
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    ok = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0
    return ok


# -- reading --------------------------------------------------------------------------------------------


def is_run_dir(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a complete run directory (not hidden, all four files present, or the three of a
    metrics-only run)."""
    path = Path(path)
    return not path.name.startswith(".") and path.is_dir() and all((path / f).is_file() for f in REQUIRED_FILES)


def _require_run(path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    if not is_run_dir(path):
        missing = [f for f in REQUIRED_FILES if not (path / f).is_file()] if path.is_dir() else []
        why = f"missing {', '.join(missing)}" if missing else "no such directory" if not path.exists() else "hidden"
        raise NotARunError(f"{path}: not a run directory ({why})")
    return path


@dataclass(frozen=True)
class StoredRun:
    """A complete run directory: its metrics and provenance (the time series is read on demand)."""

    path: Path
    metrics: dict[str, Any] = field(repr=False)
    provenance: dict[str, Any] = field(repr=False)

    @property
    def scenario(self) -> str:
        return self.metrics["scenario"]

    @property
    def controller(self) -> str:
        return self.metrics["controller"]

    @property
    def status(self) -> str:
        return self.metrics["status"]

    def timeseries(self) -> pd.DataFrame:
        return read_timeseries(self.path)

    def scenario_document(self) -> dict:
        return load_yaml(self.path / SCENARIO_FILE).data


def read_metrics(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``metrics.json`` of a run directory."""
    return json.loads((_require_run(path) / METRICS_FILE).read_text(encoding="utf-8"))


def read_timeseries(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The time series of a run directory; ``df.attrs["spacectl"]`` holds the schema metadata (names, units)."""
    import pyarrow.parquet as pq

    path = _require_run(path)
    if not (path / TIMESERIES_FILE).is_file():
        raise NotARunError(f"{path}: a metrics-only run (stored without {TIMESERIES_FILE})")
    table = pq.read_table(path / TIMESERIES_FILE)
    frame = table.to_pandas()
    frame.attrs["spacectl"] = json.loads((table.schema.metadata or {}).get(METADATA_KEY, b"{}"))
    return frame


def read_run(path: str | os.PathLike[str]) -> StoredRun:
    """A complete run directory; raises :class:`NotARunError` for anything else."""
    path = _require_run(path)
    prov = json.loads((path / PROVENANCE_FILE).read_text(encoding="utf-8"))
    return StoredRun(path, read_metrics(path), prov)


def _visible_dirs(path: Path) -> list[Path]:
    try:
        return sorted(p for p in path.iterdir() if not p.name.startswith(".") and p.is_dir())
    except FileNotFoundError:
        return []


def _try_read(path: Path) -> StoredRun | None:
    try:
        return read_run(path) if is_run_dir(path) else None
    except (FileNotFoundError, NotARunError):  # replaced (force) or removed while we looked
        return None


def iter_runs(root: str | os.PathLike[str]) -> Iterator[StoredRun]:
    """Every complete run of a store, ``root/<scenario>/<controller>/``, sorted by scenario, controller."""
    root = Path(root)
    if not root.is_dir():
        raise NotADirectoryError(f"{root}: not a directory")
    for scenario in _visible_dirs(root):
        for controller in _visible_dirs(scenario):
            run = _try_read(controller)
            if run is not None:
                yield run


def find_runs(path: str | os.PathLike[str]) -> list[StoredRun]:
    """The runs at ``path``: a run directory, a scenario directory of a store, or a store root."""
    path = Path(path)
    if is_run_dir(path):
        return [read_run(path)]
    if not path.is_dir():
        raise NotARunError(f"{path}: no such run or store")
    runs = [r for child in _visible_dirs(path) if (r := _try_read(child)) is not None]
    return runs or list(iter_runs(path))
