"""A sweep's runs as one columnar dataset: ``<sweep>/results/``, a Parquet part file per chunk of runs.

One row per run made: ``sample``, ``controller``, each swept field's value (the column named by its field
path: a number as float64, anything else as its JSON text), ``status`` (:class:`~spacectl.sim.result.Status`:
ok, diverged, or error: not simulated to the end, the reason in ``error``), ``diverged_at`` (s),
``wall_time`` and ``compile_time`` (s), then every number of the run's ``metrics.json`` flattened to a
scalar column: ``<indicator>.<dof>`` for each per-DOF indicator (Eq. 43 and the indicators of a
sliding-mode study, :data:`spacectl.sim.metrics.INDICATORS`), ``max_<indicator>`` (its largest value over
the DOFs), ``momentum_drift.linear`` and ``.angular``, ``samples``, ``period``, ``substeps``, ``chattering_hz``,
``settled_after``. Each column's unit is in its field's metadata (``unit``); the table's metadata
(``spacectl``) names the sweep, its fingerprint and the prismatic DOFs. A diverged run has no indicator
values (null), never NaN numbers standing for them.

The parent process writes it (:class:`TableWriter`, from each run's outcome): the first run at once, then
rows are kept until :data:`CHUNK_RUNS` runs or :data:`CHUNK_SECONDS` have gathered and written as one
part, atomically (a temporary ``.tmp-*`` file, fsynced, renamed to ``part-<time>-<pid>-<token>.parquet``,
the folder fsynced), and on every way out (the end, SIGINT or SIGTERM, an error). A part that is not there
whole does not exist: a killed writer leaves at most a ``.tmp-*`` file, which readers ignore (as pyarrow's
own dataset reader does) and the next writer removes, so its runs are made again by ``--resume``. A part
that cannot be read (damaged on the disk), or was written for another sweep (its metadata's fingerprint),
is named in one line by :func:`read_table`; a resume sets it aside (renamed ``.damaged-<name>``, kept)
and makes its runs again.

Reading is by columns (:func:`read_table`): ``compare`` reads a handful of them, whatever the number of runs.
A run present in several parts (made again after a failure) counts once: its last stored row (ok or
diverged), else its last failure.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..files.fileio import fsync, tmp_prefix
from ..model.coordinates import dof_units, joint_of
from ..sim.metrics import INDICATORS, indicator
from ..sim.result import Status
from .runs import remove_stale_tmp

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

__all__ = [
    "CHUNK_RUNS",
    "CHUNK_SECONDS",
    "RESULTS",
    "DamagedPart",
    "TableWriter",
    "axis_kinds",
    "has_table",
    "read_table",
    "run_row",
    "set_aside",
    "stored_runs",
]

RESULTS = "results"
"""The dataset's folder in the sweep directory."""
CHUNK_RUNS = 500
"""Runs gathered before a part is written (at most this many made again after a ``kill -9``)."""
CHUNK_SECONDS = 10.0
"""Seconds after which the runs gathered are written, however few (checked as each run finishes)."""
METADATA_KEY = b"spacectl"
PART_PREFIX = "part-"
DAMAGED_PREFIX = ".damaged-"
KEY = ("sample", "controller")
_TEXT = ("sample", "controller", "status", "error")
_INTEGERS = ("samples", "substeps")
_SCALARS = ("samples", "period", "substeps", "chattering_hz", "settled_after")
_SCALAR_UNITS = {
    "momentum_drift.linear": "kg m/s",
    "momentum_drift.angular": "kg m^2/s",
    "samples": "1",
    "period": "s",
    "substeps": "1",
    "chattering_hz": "Hz",
}
_SCALAR_UNITS |= {"settled_after": "s", "diverged_at": "s", "wall_time": "s", "compile_time": "s"}
PER_DOF = tuple(i.name for i in INDICATORS)


@dataclass(frozen=True)
class DamagedPart:
    """A part file that cannot be read: where, and why (one line)."""

    path: Path
    reason: str

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


class DamagedTableError(ValueError):
    """Part files of a sweep's dataset that cannot be read; ``damaged``: each, one line."""

    def __init__(self, damaged: Sequence[DamagedPart]) -> None:
        self.damaged = list(damaged)
        super().__init__("\n".join(map(str, self.damaged)))


def has_table(root: str | os.PathLike[str]) -> bool:
    """Whether the sweep directory ``root`` has a dataset (a sweep store written since it has one)."""
    return (Path(root) / RESULTS).is_dir()


def axis_kinds(manifest: Mapping[str, Any]) -> dict[str, bool]:
    """Each axis of the manifest, and whether its values are all numbers (float64 column; else JSON text)."""
    axes = [*manifest["grid"], *manifest["draws"]]
    numeric = dict.fromkeys(axes, True)
    for sample in manifest["samples"]:
        for axis, value in sample["values"].items():
            if numeric.get(axis) and not (isinstance(value, int | float) and not isinstance(value, bool)):
                numeric[axis] = False
    return numeric


