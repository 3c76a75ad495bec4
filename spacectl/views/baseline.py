"""The baseline file of ``spacectl baseline`` / ``spacectl check``: its tolerances, its compact layout, its
reader and writer.

Format 2 (written now) is one JSON object, laid out so that 100,000 runs stay a plain file::

    {"format": 2,
     "size": {"runs": R, "values": V, "scenarios": S, "fields": F},   first: the reader's limits follow it
     "why": "...", "tolerances": {...},
     "columns": ["run", "status", "diverged_at", "samples", "layout", "provenance", "scenario", <METRICS>],
     "layouts": [{"dofs": [...], "momentum_drift": ["linear", "angular"]}, ...],   distinct key sets
     "provenance": [{"spacectl_version", "git_commit", "git_dirty", "robot_sha256"}, ...],   distinct ones
     "scenarios": {"base": <a resolved scenario document>,
                   "variants": [{"sha256": ..., "set": [[path, value], ...], "unset": [path, ...]}, ...]},
     "runs": [["case_a/ctc", "ok", null, 40001, 0, 0, 2, [rms_error...], ..., [momentum_drift...]], ...],
     "later": {"columns": [<LATER>], "runs": [[[rms_error_settled...], ...], ...]}}   optional, last

one row per run (``columns``), its values in the order of its layout's keys (null for a diverged run); each
distinct scenario is kept once, as the fields (paths of keys and list indices, as ``--set`` writes them)
where its resolved document differs from the base's, so that ``spacectl check`` can say which field of a
run's scenario changed since the baseline. ``later`` holds the indicators added after the format
(:data:`LATER`: those of a sliding-mode study, :mod:`spacectl.sim.metrics`), one row per run in the order of
``runs``, each value list in its run's layout's DOF order (null for a diverged run); a baseline written from
runs that all have them has it, one without it (``baselines/paper.json`` as committed before them) checks
Eq. 43's alone. The file may be at most :func:`byte_limit` of its declared size (bounded by
:data:`MAX_RUNS`, :data:`MAX_BYTES`); the counts must be those declared.

Format 1 (the first ``baselines/paper.json``: a mapping of runs, no scenario documents) is still read, from
at most 1 MiB.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import Field
from pydantic import Strict as StrictType

from ..files.errors import Problem, SpacectlFileError, located_where, problem_at, validate_model
from ..files.jsonio import JsonLocated, load_json, parse_json, read_head
from ..schema.robot import Finite, Strict
from ..sim.result import Status
from ..store.runs import StoredRun, run_place

__all__ = [
    "COLUMNS",
    "DEFAULT_ATOL",
    "DEFAULT_MOMENTUM_ATOL",
    "DEFAULT_RTOL",
    "DEFAULT_TIME_ATOL",
    "DEFAULT_WHY",
    "FORMAT",
    "LATER",
    "MAX_BYTES",
    "MAX_RUNS",
    "METRICS",
    "Baseline",
    "BaselineRun",
    "FieldPath",
    "RunProvenance",
    "Scenarios",
    "Tolerances",
    "TolerancesFile",
    "baseline_from_document",
    "byte_limit",
    "dump_baseline",
    "flatten",
    "make_baseline",
    "read_baseline",
    "run_keys",
    "run_label",
    "tolerance_problems",
    "write_baseline",
]

FORMAT = 2
CoreName = Literal["rms_error", "rms_input", "peak_error", "final_error", "momentum_drift"]
LaterName = Literal["rms_error_settled", "peak_input", "input_energy", "input_tv", "input_hf_power", "saturated_time"]
MetricName = CoreName | LaterName
CORE: tuple[str, ...] = get_args(CoreName)
"""The per-DOF indicators of ``metrics.json`` a baseline's rows hold (momentum_drift: ``linear``, ``angular``)."""
LATER: tuple[str, ...] = get_args(LaterName)
"""The indicators of a sliding-mode study a baseline holds in its ``later`` section (per DOF; input_tv_cmd,
which only some runs have, is not kept)."""
METRICS: tuple[str, ...] = (*CORE, *LATER)
COLUMNS = ("run", "status", "diverged_at", "samples", "layout", "provenance", "scenario", *CORE)

DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-12
DEFAULT_MOMENTUM_ATOL = 1e-10
DEFAULT_TIME_ATOL = 0.01
DEFAULT_WHY = (
    "spacectl's measured defaults: rtol 1e-6, atol 1e-12 (momentum_drift: atol 1e-10), time_atol 0.01 s. "
    "The paper runs were bit-identical over reruns, -j 1 and -j 2, a fresh clone with a fresh venv and numba "
    "cache, and generic-CPU machine code. Round-off-level perturbations (a 1-ulp initial state, 1-ulp masses "
    "and inertias) moved well-resolved values by at most 1.8e-9 relative (rms_input 2e-13) and values at "
    "round-off level (the exact-model CTC's errors, 5e-12 to 6e-10) by at most 7e-17 absolute; the momentum drift, "
    "itself round-off (1e-14 to 6e-13), by up to 1.2e-13. rtol 1e-6 leaves a factor 500 over the worst "
    "relative change and is 1000 times finer than the paper's three significant digits; atol 1e-12 sits "
    "10^4 above that noise and 5 below the smallest CTC error (4.8e-12); no divergence time moved."
)

MAX_RUNS = 1_000_000
MAX_BYTES = 4 << 30  # what any declared size may ask for: a baseline of MAX_RUNS runs of 9 DOFs is ~1 GB
FORMAT1_MAX_BYTES = 1 << 20  # format 1 and a file without its size first: the old reader's limit
HEAD_BYTES = 64 << 10  # where a format-2 file declares its size
_FIXED_BYTES = 8 << 20  # why, tolerances, layouts, provenance and the base scenario document
_PER_RUN, _PER_VALUE, _PER_SCENARIO, _PER_FIELD = 640, 40, 256, 4096

NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
LABEL_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*/[A-Za-z0-9][A-Za-z0-9_.-]*$"
RunLabel = Annotated[str, Field(pattern=LABEL_PATTERN)]
FieldPath = tuple[str | int, ...]
"""A field of a scenario document: its keys (text) and list indices (integers), as ``--set`` spells them."""


# == tolerances ===========================================================================================


class Tolerance(Strict):
    """rtol and/or atol for some values; an unset one keeps the more general setting."""

    rtol: NonNegative | None = None
    atol: NonNegative | None = None


class RunTolerance(Tolerance):
    """One run's tolerances: its own rtol/atol, then per metric and per DOF within it."""

    metrics: dict[MetricName, Tolerance] = Field(default_factory=dict)
    dofs: dict[str, Tolerance] = Field(default_factory=dict)


class Tolerances(Strict):
    """Default rtol/atol, the divergence-time tolerance (s), and the overrides per metric, DOF and run."""

    rtol: NonNegative = DEFAULT_RTOL
    atol: NonNegative = DEFAULT_ATOL
    time_atol: NonNegative = Field(default=DEFAULT_TIME_ATOL, description="diverged_at tolerance (s)")
    metrics: dict[MetricName, Tolerance] = Field(
        default_factory=lambda: {"momentum_drift": Tolerance(atol=DEFAULT_MOMENTUM_ATOL)},
        description="per-metric overrides (default: the momentum drift, round-off itself, at atol 1e-10)",
    )
    dofs: dict[str, Tolerance] = Field(default_factory=dict)
    runs: dict[RunLabel, RunTolerance] = Field(default_factory=dict)

    def with_defaults(self, rtol: float | None = None, atol: float | None = None) -> Tolerances:
        """These tolerances with other defaults (None keeps one); the overrides stay."""
        updates = {k: v for k, v in (("rtol", rtol), ("atol", atol)) if v is not None}
        return self.model_copy(update=updates)

    def value(self, run: str, metric: str, dof: str) -> tuple[float, float]:
        """(rtol, atol) of one value: the most specific setting of each."""
        layers: list[Tolerance | None] = [self.metrics.get(metric), self.dofs.get(dof)]  # type: ignore[call-overload]
        own = self.runs.get(run)
        if own is not None:
            layers += [own, own.metrics.get(metric), own.dofs.get(dof)]  # type: ignore[call-overload]
        rtol, atol = self.rtol, self.atol
        for layer in layers:
            if layer is not None:
                rtol = rtol if layer.rtol is None else layer.rtol
                atol = atol if layer.atol is None else layer.atol
        return rtol, atol


