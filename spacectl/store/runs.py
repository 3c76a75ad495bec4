"""The run store: one directory per run, ``<root>/<scenario>/<controller>/``, written atomically.

A run directory holds exactly four files:

``metrics.json``
    ``scenario, controller, status, diverged_at, rms_error, rms_input, peak_error, final_error,
    momentum_drift, samples, period, substeps``, then ``rms_error_settled, peak_input, input_energy,
    input_tv`` (``input_tv_cmd`` when the run records ``F_cmd``), ``input_hf_power, saturated_time`` and the
    settings they were computed with, ``chattering_hz, settled_after`` (:mod:`spacectl.sim.metrics`); the
    per-DOF indicators are ``{dof: value}`` and every indicator is null for a diverged run. A run stored
    before the later indicators has none of them: readers take it as it is.
``timeseries.parquet``
    One row per sampling instant. Columns ``t``, then ``q_d.<c>``, ``q.<c>`` for every configuration
    coordinate ``c``, then ``dq_d.<d>``, ``dq.<d>``, ``F.<d>``, ``e.<d>`` for every DOF ``d``. The
    configuration coordinates are the DOF names, except that a spatial base's rotation DOFs
    ``<p>rx, <p>ry, <p>rz`` become its unit quaternion ``<p>qx, <p>qy, <p>qz, <p>qw`` (scalar last), e.g.
    ``q.base_qw``. The schema metadata key ``spacectl`` holds JSON with the DOF and coordinate names, the
    unit of every column, the period, substeps, status, diverged_at, the write's ``run_id`` and the final
    ``momentum_residual`` (6 numbers, null where not finite); every field also carries its ``unit`` in its
    own metadata. Units: s, m, rad, m/s, rad/s, N, N m, 1 (quaternion components). A law that declares
    signals (:mod:`spacectl.control.signals`) adds ``sig.<name>.<d>`` per DOF (``sig.<name>``, a scalar) after
    ``e.<d>``, in the units it declares, and the metadata lists them (``signals``: name and unit); a law of
    no signals adds neither.
``scenario.yaml``
    The resolved scenario document the run was made from (every ``extends:`` applied, the robot inline):
    ``spacectl run RUN_DIR/scenario.yaml`` redoes the run from this file alone, anywhere.
``provenance.json``
    See :mod:`spacectl.store.provenance`; and the write's ``run_id``.

A run written with ``timeseries_every=None`` (a sweep's ``store: metrics``) has no ``timeseries.parquet``:
it is a complete run of the three other files. With ``timeseries_every=k`` the time series keeps every
k-th sampling instant (the metrics are always those of the full run); its metadata says ``every: k``.

Atomicity: everything is written and fsynced into ``.tmp-<host>-<pid>-*`` beside the target, then renamed
into place, so a reader sees either no run or a complete one. With ``force`` the new run and the old one
are swapped in one step (Linux renameat2 RENAME_EXCHANGE); where that call is missing the old run is
renamed aside first, leaving a moment with no run. What a crash can leave behind is only ``.tmp-*``: the
first write of a process to a store removes those of dead writers (:func:`remove_stale_tmp`).

Integrity: a run's identity is its place, ``<scenario>/<controller>``. Readers ignore names starting with
``.``; any other directory holding a run file is a run, sound or broken (:class:`BrokenRun`): a required
file missing, JSON that is not strict JSON (NaN and Infinity refused), metrics.json disagreeing with the
run's place, a status disagreeing with the numbers, or an indicator that is negative or not finite; the
time series, when read, also when it is not Parquet, names another place or another write, has other than
``samples`` rows, or holds a value that is not finite (only a diverged run's last input may be).
:func:`scan_runs` returns both; :func:`find_runs` raises :class:`CorruptRunError` unless ``skip_broken``.

Readers see one write: every write stamps ``provenance.json`` and the time series' metadata with a random
``run_id`` (:data:`RUN_ID`; metrics.json and scenario.yaml stay the same bytes for the same run). A reader
opens the run directory once and reads each file through that handle (``openat``), so that a swap by
``force`` cannot mix two writes' files; a file the swapped-out directory has lost by then, or a later read
(:meth:`StoredRun.timeseries`) that finds another write's provenance, is read once more, then
:class:`RunChangedError`: the files of two writes are never paired. :func:`load_run` gives a stored run as
data, a :class:`LoadedRun` (a :class:`~spacectl.sim.result.RunResult`).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import math
import os
import re
import secrets
import shutil
import stat
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from ..files.errors import SpacectlFileError, one_line
from ..files.fileio import HOST as _HOST
from ..files.fileio import TMP_PREFIX, folder_problem, tmp_prefix
from ..files.fileio import fsync as _fsync
from ..files.names import is_plain_name
from ..files.yamlio import MAX_FILE_BYTES, dump_yaml, parse_yaml_bytes
from ..model.coordinates import configuration_names, dof_units
from ..sim.metrics import INDICATORS as PER_DOF_INDICATORS
from ..sim.metrics import Metrics, indicator_settings, metrics
from ..sim.result import SERIES, SIGNAL_PREFIX, RunResult, SignalSeries, Status, series_columns

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "CHANGED",
    "METRICS_FILE",
    "PROVENANCE_FILE",
    "REQUIRED_FILES",
    "RUN_FILES",
    "RUN_ID",
    "SCENARIO_FILE",
    "TIMESERIES_FILE",
    "BrokenRun",
    "CorruptRunError",
    "LoadedRun",
    "MetricsOnlyError",
    "NotARunError",
    "RunChangedError",
    "RunExists",
    "RunFiles",
    "StoreScan",
    "StoredRun",
    "check_timeseries",
    "configuration_names",
    "dof_units",
    "find_runs",
    "has_run_files",
    "import_writer",
    "is_run_dir",
    "is_stale_tmp",
    "iter_runs",
    "load_run",
    "load_strict_json",
    "metrics_document",
    "metrics_problem",
    "read_metrics",
    "read_run",
    "read_timeseries",
    "remove_stale_tmp",
    "run_dir",
    "run_dirs",
    "run_files",
    "run_place",
    "scan_runs",
    "store_root_problem",
    "tmp_prefix",
    "write_run",
    "write_run_files",
]

METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.parquet"
SCENARIO_FILE = "scenario.yaml"
PROVENANCE_FILE = "provenance.json"
RUN_FILES = (METRICS_FILE, TIMESERIES_FILE, SCENARIO_FILE, PROVENANCE_FILE)
REQUIRED_FILES = (METRICS_FILE, SCENARIO_FILE, PROVENANCE_FILE)  # a metrics-only run has no time series
METADATA_KEY = b"spacectl"
FORMAT_VERSION = 1
RUN_ID = "run_id"  # the key of a write's stamp in provenance.json and in the time series' metadata


class RunExists(FileExistsError):  # noqa: N818  (the name callers know)
    """The run directory is already there and ``force`` was not given."""

    def __init__(self, path: Path) -> None:
        self.path = path
        super().__init__(errno.EEXIST, "run already exists (force=True replaces it)", str(path))

    def __str__(self) -> str:
        return f"{self.path}: run already exists (force=True replaces it)"


class NotARunError(ValueError):
    """A path is not a complete run directory."""


class MetricsOnlyError(NotARunError):
    """A run stored without its time series (a sweep's ``store: metrics``) asked for its time series."""


# -- layout ---------------------------------------------------------------------------------------------


def store_root_problem(root: str | os.PathLike[str]) -> str | None:
    """Why runs could not be written under ``root`` (checked before anything is simulated), or None
    (:func:`spacectl.files.fileio.folder_problem`: a directory, or creatable in the nearest existing one,
    writable; a symbolic link that loops or points nowhere, or a name too long, said as such)."""
    return folder_problem(root)


def run_dir(root: str | os.PathLike[str], scenario_name: str, controller_name: str) -> Path:
    """Where a run lives in a store; both names must be plain file names (letters, digits, ``_.-``)."""
    for what, name in (("scenario", scenario_name), ("controller", controller_name)):
        if not is_plain_name(name):
            raise ValueError(f"invalid {what} name for a run directory: {name!r}")
    return Path(root) / scenario_name / controller_name


# -- writing --------------------------------------------------------------------------------------------


def _metrics_document(scenario_name: str, controller_name: str, run: RunResult, found: Metrics) -> dict[str, Any]:
    m = found.to_dict()
    m.update(scenario=scenario_name, controller=controller_name)
    keys = ("scenario", "controller", "status", "diverged_at", "rms_error", "rms_input", "peak_error")
    keys += ("final_error", "momentum_drift", "samples")
    out = {**{k: m[k] for k in keys}, "period": float(run.period), "substeps": int(run.substeps)}
    # the indicators of a sliding-mode study (spacectl.sim.metrics), with the settings they were computed with
    out.update({i.name: m[i.name] for i in PER_DOF_INDICATORS[4:] if not (i.optional and m[i.name] is None)})
    out.update(chattering_hz=m["chattering_hz"], settled_after=m["settled_after"])
    if run.prismatic:  # the DOFs that are lengths (their indicators in m and N); absent: every joint turns
        out["prismatic"] = list(run.prismatic)
    return out


def metrics_document(scenario_name: str, controller_name: str, run: RunResult, found: Metrics) -> dict[str, Any]:
    """The ``metrics.json`` document of a run, as :func:`read_metrics` reads it back once stored (what a
    sweep's dataset takes of a run not kept in a folder)."""
    return json.loads(json.dumps(_metrics_document(scenario_name, controller_name, run, found), allow_nan=False))


def _timeseries_table(scenario_name: str, controller_name: str, run: RunResult, run_id: str, every: int = 1):
    import pyarrow as pa

    columns = series_columns(run, every)
    units = {name: unit for name, (_values, unit) in columns.items()}
    fields = [pa.field(name, pa.float64(), nullable=False, metadata={"unit": units[name]}) for name in columns]
    residual = np.asarray(run.momentum_residual, dtype=float).ravel()
    meta = {
        "format": FORMAT_VERSION,
        "scenario": scenario_name,
        "controller": controller_name,
        "run_id": run_id,
        "dof_names": list(run.dof_names),
        "configuration_names": run.configuration_names,
        "units": units,
        "period": float(run.period),
        "substeps": int(run.substeps),
        "status": run.status,
        "diverged_at": run.diverged_at,
        "momentum_residual": [float(x) if math.isfinite(x) else None for x in residual],
        **({"every": every} if every != 1 else {}),
        **({"signals": [{"name": sig.name, "unit": sig.unit} for sig in run.signals]} if run.signals else {}),
    }
    schema = pa.schema(fields, metadata={METADATA_KEY: json.dumps(meta, allow_nan=False).encode()})
    arrays = [_float64_array(pa, values) for values, _unit in columns.values()]
    return pa.Table.from_arrays(arrays, schema=schema)


def import_writer() -> None:
    """Import what writing a time series needs (pyarrow's Parquet writer), ahead of the first write."""
    import pyarrow.parquet  # noqa: F401


def _float64_array(pa, values: np.ndarray):
    """A pyarrow float64 array over the numpy buffer (pa.array would import pandas to inspect its input)."""
    data = np.ascontiguousarray(values, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), len(data), [None, pa.py_buffer(data)])