def _linear(dof: str, prismatic: frozenset[str]) -> bool:
    """Whether a DOF is a length (its errors in m, its input in N)."""
    return dof_units(dof, joint_of(dof, prismatic))[0] == "m"


def _units(columns: Iterable[str], prismatic: frozenset[str]) -> dict[str, str]:
    """The unit of each column of the dataset that has one (not a text, nor an axis: its field's unit);
    ``max_<indicator>``: the units of its DOFs (``m or rad``)."""
    columns = list(columns)
    units: dict[str, str] = {}
    over: dict[str, dict[str, None]] = {}
    for column in columns:
        name, _, dof = column.partition(".")
        if dof and name in PER_DOF:
            units[column] = indicator(name).unit(_linear(dof, prismatic))
            over.setdefault(name, {})[units[column]] = None
        elif column in _SCALAR_UNITS:
            units[column] = _SCALAR_UNITS[column]
    for column in columns:
        if column.startswith("max_") and column[4:] in over:
            units[column] = " or ".join(sorted(over[column[4:]], key=lambda u: (len(u), u)))
    return units


def run_row(
    sample: str,
    controller: str,
    values: Mapping[str, Any],
    numeric: Mapping[str, bool],
    status: Status,
    metrics: Mapping[str, Any] | None,
    error: str | None,
    wall_time: float | None,
    compile_time: float | None,
) -> dict[str, Any]:
    """A run's row: its place, its swept values (``numeric``: which axes are numbers), what became of it and
    its metrics flattened (a run folder's are read into the same columns: :mod:`.sweep_summary`)."""
    row: dict[str, Any] = {"sample": sample, "controller": controller}
    for axis, is_number in numeric.items():
        value = values.get(axis)
        row[axis] = float(value) if is_number and value is not None else json.dumps(value)
    row.update(status=Status(status).value, error=error, wall_time=wall_time, compile_time=compile_time)
    row["diverged_at"] = None if metrics is None else metrics.get("diverged_at")
    for key, value in (metrics or {}).items():
        if key in PER_DOF:
            per = value or {}
            row[f"max_{key}"] = max(per.values()) if per else None
            row.update({f"{key}.{dof}": v for dof, v in per.items()})
        elif key == "momentum_drift":
            row.update({f"{key}.{part}": v for part, v in (value or {}).items()})
        elif key in _SCALARS:
            row[key] = value
    return row