class TolerancesFile(Tolerances):
    """A file of tolerances for ``spacectl baseline --tolerances``: :class:`Tolerances` and their ``why``."""

    why: str = Field(min_length=1)


def tolerance_problems(
    tolerances: Tolerances, keys: Mapping[str, frozenset[str] | None]
) -> list[tuple[tuple[Hashable, ...], str]]:
    """(location, message) of every run and DOF the tolerances name that ``keys`` (each run's DOFs and
    momentum components; None for a diverged run) does not have; metrics are checked by the schema."""
    problems: list[tuple[tuple[Hashable, ...], str]] = []
    every = frozenset().union(*(k for k in keys.values() if k is not None))
    for dof in tolerances.dofs:
        if dof not in every:
            problems.append((("dofs", dof), f"no DOF {dof!r} in any run{_known(every)}"))
    for label, own in tolerances.runs.items():
        if label not in keys:
            problems.append((("runs", label), f"no run {label!r} in the baseline"))
            continue
        run_keys = keys[label]
        for dof in own.dofs:
            if run_keys is None:
                problems.append((("runs", label, "dofs", dof), f"run {label} diverged: it has no per-DOF values"))
            elif dof not in run_keys:
                problems.append((("runs", label, "dofs", dof), f"no DOF {dof!r} in run {label}{_known(run_keys)}"))
    return problems


def _known(keys: frozenset[str]) -> str:
    shown = sorted(keys)
    return f" (it has {', '.join(shown[:12])}{', ...' if len(shown) > 12 else ''})" if shown else ""


# == the baseline in memory ===============================================================================


class RunProvenance(Strict):
    """What made a baseline run (from its ``provenance.json``)."""

    spacectl_version: str | None = None
    git_commit: str | None = None
    git_dirty: bool | None = None
    scenario_sha256: str | None = None
    robot_sha256: str | None = None


@dataclass(frozen=True)
class BaselineRun:
    """One run of a baseline: status, divergence time, samples, the indicators (None when diverged)."""

    status: str
    diverged_at: float | None
    samples: int
    metrics: dict[str, dict[str, float]] | None
    provenance: RunProvenance = field(default_factory=RunProvenance)


@dataclass(frozen=True)
class Scenarios:
    """The resolved scenario documents of a baseline, flattened (:func:`flatten`): the base's fields, and
    each scenario (by sha256) as the fields it sets and removes over the base."""

    base: dict[FieldPath, Any] = field(default_factory=dict)
    variants: dict[str, tuple[dict[FieldPath, Any], frozenset[FieldPath]]] = field(default_factory=dict)

    def fields(self, sha256: str | None) -> dict[FieldPath, Any] | None:
        """The fields of the scenario of hash ``sha256``, None if the baseline holds no copy of it."""
        if sha256 is None or sha256 not in self.variants:
            return None
        changed, removed = self.variants[sha256]
        out = {path: value for path, value in self.base.items() if path not in removed}
        out.update(changed)
        return out


@dataclass(frozen=True)
class Baseline:
    """A baseline: why, tolerances, its runs by ``<scenario>/<controller>``, the scenarios they ran."""

    why: str
    tolerances: Tolerances
    runs: dict[str, BaselineRun]
    scenarios: Scenarios = field(default_factory=Scenarios)
    format: int = FORMAT


def flatten(document: Any) -> dict[FieldPath, Any]:
    """The leaves of a document by path (keys as text, list indices as integers), in document order; an
    empty mapping or list is a leaf."""
    out: dict[FieldPath, Any] = {}

    def walk(value: Any, path: FieldPath) -> None:
        if isinstance(value, dict) and value:
            for key, item in value.items():
                walk(item, (*path, str(key)))
        elif isinstance(value, list | tuple) and value:
            for i, item in enumerate(value):
                walk(item, (*path, i))
        else:
            out[path] = value

    walk(document, ())
    return out


def same_value(a: Any, b: Any) -> bool:
    """Whether two leaves are equal as their scenario hash sees them (1 and 1.0, true and 1 differ)."""
    return json.dumps(a) == json.dumps(b)


# == writing ==============================================================================================


def run_label(run: StoredRun) -> str:
    """A run's label in a baseline, ``<scenario>/<controller>``: its place in the store."""
    return "/".join(run_place(run.path))


def _intern(table: dict[str, int], item: Any) -> int:
    key = json.dumps(item, sort_keys=True)
    return table.setdefault(key, len(table))