def _json_bytes(doc: Any) -> bytes:
    return (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode("utf-8")


_PARQUET = {"compression": "zstd", "use_dictionary": False, "use_byte_stream_split": True}
"""How a time series is written. Dictionaries do not help floats; split into byte planes they compress by a
quarter more and write and read faster (Case C's CTC, 40001 x 55: 13.3 -> 10.0 MB, write + fsync 49 -> 38 ms,
read 15 -> 9 ms)."""


def _parquet_bytes(table: Any) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **_PARQUET)
    return sink.getvalue().to_pybytes()


def _write_parquet(path: Path, series: Any) -> None:
    """The time series into a new file, fsynced: a table written as it is encoded (no copy in memory), or the
    Parquet bytes a worker elsewhere made of it."""
    if isinstance(series, bytes):
        _write_synced(path, series)
        return
    import pyarrow.parquet as pq

    pq.write_table(series, path, **_PARQUET)
    _fsync(path)


@dataclass(frozen=True)
class RunFiles:
    """A run directory's files, made where the run ran (:func:`run_files`) and written where the store is
    (:func:`write_run_files`): ``files`` the small ones as bytes (metrics, resolved scenario, provenance),
    ``series`` the time series (None: a metrics-only run), a pyarrow Table in the process that made it and
    its Parquet bytes once pickled, so that a Dask worker on another machine sends back exactly the file."""

    scenario: str
    controller: str
    files: dict[str, bytes]
    series: Any = None

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        series = self.series if self.series is None or isinstance(self.series, bytes) else _parquet_bytes(self.series)
        return (RunFiles, (self.scenario, self.controller, self.files, series))

    @property
    def metrics(self) -> dict[str, Any]:
        """``metrics.json``, as it will be stored."""
        return json.loads(self.files[METRICS_FILE])