class TableWriter:
    """The parent's writer of a sweep's dataset: :meth:`add` a run as it finishes, :meth:`close` (or the
    ``with`` block's end, whatever ends it) writes what is gathered. ``every``/``seconds``: a part per so
    many runs, or so many seconds; ``values``: each sample's swept values by id, when the caller holds them
    (else the manifest's, which the writer then keeps)."""

    def __init__(
        self,
        root: str | os.PathLike[str],
        manifest: Mapping[str, Any],
        *,
        every: int | None = None,
        seconds: float | None = None,
        values: Mapping[str, Mapping[str, Any]] | None = None,
    ) -> None:
        self.folder = Path(root) / RESULTS
        self.folder.mkdir(exist_ok=True)
        self.numeric = axis_kinds(manifest)
        self.values = {s["id"]: s["values"] for s in manifest["samples"]} if values is None else values
        self.meta = {"sweep": manifest["name"], "fingerprint": manifest["fingerprint"], "axes": list(self.numeric)}
        self.every = CHUNK_RUNS if every is None else every
        self.seconds = CHUNK_SECONDS if seconds is None else seconds
        self.rows: list[dict[str, Any]] = []
        self.prismatic: set[str] = set()
        self.since = time.monotonic()
        self.written = 0  # parts
        remove_stale_tmp(root)  # a killed writer's torn part, a killed worker's run folder (:mod:`.runs`)

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def add(
        self,
        sample: str,
        controller: str,
        status: Status,
        metrics: Mapping[str, Any] | None = None,
        error: str | None = None,
        wall_time: float | None = None,
        compile_time: float | None = None,
    ) -> None:
        """One run: ok or diverged (stored, with its ``metrics.json`` document) or error (``error``: why).
        Other statuses (not run, abandoned, exists) are not runs made and are not written."""
        status = Status(status)
        if status not in (Status.OK, Status.DIVERGED, Status.ERROR):
            return
        if status is not Status.ERROR and metrics is None:
            raise ValueError(f"{sample}/{controller}: a stored run needs its metrics")
        self.prismatic.update((metrics or {}).get("prismatic", ()))
        values = self.values[sample]
        self.rows.append(
            run_row(sample, controller, values, self.numeric, status, metrics, error, wall_time, compile_time)
        )
        if not self.written or len(self.rows) >= self.every or time.monotonic() - self.since >= self.seconds:
            self.flush()  # the first run at once: the sweep's first result (and a writable store) shown early

    def flush(self) -> Path | None:
        """Write the runs gathered as one part, atomically; the part's path (None: nothing to write)."""
        self.since = time.monotonic()
        if not self.rows:
            return None
        table = self._table(self.rows)
        self.written += 1
        name = f"{PART_PREFIX}{time.time_ns():020d}-{os.getpid()}-{secrets.token_hex(3)}.parquet"
        path = self.folder / name
        tmp = self.folder / f"{tmp_prefix()}{name}"
        import pyarrow.parquet as pq

        try:
            pq.write_table(table, tmp, compression="zstd")
            fsync(tmp)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        fsync(self.folder)
        self.rows = []
        return path

    def close(self) -> None:
        self.flush()

    def _table(self, rows: list[dict[str, Any]]) -> pa.Table:
        import pyarrow as pa

        columns = list(dict.fromkeys(key for row in rows for key in row))
        prismatic = frozenset(self.prismatic)
        units = _units(columns, prismatic)
        fields, arrays = [], []
        for column in columns:
            values = [row.get(column) for row in rows]
            if column in _TEXT or (column in self.numeric and not self.numeric[column]):
                kind, array = pa.string(), pa.array(values, type=pa.string())
            else:  # numbers through numpy (None: NaN, then null): a C loop, not one conversion per value
                kind = pa.int64() if column in _INTEGERS else pa.float64()
                floats = np.array(values, dtype=np.float64)
                missing = np.isnan(floats)
                array = pa.array(floats, mask=missing if missing.any() else None, type=pa.float64())
                array = array.cast(kind) if kind != pa.float64() else array
            unit = units.get(column)
            fields.append(pa.field(column, kind, metadata=None if unit is None else {"unit": unit}))
            arrays.append(array)
        meta = {**self.meta, "prismatic": sorted(prismatic)}
        schema = pa.schema(fields, metadata={METADATA_KEY: json.dumps(meta).encode()})
        return pa.Table.from_arrays(arrays, schema=schema)


def parts(root: str | os.PathLike[str]) -> list[Path]:
    """The dataset's part files, in the order they were written (hidden names: temporary or set aside)."""
    folder = Path(root) / RESULTS
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.name.startswith(PART_PREFIX) and p.suffix == ".parquet")


_SCHEMAS: dict[tuple[str, int, int, int], pa.Schema] = {}
"""Each part's schema (its columns, their units, the sweep's metadata), read once per process: by its path
and what ``stat`` says of it (a part is written once, under a name of its own, and never changed). The
schema alone: a footer's row-group statistics would hold 300 kB a part."""


def _key(path: Path) -> tuple[str, int, int, int]:
    st = path.stat()
    return str(path), st.st_ino, st.st_size, st.st_mtime_ns


def _remember(key: tuple[str, int, int, int], schema: pa.Schema) -> pa.Schema:
    if len(_SCHEMAS) >= 4096:  # a long-lived process that reads sweep after sweep
        _SCHEMAS.clear()
    _SCHEMAS[key] = schema
    return schema


def _schema(path: Path) -> pa.Schema:
    """The part's Arrow schema, from its footer the first time it is asked for (a store of 100,000 runs
    has 200 parts, whose footers compare and report would otherwise read three times)."""
    import pyarrow.parquet as pq

    key = _key(path)
    found = _SCHEMAS.get(key)
    return found if found is not None else _remember(key, pq.read_schema(path))


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"not a readable Parquet part of the sweep's dataset ({text[:200]})"