def make_baseline(runs: Sequence[StoredRun], tolerances: Tolerances, why: str) -> dict[str, Any]:
    """The format-2 baseline document of ``runs`` (JSON-ready), sorted by run, with each distinct scenario
    document once (read from the runs' ``scenario.yaml``); raises ValueError on a repeated run or on
    tolerances for runs or DOFs not given."""
    by_label: dict[str, StoredRun] = {}
    for run in runs:
        label = run_label(run)
        if label in by_label:
            raise ValueError(f"run {label} given twice ({by_label[label].path} and {run.path})")
        by_label[label] = run
    problems = tolerance_problems(tolerances, {label: _keys(run.metrics) for label, run in by_label.items()})
    if problems:
        raise ValueError("tolerances: " + "; ".join(f"{'.'.join(map(str, loc))}: {m}" for loc, m in problems))
    layouts: dict[str, int] = {}
    provenances: dict[str, int] = {}
    documents: dict[str, dict[FieldPath, Any]] = {}  # by sha256, flattened
    order: dict[str, int] = {}
    base: Any = None
    rows = []
    later: list[Any] = []  # the later indicators of each run, kept if every ok run has them all
    has_later = True
    values = 0
    for label in sorted(by_label):
        run = by_label[label]
        m, prov = run.metrics, run.provenance
        sha = prov.get("scenario_sha256")
        if isinstance(sha, str) and sha not in documents:
            document = run.scenario_document()
            documents[sha], order[sha] = flatten(document), len(order)
            base = document if base is None else base
        ok = m["status"] == Status.OK
        has_later = has_later and (not ok or all(list(m.get(name) or {}) == list(m["rms_error"]) for name in LATER))
        layout = {"dofs": list(m["rms_error"]), "momentum_drift": list(m["momentum_drift"])} if ok else None
        record = {k: prov.get(k) for k in ("spacectl_version", "git_commit", "git_dirty", "robot_sha256")}
        row: list[Any] = [label, m["status"], m["diverged_at"], m["samples"]]
        row += [None if layout is None else _intern(layouts, layout), _intern(provenances, record)]
        row.append(order[sha] if isinstance(sha, str) else None)
        for metric in CORE:
            row.append(list(m[metric].values()) if ok else None)
            values += len(m[metric]) if ok else 0
        rows.append(row)
        later.append([[m[name][d] for d in m["rms_error"]] for name in LATER] if ok and has_later else None)
    if has_later:
        values += sum(len(v) for r in later if r is not None for v in r)
    base_fields = flatten(base) if base is not None else {}
    variants = [_variant(sha, fields, base_fields) for sha, fields in documents.items()]
    document = {
        "format": FORMAT,
        "size": {
            "runs": len(rows),
            "values": values,
            "scenarios": len(variants),
            "fields": sum(len(v["set"]) + len(v["unset"]) for v in variants),
        },
        "why": why,
        "tolerances": tolerances.model_dump(exclude_none=True, exclude={"why"}),  # a TolerancesFile keeps it apart
        "columns": list(COLUMNS),
        "layouts": [json.loads(k) for k in layouts],
        "provenance": [json.loads(k) for k in provenances],
        "scenarios": {"base": base, "variants": variants},
        "runs": rows,
        **({"later": {"columns": list(LATER), "runs": later}} if has_later else {}),
    }
    baseline_from_document(document)  # what is written reads back
    return document


def _keys(metrics: Mapping[str, Any]) -> frozenset[str] | None:
    if metrics["status"] != Status.OK:
        return None
    return frozenset(metrics["rms_error"]) | frozenset(metrics["momentum_drift"])


def _variant(sha: str, fields: dict[FieldPath, Any], base: dict[FieldPath, Any]) -> dict[str, Any]:
    changed = [[list(p), v] for p, v in fields.items() if p not in base or not same_value(base[p], v)]
    return {"sha256": sha, "set": changed, "unset": [list(p) for p in base if p not in fields]}