def run_files(
    scenario_name: str,
    controller_name: str,
    run: RunResult,
    resolved_doc: dict,
    provenance: dict,
    timeseries_every: int | None = 1,
    document_yaml: str | None = None,
    found: Metrics | None = None,
) -> RunFiles:
    """What :func:`write_run` stores for a run (see it for the arguments), made in memory and stamped with
    one new ``run_id``; nothing is written."""
    run_dir(".", scenario_name, controller_name)  # both names checked before anything is made
    doc_yaml = dump_yaml(resolved_doc) if document_yaml is None else document_yaml
    found = metrics(run, indicator_settings(resolved_doc)) if found is None else found
    # indicators that overflow make the run diverged, with the time (metrics.with_overflow)
    run = replace(run, status=found.status, diverged_at=found.diverged_at)
    run_id = secrets.token_hex(8)  # this write's stamp, in provenance.json and the time series (see Reading)
    header = f"# Resolved scenario {scenario_name!r} (self-contained), as run by spacectl.\n"
    files = {
        METRICS_FILE: _json_bytes(_metrics_document(scenario_name, controller_name, run, found)),
        SCENARIO_FILE: (header + doc_yaml).encode("utf-8"),
        PROVENANCE_FILE: _json_bytes({**provenance, RUN_ID: run_id}),
    }
    series = None
    if timeseries_every is not None:
        series = _timeseries_table(scenario_name, controller_name, run, run_id, timeseries_every)
    return RunFiles(scenario_name, controller_name, files, series)