def read_table(
    root: str | os.PathLike[str],
    columns: Iterable[str] | None = None,
    *,
    damaged: list[DamagedPart] | None = None,
    fingerprint: str | None = None,
    prefixes: Sequence[str] = (),
) -> pa.Table:
    """The dataset's rows (only ``columns``, besides ``sample``, ``controller`` and ``status``, and those whose
    name starts with one of ``prefixes``, when given), one per run (see the module's docstring), every part's
    columns (a part without one: null). A part that cannot be read, or (``fingerprint``: the manifest's) was
    written for another sweep, is added to ``damaged`` when given (its rows left out), else raises
    :class:`DamagedTableError`."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    found: list[DamagedPart] = []
    tables = []
    wanted = None if columns is None else list(dict.fromkeys([*KEY, "status", *columns]))
    starts = tuple(prefixes)
    for path in parts(root):
        try:
            key = _key(path)
            with pq.ParquetFile(path) as part:  # its footer read once: the schema, then the columns asked for
                schema = _remember(key, part.schema_arrow)
                if fingerprint is not None and (problem := _foreign(schema, fingerprint)) is not None:
                    found.append(DamagedPart(path, problem))
                    continue
                names = None
                if wanted is not None:
                    names = [c for c in wanted if c in schema.names]
                    names += [c for c in schema.names if starts and c.startswith(starts) and c not in names]
                table = part.read(columns=names)
        except (OSError, pa.ArrowException, ValueError) as exc:
            found.append(DamagedPart(path, _why(exc)))
            continue
        tables.append(table)
    if found and damaged is None:
        raise DamagedTableError(found)
    if damaged is not None:
        damaged.extend(found)
    if not tables:
        return _empty(wanted)
    merged = pa.concat_tables(tables, promote_options="default")
    return _one_per_run(merged)


def _foreign(schema: pa.Schema, fingerprint: str) -> str | None:
    """Why a part is not of the sweep whose manifest has ``fingerprint`` (its metadata says another), or None."""
    try:
        meta = json.loads((schema.metadata or {}).get(METADATA_KEY, b"{}"))
    except ValueError:
        meta = {}
    found = meta.get("fingerprint") if isinstance(meta, dict) else None
    if found != fingerprint:
        return f"written for the sweep of fingerprint {str(found)[:12]}, not this manifest's ({fingerprint[:12]})"
    return None


def _empty(columns: list[str] | None) -> pa.Table:
    import pyarrow as pa

    names = list(columns or [*KEY, "status"])
    return pa.table({c: pa.array([], type=pa.string() if c in _TEXT else pa.float64()) for c in names})


def _one_per_run(table: pa.Table) -> pa.Table:
    """The last stored row of each run, else its last failure (rows are in the order they were written), in
    the order of the runs (sample id, then controller), whatever order the runs finished in: the same
    sweep reads the same, made in batches or alone, on any number of workers."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.compute as pc

    n = table.num_rows
    if n == 0:
        return table
    stored = pc.is_in(table["status"], pa.array([Status.OK.value, Status.DIVERGED.value])).to_numpy(
        zero_copy_only=False
    )
    key = pc.binary_join_element_wise(table["sample"], table["controller"], "/").to_numpy(zero_copy_only=False)
    order = np.lexsort((np.arange(n), stored, key))  # by run, failures first, then as written
    last = np.ones(n, dtype=bool)
    ordered = key[order]
    last[:-1] = ordered[:-1] != ordered[1:]
    return table.take(pa.array(order[last]))  # by run: order sorts by key first


def stored_runs(
    root: str | os.PathLike[str], damaged: list[DamagedPart], fingerprint: str | None = None
) -> set[tuple[str, str]]:
    """The (sample, controller) of the runs the dataset holds as stored (ok or diverged); parts that cannot
    be read (or are another sweep's: ``fingerprint``) are added to ``damaged``."""
    table = read_table(root, (), damaged=damaged, fingerprint=fingerprint)
    keep = [s in (Status.OK.value, Status.DIVERGED.value) for s in table["status"].to_pylist()]
    samples, controllers = table["sample"].to_pylist(), table["controller"].to_pylist()
    return {(s, c) for s, c, k in zip(samples, controllers, keep, strict=True) if k}


def set_aside(part: DamagedPart) -> Path:
    """Rename a damaged part out of the dataset (``.damaged-<name>``, kept for a look); its new path."""
    target = part.path.with_name(f"{DAMAGED_PREFIX}{part.path.name}")
    os.replace(part.path, target)
    return target


def frame(root: str | os.PathLike[str], columns: Iterable[str] | None = None) -> pd.DataFrame:
    """:func:`read_table` as a pandas frame (attrs: ``prismatic``, the DOFs that are lengths)."""
    table = read_table(root, columns)
    out = table.to_pandas()
    out.attrs["prismatic"] = prismatic(root)
    return out


def column_units(root: str | os.PathLike[str]) -> dict[str, str]:
    """The unit of each column, as the parts' schemas state it (their footers alone are read)."""
    found: dict[str, str] = {}
    for path in parts(root):
        with contextlib.suppress(OSError, ValueError, Exception):
            for f in _schema(path):
                if f.metadata and b"unit" in f.metadata:
                    found.setdefault(f.name, f.metadata[b"unit"].decode())
    return found


def prismatic(root: str | os.PathLike[str]) -> list[str]:
    """The prismatic DOFs the parts' metadata name (their indicators in m and N)."""
    found: set[str] = set()
    for path in parts(root):
        with contextlib.suppress(OSError, ValueError, Exception):
            meta = (_schema(path).metadata or {}).get(METADATA_KEY)
            if meta:
                found.update(json.loads(meta).get("prismatic", ()))
    return sorted(found)