def dump_baseline(document: Mapping[str, Any]) -> str:
    """The baseline as JSON text: ``format`` and ``size`` first, on the first lines (the reader's limits
    follow them), every section indented, each run and each scenario field on one line."""
    lines = ["{"]
    items = list(document.items())
    for i, (key, value) in enumerate(items):
        comma = "," if i < len(items) - 1 else ""
        if key == "runs":
            body = _lines([_compact(row) for row in value], "  ")
        elif key == "later":
            rows = _lines([_compact(row) for row in value["runs"]], "    ")
            body = "{\n" + f'    "columns": {_compact(value["columns"])},\n    "runs": {rows}\n  }}'
        elif key == "scenarios":
            variants = [_variant_text(v) for v in value["variants"]]
            base = json.dumps(value["base"], indent=2, allow_nan=False, ensure_ascii=False).replace("\n", "\n    ")
            body = "{\n" + f'    "base": {base},\n    "variants": ' + _lines(variants, "    ") + "\n  }"
        else:
            body = json.dumps(value, indent=2, allow_nan=False, ensure_ascii=False).replace("\n", "\n  ")
        lines.append(f"  {json.dumps(key)}: {body}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _compact(value: Any) -> str:
    return json.dumps(value, allow_nan=False, ensure_ascii=False, separators=(", ", ": "))


def _variant_text(variant: Mapping[str, Any]) -> str:
    head = f'{{"sha256": {json.dumps(variant["sha256"])}, "unset": {_compact(variant["unset"])}, "set": '
    return head + _lines([_compact(item) for item in variant["set"]], "      ") + "}"


def _lines(items: list[str], indent: str) -> str:
    if not items:
        return "[]"
    return "[\n" + ",\n".join(indent + "  " + item for item in items) + "\n" + indent + "]"


# == reading ==============================================================================================


F = Annotated[float, StrictType(), Field(allow_inf_nan=False)]
Count = Annotated[int, StrictType(), Field(ge=0)]
Values = Annotated[list[F], StrictType()]
Row = Annotated[
    tuple[
        Annotated[str, StrictType(), Field(pattern=LABEL_PATTERN)],
        Literal["ok", "diverged"],
        F | None,
        Count,
        Count | None,
        Count,
        Count | None,
        Values | None,
        Values | None,
        Values | None,
        Values | None,
        Values | None,
    ],
    Field(strict=False),  # a row is a JSON array: a list, which strict tuples refuse; its items stay strict
]
PathPart = Annotated[str, StrictType()] | Annotated[int, StrictType(), Field(ge=0)]
PathList = Annotated[list[PathPart], StrictType(), Field(min_length=1)]
FieldSet = Annotated[tuple[PathList, Any], Field(strict=False)]


class Size(Strict):
    """What a format-2 baseline declares it holds: the reader's limits follow it."""

    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)]
    values: Annotated[int, Field(ge=0, le=MAX_RUNS * 1000)]
    scenarios: Annotated[int, Field(ge=0, le=MAX_RUNS)]
    fields: Annotated[int, Field(ge=0, le=MAX_RUNS * 100)]


class Layout(Strict):
    """The keys of a run's values: its DOFs (the four per-DOF metrics) and momentum components."""

    dofs: Annotated[list[str], Field(min_length=1)]
    momentum_drift: Annotated[list[str], Field(min_length=1)]


class Provenance2(Strict):
    """A distinct provenance record of format 2 (the scenario hash is the run's scenario's)."""

    spacectl_version: str | None = None
    git_commit: str | None = None
    git_dirty: bool | None = None
    robot_sha256: str | None = None


class Variant(Strict):
    """A scenario of the baseline: its hash, the fields it sets and removes over the base document."""

    sha256: Annotated[str, Field(min_length=1)]
    set: list[FieldSet] = Field(default_factory=list)
    unset: list[PathList] = Field(default_factory=list)


class ScenarioSection(Strict):
    base: dict[str, Any] | None = None
    variants: list[Variant] = Field(default_factory=list)


class Later(Strict):
    """The ``later`` section of a format-2 baseline: the indicators added after the format, a row per run."""

    columns: list[LaterName]
    runs: list[Annotated[list[Values | None], StrictType()] | None]