def _write_synced(path: Path, data: bytes) -> None:
    with path.open("xb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _write_files(tmp: Path, made: RunFiles) -> None:
    if sorted(made.files) != sorted(REQUIRED_FILES):
        raise ValueError(f"not the files of a run: {', '.join(sorted(made.files))}")
    _write_synced(tmp / METRICS_FILE, made.files[METRICS_FILE])
    if made.series is not None:
        _write_parquet(tmp / TIMESERIES_FILE, made.series)
    for name in (SCENARIO_FILE, PROVENANCE_FILE):
        _write_synced(tmp / name, made.files[name])
    _fsync(tmp)


def _new_dir(parent: Path, prefix: str) -> Path:
    """A new uniquely named directory with the usual 0o777-minus-umask permissions (mkdtemp gives 0o700),
    without touching the process umask."""
    for _ in range(100):
        path = parent / f"{tmp_prefix()}{prefix}{secrets.token_hex(6)}"
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise FileExistsError(f"cannot create a temporary directory in {parent}")


# -- leftovers --------------------------------------------------------------------------------------------
#
# A writer's temporary names are ``.tmp-<host>-<pid>-...``. A killed writer leaves its ``.tmp-*`` behind;
# the first write of a process to a store removes those whose writer is gone: on this host, a pid that is
# not alive (a live writer here is never touched); from another host, or of an older unnamed form, only what
# was last modified before this process started (a writer elsewhere touches its directory as it writes).

_CLEANED: set[Path] = set()
_CLEAN_LOCK = threading.Lock()


def _process_start() -> float:
    """When this process started (s since the epoch): from /proc where there is one, else the import time."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(
            float(line.split()[1]) for line in Path("/proc/stat").read_text().splitlines() if line.startswith("btime")
        )
        return boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return _IMPORTED


_IMPORTED = time.time()
PROCESS_START = _process_start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def is_stale_tmp(path: Path, started: float = PROCESS_START) -> bool:
    """Whether ``path`` (a ``.tmp-*`` name) is a dead writer's leftover (see the comment above)."""
    match = re.fullmatch(rf"{re.escape(TMP_PREFIX)}([A-Za-z0-9_.]+)-(\d+)-.*", path.name, re.DOTALL)
    if match and match.group(1) == _HOST:
        return not _alive(int(match.group(2)))
    try:
        return path.lstat().st_mtime < started
    except FileNotFoundError:
        return False


def remove_stale_tmp(root: str | os.PathLike[str]) -> list[Path]:
    """Remove the dead writers' ``.tmp-*`` leftovers in a store (its root and its scenario directories),
    once per process and store; returns what was removed."""
    root = Path(os.path.abspath(root))
    with _CLEAN_LOCK:
        if root in _CLEANED:
            return []
        _CLEANED.add(root)
    removed = []
    for folder in [root, *_visible_dirs(root)]:
        try:
            leftovers = [p for p in folder.iterdir() if p.name.startswith(TMP_PREFIX) and is_stale_tmp(p)]
        except OSError:
            continue
        for path in leftovers:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
            removed.append(path)
    return removed


def write_run(
    root: str | os.PathLike[str],
    scenario_name: str,
    controller_name: str,
    run: RunResult,
    resolved_doc: dict,
    provenance: dict,
    force: bool = False,
    timeseries_every: int | None = 1,
    document_yaml: str | None = None,
    found: Metrics | None = None,
) -> Path:
    """Store a run as ``root/<scenario>/<controller>/`` and return that directory; the time series keeps
    every ``timeseries_every``-th sample (None: no time series, a metrics-only run). ``document_yaml``:
    ``resolved_doc`` as :func:`~spacectl.scenario.load.dump_yaml` writes it, when the caller has it already
    (:attr:`Scenario.document_yaml <spacectl.scenario.resolve.Scenario.document_yaml>`, one dump for all its runs).
    ``found``: the run's indicators as :func:`spacectl.sim.metrics.metrics` gives them, from the caller that ran it
    (:func:`spacectl.run.record.record_run`); worked out here only when not given.

    Raises :class:`RunExists` if the directory exists, unless ``force``: then the old run is renamed
    aside, the new one renamed in and the old one deleted. Never leaves a partial run directory.
    """
    if not force and os.path.lexists(run_dir(root, scenario_name, controller_name)):
        raise RunExists(run_dir(root, scenario_name, controller_name))
    made = run_files(
        scenario_name, controller_name, run, resolved_doc, provenance, timeseries_every, document_yaml, found
    )
    return write_run_files(root, made, force)


def write_run_files(root: str | os.PathLike[str], made: RunFiles, force: bool = False) -> Path:
    """Store the files of a run (:func:`run_files`) as ``root/<scenario>/<controller>/``, atomically, as
    :func:`write_run` does (:class:`RunExists` unless ``force``); returns the directory."""
    target = run_dir(root, made.scenario, made.controller)
    if not force and os.path.lexists(target):
        raise RunExists(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_tmp(root)
    tmp = _new_dir(target.parent, "")
    try:
        _write_files(tmp, made)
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
    aside = _new_dir(target.parent, "old-")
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


# -- reading ------------------------------------------------------------------------------------------
#
# A run's identity is its place in the store: ``<root>/<scenario>/<controller>/``. Every reader checks
# that metrics.json agrees with it and holds a sound run (strict JSON, no NaN or Infinity, status and numbers
# consistent, indicators finite and non-negative); a directory with any run file that fails this is a
# :class:`BrokenRun`, listed with the reason, never silently skipped and never shown as numbers.

INDICATORS = ("rms_error", "rms_input", "peak_error", "final_error", "momentum_drift")
PER_DOF = INDICATORS[:4]
_METRICS_KEYS = ("scenario", "controller", "status", "diverged_at", *INDICATORS, "samples")
LATER = tuple(i.name for i in PER_DOF_INDICATORS[4:])
"""Per-DOF indicators added after the first stores (spacectl.sim.metrics): absent from a run stored before
them, checked as the others where present."""
_STATUSES = (Status.OK, Status.DIVERGED)  # what a stored run can be


@dataclass(frozen=True)
class BrokenRun:
    """A directory with run files that do not make a sound run: which file, where in it, and why."""

    path: Path  # the run directory
    file: str | None  # the file at fault (None: the directory)
    reason: str
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        where = self.path / self.file if self.file else self.path
        position = f":{self.line}:{self.column}" if self.line is not None else ""
        return one_line(f"{where}{position}: {self.reason}")


class CorruptRunError(NotARunError):
    """Run directories whose files do not hold a sound run; ``broken`` lists them, ``str()`` one line each."""

    def __init__(self, broken: Sequence[BrokenRun]) -> None:
        self.broken = list(broken)
        super().__init__("\n".join(map(str, self.broken)))


@dataclass(frozen=True)
class StoreScan:
    """What a path holds: the sound runs and the broken ones."""

    runs: list[StoredRun]
    broken: list[BrokenRun]


def is_run_dir(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` has every file of a run (not hidden, all four files present, or the three of a
    metrics-only run); :func:`read_run` also checks what they hold."""
    path = Path(path)
    return not path.name.startswith(".") and path.is_dir() and all((path / f).is_file() for f in REQUIRED_FILES)


def has_run_files(path: Path) -> bool:
    """Whether a visible directory holds any of a run's files: a run, sound or broken."""
    return not path.name.startswith(".") and path.is_dir() and any(os.path.lexists(path / f) for f in RUN_FILES)


CHANGED = "changed while it was read (another write replaced the run, e.g. spacectl run --force): read it again"


class RunChangedError(CorruptRunError):
    """A run that another write replaced while it was read, twice (a reader retries once): nothing of it is
    returned, so that no reader pairs the files of two writes (``spacectl run --force`` meanwhile)."""

    def __init__(self, path: Path, file: str | None = None) -> None:
        super().__init__([BrokenRun(path, file, CHANGED)])


class _Changed(Exception):  # noqa: N818  (internal: what a read raises for its one retry)
    """What is read is not of the write expected: the directory was swapped, or a later read of a run found
    another write than the first read did."""

    def __init__(self, file: str | None) -> None:
        super().__init__(file)
        self.file = file


_O_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_O_NONBLOCK = getattr(os, "O_NONBLOCK", 0)  # a FIFO named like a run file must not block the reader
_O_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


class _OpenRun:
    """A run directory opened once: each of its files read through that one handle (``openat``), so that a
    read sees one write's files even while a writer swaps another directory in (the handle keeps the one it
    opened; a file of it the writer has deleted since is missing: then :meth:`missing` says changed)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd = os.open(path, os.O_RDONLY | _O_DIRECTORY | _O_CLOEXEC)

    def __enter__(self) -> _OpenRun:
        return self

    def __exit__(self, *_exc: object) -> None:
        os.close(self.fd)

    def kind(self, name: str) -> str:
        """``file``, ``missing`` or ``other`` (a directory, a FIFO, a dangling or looping symlink)."""
        try:
            mode = os.stat(name, dir_fd=self.fd).st_mode
        except FileNotFoundError:
            return "other" if self._lexists(name) else "missing"
        except OSError:
            return "other"
        return "file" if stat.S_ISREG(mode) else "other"

    def _lexists(self, name: str) -> bool:
        try:
            os.stat(name, dir_fd=self.fd, follow_symlinks=False)
        except OSError:
            return False
        return True

    def replaced(self) -> bool:
        """Whether the path no longer names the directory of this handle (swapped, removed)."""
        try:
            held, now = os.fstat(self.fd), os.stat(self.path)
        except OSError:
            return True
        return held.st_nlink == 0 or (held.st_dev, held.st_ino) != (now.st_dev, now.st_ino)

    def missing(self, name: str) -> Exception:
        """The error for a file that is not there: changed (retried) if a writer swapped the directory, else
        the run is incomplete."""
        if self.replaced():
            return _Changed(name)
        return CorruptRunError([BrokenRun(self.path, name, "missing (the run is incomplete)")])

    def require(self, name: str) -> None:
        if self.kind(name) != "file":
            raise self.missing(name)

    def read(self, name: str, limit: int | None = None) -> bytes:
        """The file's bytes, at most ``limit + 1`` of them."""
        try:
            fd = os.open(name, os.O_RDONLY | _O_NONBLOCK | _O_CLOEXEC, dir_fd=self.fd)
        except FileNotFoundError:
            raise self.missing(name) from None
        except OSError as exc:
            raise CorruptRunError([BrokenRun(self.path, name, f"cannot be read ({exc.strerror or exc})")]) from None
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise CorruptRunError([BrokenRun(self.path, name, "not a file")])
            try:
                return fh.read() if limit is None else fh.read(limit + 1)
            except OSError as exc:
                raise CorruptRunError([BrokenRun(self.path, name, f"cannot be read ({exc.strerror or exc})")]) from None


def _open(path: Path) -> _OpenRun:
    if path.name.startswith("."):
        raise NotARunError(f"{path}: not a run directory (hidden)")
    try:
        return _OpenRun(path)
    except (FileNotFoundError, NotADirectoryError):
        raise NotARunError(f"{path}: not a run directory (no such directory)") from None
    except OSError as exc:
        raise NotARunError(f"{path}: not a run directory ({exc.strerror or exc})") from None


_T = TypeVar("_T")


def _read_once(path: str | os.PathLike[str], read: Callable[[_OpenRun], _T]) -> _T:
    """``read(run)`` over the run directory opened once; if it finds the run replaced meanwhile, once more
    over the directory then in place; if that finds it replaced again, :class:`RunChangedError`."""
    path = Path(path)
    for attempt in (1, 2):
        try:
            opened = _open(path)
        except NotARunError:
            if attempt == 2 or path.name.startswith("."):
                raise
            continue  # a writer without renameat2 leaves a moment with no run (see Atomicity)
        with opened as run:
            try:
                return read(run)
            except _Changed as exc:
                if attempt == 2:
                    raise RunChangedError(path, exc.file) from None
    raise AssertionError("unreachable")


class _NonFiniteError(ValueError):
    pass


def _reject_constant(token: str) -> Any:
    raise _NonFiniteError(token)


_CONSTANT = re.compile(r"-?Infinity|NaN")
MAX_JSON_BYTES = 64 << 20


def _strict_json(run: _OpenRun, name: str) -> Any:
    raw = run.read(name, MAX_JSON_BYTES)
    if len(raw) > MAX_JSON_BYTES:  # bounded work for any input: spacectl writes a few kB per run
        reason = f"more than the {MAX_JSON_BYTES >> 20} MiB a run's JSON file may have"
        with contextlib.suppress(OSError):
            reason = f"{os.stat(name, dir_fd=run.fd).st_size} bytes, {reason}"
        raise CorruptRunError([BrokenRun(run.path, name, reason)])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CorruptRunError([BrokenRun(run.path, name, "not UTF-8 text")]) from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise CorruptRunError([BrokenRun(run.path, name, f"invalid JSON: {exc.msg}", exc.lineno, exc.colno)]) from None
    except _NonFiniteError as exc:
        match = next((m for m in _CONSTANT.finditer(text) if m.group() == str(exc)), None)
        pos = match.start() if match else 0
        line, column = text.count("\n", 0, pos) + 1, pos - text.rfind("\n", 0, pos)
        reason = f"invalid JSON: {exc} is not a JSON number (a stored value is not finite)"
        raise CorruptRunError([BrokenRun(run.path, name, reason, line, column)]) from None
    except RecursionError:
        raise CorruptRunError([BrokenRun(run.path, name, "invalid JSON: nested too deeply")]) from None


def load_strict_json(run: Path, name: str) -> Any:
    """A run file's JSON, strictly: NaN and Infinity (which :func:`json.loads` accepts) are refused too.
    Raises :class:`CorruptRunError` naming the file, line and column."""
    return _read_once(run, lambda opened: _strict_json(opened, name))


def _number(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _indicator_problem(name: str, values: object) -> str | None:
    if not isinstance(values, dict) or not values:
        return f"{name}: must be a non-empty object of numbers for an ok run"
    for key, value in values.items():
        if not _number(value):
            return f"{name}.{key}: must be a number (got {json.dumps(value)[:40]})"
        if not math.isfinite(value) or value < 0:
            return f"{name}.{key}: must be finite and non-negative (got {value!r})"
    return None


def metrics_problem(doc: object, scenario: str, controller: str) -> str | None:
    """Why a ``metrics.json`` document is not a sound run stored as ``<scenario>/<controller>``, or None.

    Its names must be the run's place in the store; an ok run has no divergence time and every indicator,
    each value finite and non-negative, the four per-DOF ones over the same DOFs; a diverged run has its
    time (finite, non-negative) and no indicator (null).
    """
    if not isinstance(doc, dict):
        return "must be a JSON object"
    missing = [k for k in _METRICS_KEYS if k not in doc]
    if missing:
        return f"{missing[0]}: missing"
    for key, place in (("scenario", scenario), ("controller", controller)):
        if doc[key] != place:
            stored = json.dumps(doc[key])[:80]
            return f"{key}: {stored} disagrees with the run's place in the store ({scenario}/{controller})"
    status, at = doc["status"], doc["diverged_at"]
    if status not in _STATUSES:
        return f"status: must be ok or diverged (got {json.dumps(status)[:40]})"
    samples = doc["samples"]
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
        return f"samples: must be a non-negative integer (got {json.dumps(samples)[:40]})"
    prismatic = doc.get("prismatic", [])
    if not isinstance(prismatic, list) or not all(isinstance(n, str) for n in prismatic):
        return f"prismatic: must be a list of DOF names (got {json.dumps(prismatic)[:40]})"
    for key, kind in (("period", float), ("substeps", int)):
        value = doc.get(key, 1)
        if not _number(value) or not math.isfinite(value) or value <= 0 or (kind is int and not isinstance(value, int)):
            return f"{key}: must be a positive {'integer' if kind is int else 'number'} (got {json.dumps(value)[:40]})"
    if status == Status.DIVERGED:
        if not _number(at) or not math.isfinite(at) or at < 0:
            return f"diverged_at: a diverged run needs its finite divergence time (got {json.dumps(at)[:40]})"
        with_numbers = [k for k in (*INDICATORS, *LATER) if doc.get(k) is not None]
        if with_numbers:
            return f"{with_numbers[0]}: status diverged disagrees with stored numbers (a diverged run has null)"
        return None
    if at is not None:
        return f"diverged_at: status ok disagrees with a divergence time ({json.dumps(at)[:40]})"
    for key in INDICATORS:
        problem = _indicator_problem(key, doc[key])
        if problem:
            return problem
    later = [k for k in LATER if k in doc]
    for key in later:
        problem = _indicator_problem(key, doc[key])
        if problem:
            return problem
    for key in ("chattering_hz", "settled_after"):
        value = doc.get(key, 0.0)
        if not _number(value) or not math.isfinite(value) or value < 0:
            return f"{key}: must be a finite non-negative number (got {json.dumps(value)[:40]})"
    dofs = list(doc["rms_error"])
    for key in (*PER_DOF[1:], *later):
        if list(doc[key]) != dofs:
            return f"{key}: DOFs {', '.join(doc[key])} disagree with rms_error's {', '.join(dofs)}"
    return None


def run_place(path: str | os.PathLike[str]) -> tuple[str, str]:
    """(scenario, controller) of a run directory: the names of its parent and of itself."""
    absolute = Path(os.path.abspath(path))
    return absolute.parent.name, absolute.name


@dataclass(frozen=True)
class StoredRun:
    """A sound run directory: its metrics, provenance and stored scenario's text, read in one pass over the
    directory (one write's). Its scenario and controller are its place in the store, which its metrics agree
    with. The time series was read in the same pass (``read_run(path, timeseries=True)``: ``series``) or is
    read on demand, checked to be of the same write (:data:`RUN_ID`)."""

    path: Path
    metrics: dict[str, Any] = field(repr=False)
    provenance: dict[str, Any] = field(repr=False)
    scenario_bytes: bytes | None = field(default=None, repr=False, compare=False)
    series: pd.DataFrame | None = field(default=None, repr=False, compare=False)  # read_run(timeseries=True)

    @property
    def scenario(self) -> str:
        return run_place(self.path)[0]

    @property
    def controller(self) -> str:
        return run_place(self.path)[1]

    @property
    def status(self) -> str:
        return self.metrics["status"]

    @property
    def run_id(self) -> str | None:
        """The stamp of the write it was read from (None for a run stored before stamps)."""
        return self.provenance.get(RUN_ID)

    def timeseries(self) -> pd.DataFrame:
        """The time series of the write its metrics are of: :class:`RunChangedError` if another write has
        replaced the run since (never another write's series), :class:`CorruptRunError` if it is damaged or
        holds values that are not finite. A run read with its series (``read_run(path, timeseries=True)``)
        gives the one read then (the same frame each time)."""
        if self.series is not None:
            return self.series
        table, meta = _read_once(self.path, lambda run: _series(self._same_write(run), self.metrics, self.provenance))
        return _frame(table, meta)

    def scenario_document(self) -> dict:
        """The stored ``scenario.yaml``, parsed (:class:`SpacectlFileError` for a damaged one)."""
        shown = str(self.path / SCENARIO_FILE)
        raw = self.scenario_bytes
        if raw is None:
            raw = _read_once(self.path, lambda run: self._same_write(run).read(SCENARIO_FILE, MAX_FILE_BYTES))
        return parse_yaml_bytes(raw, shown).data

    def _same_write(self, run: _OpenRun) -> _OpenRun:
        """``run``, after checking it is still the write this was read from (provenance.json, its stamp)."""
        if _provenance(run) != self.provenance:
            raise _Changed(PROVENANCE_FILE)
        return run


def _metrics(run: _OpenRun) -> dict[str, Any]:
    doc = _strict_json(run, METRICS_FILE)
    problem = metrics_problem(doc, *run_place(run.path))
    if problem:
        raise CorruptRunError([BrokenRun(run.path, METRICS_FILE, problem)])
    return doc


def _provenance(run: _OpenRun) -> dict[str, Any]:
    prov = _strict_json(run, PROVENANCE_FILE)
    if not isinstance(prov, dict):
        raise CorruptRunError([BrokenRun(run.path, PROVENANCE_FILE, "must be a JSON object")])
    return prov


def _has_series(run: _OpenRun) -> bool:
    kind = run.kind(TIMESERIES_FILE)
    if kind == "other":
        raise CorruptRunError([BrokenRun(run.path, TIMESERIES_FILE, "not a file")])
    return kind == "file"


def _stored(run: _OpenRun, timeseries: bool = False) -> StoredRun:
    for name in REQUIRED_FILES:
        run.require(name)
    _has_series(run)
    metrics_doc, prov = _metrics(run), _provenance(run)
    scenario_bytes = run.read(SCENARIO_FILE, MAX_FILE_BYTES)
    series = _frame(*_series(run, metrics_doc, prov)) if timeseries and _has_series(run) else None
    return StoredRun(run.path, metrics_doc, prov, scenario_bytes, series)


def read_run(path: str | os.PathLike[str], timeseries: bool = False) -> StoredRun:
    """A sound run directory, its files read in one pass (one write's, see :class:`StoredRun`); with
    ``timeseries`` its time series too, in the same pass, checked (:func:`check_timeseries`: damaged, another
    write's, values not finite) and kept: :meth:`StoredRun.timeseries` gives it without reading again.
    Raises :class:`CorruptRunError` for a broken one (:class:`RunChangedError` for one replaced while read,
    twice), :class:`NotARunError` for anything else."""
    return _read_once(path, lambda run: _stored(run, timeseries))


def read_metrics(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``metrics.json`` of a run directory, checked (:func:`metrics_problem`); raises
    :class:`CorruptRunError` naming the file and the reason."""
    return read_run(path).metrics


def _broken_series(run: _OpenRun, reason: str) -> CorruptRunError:
    return CorruptRunError([BrokenRun(run.path, TIMESERIES_FILE, reason)])


def _series(
    run: _OpenRun, metrics_doc: dict[str, Any], prov: dict[str, Any], samples: int | None = None
) -> tuple[Any, dict[str, Any]]:
    """The run's time series (a pyarrow Table) and its metadata, read through ``run``: it must be readable,
    name the run's place, carry provenance.json's stamp, have the rows of ``samples`` (default: the metrics')
    and finite values only (:func:`_not_finite`). Raises :class:`CorruptRunError` naming the file and what is
    wrong."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not _has_series(run):
        if run.replaced():
            raise _Changed(TIMESERIES_FILE)
        raise MetricsOnlyError(f"{run.path}: a metrics-only run (stored without {TIMESERIES_FILE})")
    raw = run.read(TIMESERIES_FILE)
    try:
        table = pq.read_table(pa.BufferReader(raw))
        meta = json.loads((table.schema.metadata or {}).get(METADATA_KEY, b"{}"))
        if not isinstance(meta, dict):
            raise ValueError(f"its {METADATA_KEY.decode()} metadata is not a JSON object")
    except Exception as exc:  # pyarrow raises its own error types for a damaged file
        raise _broken_series(run, f"not a readable time series ({type(exc).__name__}: {exc})") from None
    scenario, controller = run_place(run.path)
    stored = (meta.get("scenario", scenario), meta.get("controller", controller))
    if stored != (scenario, controller):
        why = f"its metadata names {'/'.join(map(str, stored))}, not its place in the store ({scenario}/{controller})"
        raise _broken_series(run, why)
    if meta.get(RUN_ID) != prov.get(RUN_ID):
        stamps = f"{meta.get(RUN_ID)} here, {prov.get(RUN_ID)} in {PROVENANCE_FILE}"
        raise _broken_series(run, f"of another write than {PROVENANCE_FILE} (run_id {stamps})")
    every, samples = meta.get("every", 1), metrics_doc["samples"] if samples is None else samples
    if isinstance(every, int) and every >= 1 and table.num_rows != -(-samples // every):
        kept = f" (every {every}-th kept)" if every > 1 else ""
        raise _broken_series(run, f"{table.num_rows} rows, but metrics.json has {samples} samples{kept}")
    problem = _not_finite(table, metrics_doc["status"])
    if problem:
        raise _broken_series(run, problem)
    return table, meta


def _not_finite(table: Any, status: str) -> str | None:
    """Why a time series holds what no run stores, or None: every column a float64, every value finite,
    except the input ``F`` of a diverged run's last row (the loop records the input that stopped it)."""
    for name in table.column_names:
        column = table.column(name)
        if str(column.type) != "double":
            return f"{name}: a column of {column.type}, not of float64"
        values = column.to_numpy()
        bad = ~np.isfinite(values)
        if status == Status.DIVERGED and name.startswith(("F.", SIGNAL_PREFIX)) and len(bad):
            bad[-1] = False
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            t = table.column("t")[row].as_py() if "t" in table.column_names and name != "t" else None
            at = f" (t = {t:g} s)" if isinstance(t, float) and math.isfinite(t) else ""
            return f"{name}: {values[row]} at row {row}{at}, a stored value is not finite"
    return None


def _frame(table: Any, meta: dict[str, Any]) -> pd.DataFrame:
    frame = table.to_pandas()
    frame.attrs["spacectl"] = meta
    return frame


def read_timeseries(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The time series of a run directory, read in one pass with its metrics and provenance and checked
    against them (see :func:`check_timeseries`); ``df.attrs["spacectl"]`` holds the schema metadata (names,
    units). :class:`NotARunError` for a metrics-only run."""

    def read(run: _OpenRun) -> tuple[Any, dict[str, Any]]:
        stored = _stored(run)
        return _series(run, stored.metrics, stored.provenance)

    return _frame(*_read_once(path, read))


def check_timeseries(run: StoredRun | str | os.PathLike[str], samples: int | None = None) -> BrokenRun | None:
    """Why the time series of a run cannot be shown as that run's, or None (also for a metrics-only run): not
    a readable Parquet file, metadata naming another place or another write, other than ``samples`` rows
    (default: metrics.json's) once decimated, a value that is not finite. Given a :class:`StoredRun` (read by
    :func:`read_run`), the series must be of the write it was read from (else :data:`CHANGED`); given a path,
    the run's files are read with it, and a broken metrics.json or provenance.json is the answer."""

    def check(opened: _OpenRun) -> None:
        if isinstance(run, StoredRun):
            stored = run
            run._same_write(opened)
        else:
            stored = _stored(opened)
        _series(opened, stored.metrics, stored.provenance, samples)

    try:
        _read_once(run.path if isinstance(run, StoredRun) else run, check)
    except CorruptRunError as exc:
        return exc.broken[0]
    except MetricsOnlyError:
        return None
    except NotARunError as exc:
        if not isinstance(run, StoredRun):
            raise
        return BrokenRun(run.path, None, f"no longer there ({exc}), removed since it was read")
    return None


@dataclass(frozen=True, kw_only=True)
class LoadedRun(RunResult):
    """A stored run as data (:func:`load_run`): the :class:`~spacectl.sim.result.RunResult` of its time series,
    with the directory, ``metrics.json``, ``provenance.json`` and the resolved scenario it was made from."""

    path: Path
    metrics: dict[str, Any] = field(repr=False)
    provenance: dict[str, Any] = field(repr=False)
    document: dict[str, Any] = field(repr=False)
    every: int = 1  # the time series keeps every every-th sampling instant (a sweep's timeseries_every)


def _signal_series(table: Any, sig: dict[str, Any], dofs: Sequence[str]) -> SignalSeries:
    """A law's signal as stored: the columns ``sig.<name>.<d>`` of every DOF, or ``sig.<name>`` (a scalar)."""
    column = f"{SIGNAL_PREFIX}{sig['name']}"
    if column in table.column_names:
        values = table.column(column).to_numpy()
    else:
        values = np.column_stack([table.column(f"{column}.{d}").to_numpy() for d in dofs])
    return SignalSeries(sig["name"], values, sig["unit"])


def load_run(path: str | os.PathLike[str]) -> LoadedRun:
    """A stored run as data: its time series as a :class:`~spacectl.sim.result.RunResult` (``to_frame()``
    gives the stored columns), with its metrics, status, provenance and resolved scenario, every file read in
    one pass over the directory and checked to be of one write. Raises :class:`CorruptRunError` for a broken
    run (:class:`RunChangedError`: replaced while read, twice), :class:`NotARunError` for a path that is no
    run or a metrics-only run (stored without its time series)."""

    def read(run: _OpenRun) -> tuple[StoredRun, Any, dict[str, Any]]:
        stored = _stored(run)
        return (stored, *_series(run, stored.metrics, stored.provenance))

    stored, table, meta = _read_once(path, read)
    try:
        document = stored.scenario_document()
    except SpacectlFileError as exc:
        first = exc.problems[0]
        broken = BrokenRun(stored.path, SCENARIO_FILE, f"{first.field}: {first.message}", first.line, first.column)
        raise CorruptRunError([broken]) from None
    dofs = meta.get("dof_names")
    coordinates = meta.get("configuration_names")
    try:

        def block(prefix: str, names: Sequence[str]) -> np.ndarray:
            return np.column_stack([table.column(f"{prefix}.{n}").to_numpy() for n in names])

        arrays = {p: block(p, coordinates if p in ("q_d", "q") else dofs) for p in SERIES}
        for p, names in (("q_m", coordinates), ("dq_m", dofs), ("F_cmd", dofs)):  # a sensors: / actuators: run's
            if f"{p}.{names[0]}" in table.column_names:
                arrays[p] = block(p, names)
        signals = tuple(_signal_series(table, sig, dofs) for sig in meta.get("signals", ()))
        residual = np.array([np.nan if x is None else x for x in meta.get("momentum_residual", [None] * 6)], float)
    except (KeyError, TypeError, ValueError) as exc:
        why = f"its columns disagree with its metadata's names ({type(exc).__name__}: {exc})"
        raise CorruptRunError([BrokenRun(stored.path, TIMESERIES_FILE, why)]) from None
    m, prov = stored.metrics, stored.provenance
    return LoadedRun(
        scenario=stored.scenario,
        controller=stored.controller,
        dof_names=tuple(dofs),
        prismatic=tuple(m.get("prismatic", ())),
        period=float(m.get("period", meta.get("period"))),
        substeps=int(m.get("substeps", meta.get("substeps"))),
        status=Status(m["status"]),
        diverged_at=m["diverged_at"],
        t=table.column("t").to_numpy(),
        **arrays,
        signals=signals,
        momentum_residual=residual,
        wall_time=float(prov.get("wall_time") or 0.0),
        compile_time=float(prov.get("compile_time") or 0.0),
        path=stored.path,
        metrics=m,
        provenance=prov,
        document=document,
        every=int(meta.get("every", 1)),
    )


def _visible_dirs(path: Path) -> list[Path]:
    try:
        return sorted(p for p in path.iterdir() if not p.name.startswith(".") and p.is_dir())
    except (FileNotFoundError, NotADirectoryError):
        return []


def _candidates(path: Path) -> list[Path]:
    """The run directories at ``path``: itself, its children (a scenario directory) or its grandchildren
    (a store root); any visible directory with a run file counts."""
    if has_run_files(path):
        return [path]
    children = _visible_dirs(path)
    runs = [c for c in children if has_run_files(c)]
    return runs or [run for child in children for run in _visible_dirs(child) if has_run_files(run)]


def run_dirs(path: str | os.PathLike[str]) -> list[Path]:
    """The run directories at ``path`` (a run directory, a scenario directory of a store, or a store root),
    found by their files, none read. Raises :class:`NotARunError` if ``path`` is no directory."""
    path = Path(path)
    if not path.is_dir():
        raise NotARunError(f"{path}: no such run or store")
    return _candidates(path)


def scan_runs(path: str | os.PathLike[str], timeseries: bool = False) -> StoreScan:
    """Every run at ``path`` (a run directory, a scenario directory of a store, or a store root), sound or
    broken, sorted by scenario, controller; with ``timeseries`` each read with its time series (see
    :func:`read_run`: a damaged one makes the run broken). Raises :class:`NotARunError` if ``path`` is no
    directory."""
    runs, broken = [], []
    for candidate in run_dirs(path):
        try:
            runs.append(read_run(candidate, timeseries))
        except CorruptRunError as exc:
            broken.extend(exc.broken)
        except NotARunError:  # removed while we looked
            continue
    return StoreScan(runs, broken)


def find_runs(path: str | os.PathLike[str], skip_broken: bool = False) -> list[StoredRun]:
    """The sound runs at ``path`` (see :func:`scan_runs`); raises :class:`CorruptRunError` listing the broken
    ones unless ``skip_broken``."""
    found = scan_runs(path)
    if found.broken and not skip_broken:
        raise CorruptRunError(found.broken)
    return found.runs


def iter_runs(root: str | os.PathLike[str], skip_broken: bool = False) -> Iterator[StoredRun]:
    """Every sound run of a store, ``root/<scenario>/<controller>/``, sorted by scenario, controller;
    :class:`CorruptRunError` for broken ones unless ``skip_broken``."""
    root = Path(root)
    if not root.is_dir():
        raise NotADirectoryError(f"{root}: not a directory")
    yield from find_runs(root, skip_broken)