class BaselineFile(Strict):
    """A format-2 baseline file (see the module docstring)."""

    format: Literal[2]
    size: Size
    why: str
    tolerances: Tolerances = Field(default_factory=Tolerances)
    columns: list[str]
    layouts: list[Layout] = Field(default_factory=list)
    provenance: list[Provenance2] = Field(default_factory=list)
    scenarios: ScenarioSection = Field(default_factory=ScenarioSection)
    runs: Annotated[list[Row], Field(min_length=1)]
    later: Later | None = None

    def semantic_problems(self) -> list[tuple[tuple[Hashable, ...], str]]:
        """Counts as declared; references in range; values as their layout says; tolerances of what exists."""
        problems: list[tuple[tuple[Hashable, ...], str]] = []
        if self.columns != list(COLUMNS):
            problems.append((("columns",), f"must be {list(COLUMNS)}"))
        keys: dict[str, frozenset[str] | None] = {}
        first: dict[str, int] = {}
        values = 0
        for i, row in enumerate(self.runs):
            label, status, _, _, layout, _, _, *metrics = row
            if label in first:
                problems.append((("runs", i, 0), f"run {label} given twice (first in row {first[label]})"))
                continue
            first[label] = i
            problems += _row_problems(self, i, row)
            ok = status == Status.OK and layout is not None and layout < len(self.layouts)
            keys[label] = None
            if ok:
                shape = self.layouts[layout]  # type: ignore[index]
                keys[label] = frozenset(shape.dofs) | frozenset(shape.momentum_drift)
            values += sum(len(v) for v in metrics if v is not None)
        if self.later is not None:
            later_problems, later_values = _later_problems(self)
            problems += later_problems
            values += later_values
        declared = self.size
        counts = {"runs": len(self.runs), "values": values, "scenarios": len(self.scenarios.variants)}
        counts["fields"] = sum(len(v.set) + len(v.unset) for v in self.scenarios.variants)
        for name, count in counts.items():
            if getattr(declared, name) != count:
                problems.append((("size", name), f"declares {getattr(declared, name)}, the file holds {count}"))
        shas = [v.sha256 for v in self.scenarios.variants]
        for i, sha in enumerate(shas):
            if sha in shas[:i]:
                problems.append((("scenarios", "variants", i, "sha256"), "a scenario given twice"))
        problems += [(("tolerances", *loc), m) for loc, m in tolerance_problems(self.tolerances, keys)]
        return problems


def _later_problems(doc: BaselineFile) -> tuple[list[tuple[tuple[Hashable, ...], str]], int]:
    """The ``later`` rows against the runs: one per run, a value list per column (each as long as its run's
    DOFs) for an ok run, null for a diverged one; and how many values they hold."""
    later = doc.later
    assert later is not None
    problems: list[tuple[tuple[Hashable, ...], str]] = []
    if len(set(later.columns)) != len(later.columns):
        problems.append((("later", "columns"), "a column given twice"))
    if len(later.runs) != len(doc.runs):
        problems.append((("later", "runs"), f"has {len(later.runs)} rows for the {len(doc.runs)} runs"))
    values = 0
    for i, (row, values_row) in enumerate(zip(doc.runs, later.runs, strict=False)):
        label, status, _, _, layout, *_ = row
        ok = status == Status.OK and layout is not None and layout < len(doc.layouts)
        if not ok:
            if values_row is not None and any(v is not None for v in values_row):
                problems.append((("later", "runs", i), f"run {label}: a diverged run has no values (null)"))
            continue
        if values_row is None or len(values_row) != len(later.columns):
            got = "null" if values_row is None else len(values_row)
            problems.append((("later", "runs", i), f"run {label}: needs {len(later.columns)} columns (got {got})"))
            continue
        dofs = doc.layouts[layout].dofs  # type: ignore[index]
        for j, (name, v) in enumerate(zip(later.columns, values_row, strict=True)):
            if v is None or len(v) != len(dofs):
                got = "null" if v is None else len(v)
                problems.append((("later", "runs", i, j), f"run {label}: {name} needs {len(dofs)} values (got {got})"))
            else:
                values += len(v)
    return problems, values


def _row_problems(doc: BaselineFile, i: int, row: tuple) -> list[tuple[tuple[Hashable, ...], str]]:
    label, status, at, _, layout, prov, scenario, *metrics = row
    problems: list[tuple[tuple[Hashable, ...], str]] = []
    for column, index, table in ((5, prov, doc.provenance), (6, scenario, doc.scenarios.variants)):
        if index is not None and index >= len(table):
            problems.append(
                (("runs", i, column), f"run {label}: no {COLUMNS[column]} {index} (there are {len(table)})")
            )
    if status == Status.DIVERGED:
        if at is None:
            problems.append((("runs", i, 2), f"run {label}: a diverged run needs its divergence time"))
        for j, values in enumerate(metrics):
            if values is not None:
                problems.append((("runs", i, 7 + j), f"run {label}: a diverged run has no values (null)"))
        return problems
    if at is not None:
        problems.append((("runs", i, 2), f"run {label}: an ok run has no divergence time (null)"))
    if layout is None or layout >= len(doc.layouts):
        return [*problems, (("runs", i, 4), f"run {label}: an ok run needs a layout of the {len(doc.layouts)}")]
    shape = doc.layouts[layout]
    for j, (metric, values) in enumerate(zip(CORE, metrics, strict=True)):
        wanted = shape.momentum_drift if metric == "momentum_drift" else shape.dofs
        if values is None or len(values) != len(wanted):
            got = "null" if values is None else len(values)
            problems.append((("runs", i, 7 + j), f"run {label}: {metric} needs {len(wanted)} values (got {got})"))
    return problems


def byte_limit(size: Size) -> int:
    """The most bytes a baseline of ``size`` may take (generous: spacectl writes about a quarter of it)."""
    total = _FIXED_BYTES + _PER_RUN * size.runs + _PER_VALUE * size.values
    return min(MAX_BYTES, total + _PER_SCENARIO * size.scenarios + _PER_FIELD * size.fields)


_HEAD = re.compile(r'\A\ufeff?\s*\{\s*"format"\s*:\s*2\s*,\s*"size"\s*:\s*(\{[^{}]*\})')


def read_baseline(path: str | os.PathLike[str]) -> Baseline:
    """A baseline file, validated (format 1 or 2); raises :class:`SpacectlFileError` with located problems.

    A format-2 file declares its size first; it may then take up to :func:`byte_limit` bytes. Any other
    file (format 1) is read from at most 1 MiB."""
    shown = os.fspath(path)
    head = read_head(path, HEAD_BYTES).decode("utf-8", errors="replace")
    match = _HEAD.match(head)
    limit = FORMAT1_MAX_BYTES
    if match is None and Path(path).stat().st_size > limit:
        reason = (
            f"file too large (limit {limit >> 20} MiB for a baseline that does not begin with its format 2 and "
            "size, as spacectl baseline writes it)"
        )
        raise SpacectlFileError([Problem(shown, 1, 1, "<root>", reason)])
    if match is not None:
        located_head = JsonLocated(_head_data(match), head)
        size = validate_model(_SizeOnly, located_head, shown).size
        limit = byte_limit(size)
    located = load_json(path, limit)
    data = located.data
    if data.get("format") == 1:
        return _from_format1(validate_model(BaselineV1, located, shown))
    document = validate_model(BaselineFile, located, shown)
    return _from_file(document, located, shown)


class _SizeOnly(Strict):
    format: Literal[2]
    size: Size


def _head_data(match: re.Match[str]) -> dict[str, Any]:
    try:
        return {"format": 2, "size": parse_json(match.group(1)).data}
    except SpacectlFileError:
        return {"format": 2, "size": None}


def baseline_from_document(document: Mapping[str, Any]) -> Baseline:
    """A baseline from its document (format 1 or 2, as :func:`make_baseline` returns or a file holds);
    raises :class:`SpacectlFileError` (located in the JSON text of the document) on any problem."""
    text = dump_baseline(document) if document.get("format") == FORMAT else json.dumps(document, indent=2)
    located = parse_json(text, "<baseline>")
    if document.get("format") == 1:
        return _from_format1(validate_model(BaselineV1, located, "<baseline>"))
    return _from_file(validate_model(BaselineFile, located, "<baseline>"), located, "<baseline>")


def _from_file(doc: BaselineFile, located: JsonLocated, shown: str) -> Baseline:
    bad = [(("scenarios", *loc), m) for loc, m in _non_finite(located.data.get("scenarios"), ())]
    if bad:
        where = located_where(located, shown)
        raise SpacectlFileError([problem_at(where, loc, message) for loc, message in bad])
    provenance = [p.model_dump() for p in doc.provenance]
    variants = doc.scenarios.variants
    runs: dict[str, BaselineRun] = {}
    later = doc.later.runs if doc.later is not None else [None] * len(doc.runs)
    columns = doc.later.columns if doc.later is not None else []
    for (label, status, at, samples, layout, prov, scenario, *metrics), extra in zip(doc.runs, later, strict=True):
        values = None
        if status == Status.OK:
            shape = doc.layouts[layout]  # type: ignore[index]
            values = {
                metric: dict(zip(shape.momentum_drift if metric == "momentum_drift" else shape.dofs, v, strict=True))
                for metric, v in zip(CORE, metrics, strict=True)
            }
            for name, v in zip(columns, extra or [], strict=True):
                values[name] = dict(zip(shape.dofs, v, strict=True))
        sha = None if scenario is None else variants[scenario].sha256
        record = RunProvenance.model_construct(**provenance[prov], scenario_sha256=sha)
        runs[label] = BaselineRun(status, at, samples, values, record)
    scenarios = Scenarios(
        flatten(doc.scenarios.base) if doc.scenarios.base is not None else {},
        {v.sha256: ({tuple(p): value for p, value in v.set}, frozenset(tuple(p) for p in v.unset)) for v in variants},
    )
    return Baseline(doc.why, doc.tolerances, runs, scenarios, FORMAT)


def _non_finite(value: Any, loc: tuple[Hashable, ...]) -> Iterator[tuple[tuple[Hashable, ...], str]]:
    if isinstance(value, float) and not math.isfinite(value):
        yield loc, "must be a finite number (JSON has no NaN or Infinity)"
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from _non_finite(item, (*loc, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _non_finite(item, (*loc, i))


# -- format 1 ---------------------------------------------------------------------------------------------


class BaselineRunV1(Strict):
    """One run of a format-1 baseline."""

    status: Literal["ok", "diverged"]
    diverged_at: Finite | None = None
    samples: Annotated[int, Field(ge=0)]
    metrics: dict[MetricName, dict[str, Finite]] | None
    provenance: RunProvenance = Field(default_factory=RunProvenance)


class BaselineV1(Strict):
    """A format-1 baseline file: its runs by label, each with its values by metric and DOF."""

    format: Literal[1]
    why: str
    tolerances: Tolerances = Field(default_factory=Tolerances)
    runs: dict[RunLabel, BaselineRunV1] = Field(min_length=1)

    def semantic_problems(self) -> list[tuple[tuple[Hashable, ...], str]]:
        """Ok runs have metrics, diverged ones a time; the tolerances name runs and DOFs of the baseline."""
        problems: list[tuple[tuple[Hashable, ...], str]] = []
        keys: dict[str, frozenset[str] | None] = {}
        for label, run in self.runs.items():
            if run.status == Status.OK and run.metrics is None:
                problems.append((("runs", label, "metrics"), "an ok run needs its metrics"))
            if run.status == Status.OK and run.diverged_at is not None:
                problems.append((("runs", label, "diverged_at"), "an ok run has no divergence time (null)"))
            if run.status == Status.DIVERGED and run.diverged_at is None:
                problems.append((("runs", label, "diverged_at"), "a diverged run needs its divergence time"))
            if run.status == Status.DIVERGED and run.metrics is not None:
                problems.append((("runs", label, "metrics"), "a diverged run has no metrics (null)"))
            metrics = run.metrics or {}
            keys[label] = frozenset(k for values in metrics.values() for k in values) if metrics else None
        problems += [(("tolerances", *loc), m) for loc, m in tolerance_problems(self.tolerances, keys)]
        return problems


def _from_format1(doc: BaselineV1) -> Baseline:
    runs = {
        label: BaselineRun(run.status, run.diverged_at, run.samples, run.metrics, run.provenance)
        for label, run in doc.runs.items()
    }
    return Baseline(doc.why, doc.tolerances, runs, Scenarios(), 1)


def write_baseline(path: str | os.PathLike[str], document: Mapping[str, Any]) -> None:
    """Write a baseline document atomically (:func:`dump_baseline`)."""
    from ..files.fileio import write_text_atomic

    write_text_atomic(Path(path), dump_baseline(document))


def run_keys(runs: Sequence[StoredRun]) -> dict[str, frozenset[str] | None]:
    """Each run's DOFs and momentum components by label (None for a diverged run), as tolerances name them."""
    return {run_label(run): _keys(run.metrics) for run in runs}
