"""Per-DOF comparison of stored runs: one row per run, one column per DOF, of one indicator of
``metrics.json`` (RMS error and input of Eq. 43, peak and final error, and the indicators of a sliding-mode
study: :data:`spacectl.sim.metrics.INDICATORS`), or the RMS of a law's signal ``sig.<name>`` over its stored
time series (the runs whose law wrote it).

Used by ``spacectl compare`` (text formats in :mod:`spacectl.views.compare_text`) and by the report. The
smallest value of each DOF column is marked only among the runs of the same scenario (same name and same
scenario hash): comparing controllers is meaningful, comparing scenarios is not. A column of a scenario is
marked only when two or more of its runs have a value in it. For an error the smallest is the best; for an
input (its RMS, peak, energy, chattering, time at saturation) it is only the smallest
(:attr:`Comparison.mark_word`). A run stored before an indicator existed shows ``not stored`` for it.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass

from ..model.coordinates import dof_units, joint_of
from ..sim.metrics import INDICATORS, indicator, rms, sci
from ..sim.result import SIGNAL_PREFIX, Status
from ..store.runs import StoredRun

__all__ = [
    "METRICS",
    "Comparison",
    "NoSignalError",
    "Row",
    "compare",
    "diverged_text",
    "metric_unit",
    "scenario_key",
    "signal_rms",
]

METRICS = tuple(i.name for i in INDICATORS)
TITLES = {i.name: i.title for i in INDICATORS}


def metric_unit(metric: str, dof: str, prismatic: Collection[str] = ()) -> str:
    """The unit of an indicator of a DOF: m or rad for the errors, N or N m for the input, and so on
    (:meth:`~spacectl.sim.metrics.Indicator.unit`; ``prismatic``: the robot's prismatic DOFs, as a run's
    metrics name them)."""
    position, _, _ = dof_units(dof, joint_of(dof, prismatic))
    return indicator(metric).unit(linear=position == "m")


def prismatic_dofs(runs: Iterable[StoredRun]) -> set[str]:
    """The prismatic DOFs of stored runs (their metrics name them; a run without the field has none)."""
    return {d for run in runs for d in run.metrics.get("prismatic", ())}


def diverged_text(t: float | None) -> str:
    """How a diverged run is shown in place of numbers."""
    return "diverged" if t is None else f"diverged at t = {t:.4g} s"


def scenario_key(run: StoredRun) -> tuple[str, str]:
    """Which scenario a run belongs to: its name and the hash of its resolved scenario (provenance)."""
    return run.scenario, str(run.provenance.get("scenario_sha256") or "")


@dataclass(frozen=True)
class Row:
    """One run's values of the indicator (None: diverged) and, with a reference, run / reference per DOF."""

    run: StoredRun
    values: dict[str, float] | None
    ratios: dict[str, float | None] | None

    @property
    def label(self) -> str:
        return f"{self.run.scenario}/{self.run.controller}"

    def status_text(self) -> str:
        if self.values is not None:
            return Status.OK.value
        if self.run.metrics.get("status") == Status.OK:
            return "not stored"  # an ok run stored before the indicator, or without what it needs (F_cmd)
        return diverged_text(self.run.metrics.get("diverged_at"))

    def cell(self, dof: str) -> str:
        """The value of a DOF, three significant digits; empty when the run has no such DOF."""
        if self.values is None or dof not in self.values:
            return ""
        return sci(self.values[dof])


@dataclass(frozen=True)
class Comparison:
    metric: str
    dofs: list[str]
    rows: list[Row]
    reference: StoredRun | None
    best: dict[str, set[int]]  # DOF -> indices of the rows holding the smallest value within their scenario
    units: dict[str, str] | None = None  # a signal's unit per DOF (column); None: the indicator's own

    def is_best(self, i: int, dof: str) -> bool:
        return i in self.best.get(dof, set())

    @property
    def mark_word(self) -> str:
        """ "best" for an error, "smallest" for an input (a smaller input is not better by itself)."""
        if self.units is not None:  # a law's signal
            return "smallest"
        return "best" if indicator(self.metric).kind == "position" else "smallest"

    @property
    def title(self) -> str:
        if self.units is not None:
            return f"RMS of the law signal {self.metric.removeprefix(SIGNAL_PREFIX)} over the stored samples"
        return TITLES.get(self.metric, self.metric)

    def header(self, dof: str) -> str:
        """A DOF's column header with its unit: ``base_x [m]``."""
        if self.units is not None:
            return f"{dof} [{self.units.get(dof, '')}]"
        return f"{dof} [{metric_unit(self.metric, dof, prismatic_dofs(r.run for r in self.rows))}]"

    def best_labels(self) -> dict[str, list[str]]:
        return {dof: [self.rows[i].label for i in sorted(rows)] for dof, rows in self.best.items()}


def _ratio(value: float | None, ref: float | None) -> float | None:
    if value is None or ref is None or ref == 0.0:
        return None
    ratio = value / ref
    return ratio if math.isfinite(ratio) else None  # 1e300 / 1e-300: no number to show


def smallest_per_group(values: Sequence[float | None], groups: Sequence[object]) -> set[int]:
    """Indices of the smallest value of each group that has two or more values."""
    by_group: dict[object, dict[int, float]] = {}
    for i, (value, group) in enumerate(zip(values, groups, strict=True)):
        if value is not None:
            by_group.setdefault(group, {})[i] = value
    marked: set[int] = set()
    for column in by_group.values():
        if len(column) >= 2:
            smallest = min(column.values())
            marked |= {i for i, v in column.items() if v == smallest}
    return marked


class NoSignalError(ValueError):
    """A signal to compare that no run (or the reference) has."""


def signal_rms(run: StoredRun, metric: str) -> tuple[dict[str, float], dict[str, str]] | None:
    """The RMS (Eq. 43's sqrt(1/N sum x^2)) over a stored run's time series of each column of the signal
    ``sig.<name>`` (per DOF: ``{dof: value}``; a scalar: ``{"value": value}``), and each column's unit;
    None for a run whose law did not write it or that was stored without its time series."""
    if run.metrics.get("samples") is None or run.status != Status.OK:
        return None
    from ..store.runs import MetricsOnlyError

    try:
        frame = run.timeseries()
    except MetricsOnlyError:
        return None
    units = frame.attrs["spacectl"]["units"]
    if metric in frame.columns:
        return {"value": float(rms(frame[metric].to_numpy()))}, {"value": units[metric]}
    columns = [c for c in frame.columns if c.startswith(f"{metric}.")]
    if not columns:
        return None
    found = {c.removeprefix(f"{metric}."): float(rms(frame[c].to_numpy())) for c in columns}
    return found, {c.removeprefix(f"{metric}."): units[c] for c in columns}


def _signal_rows(runs: Sequence[StoredRun], metric: str) -> tuple[list[tuple[StoredRun, dict | None]], dict]:
    """The runs that have signal ``metric`` (a diverged one with no values) and its unit per column."""
    found, units = [], {}
    for stored in runs:
        if stored.status != Status.OK:
            found.append((stored, None))
            continue
        values = signal_rms(stored, metric)
        if values is not None:
            found.append((stored, values[0]))
            units.update(values[1])
    if not any(values for _, values in found):
        raise NoSignalError(f"no run has the law signal {metric.removeprefix(SIGNAL_PREFIX)!r} ({metric}.<dof>)")
    return found, units


def compare(runs: Sequence[StoredRun], metric: str, reference: StoredRun | None = None) -> Comparison:
    """The comparison of ``runs`` (in their order) on ``metric``, optionally relative to ``reference``;
    ``sig.<name>``: the RMS of a law signal, over the runs that have it (:func:`signal_rms`)."""
    units = None
    if metric.startswith(SIGNAL_PREFIX):
        found, units = _signal_rows(runs, metric)
        ref_found = signal_rms(reference, metric) if reference is not None else None
        if reference is not None and ref_found is None:
            raise NoSignalError(f"the reference has no law signal {metric.removeprefix(SIGNAL_PREFIX)!r}")
        ref_values = ref_found[0] if ref_found is not None else None
    else:
        found = [(stored, stored.metrics.get(metric)) for stored in runs]
        ref_values = reference.metrics[metric] if reference is not None else None
    dofs: dict[str, None] = {}
    rows = []
    for stored, values in found:
        dofs.update(dict.fromkeys(values or {}))
        ratios = None
        if ref_values is not None and values is not None:
            ratios = {d: _ratio(values.get(d), ref_values.get(d)) for d in values}
        rows.append(Row(stored, values, ratios))
    groups = [scenario_key(row.run) for row in rows]
    best: dict[str, set[int]] = {}
    for dof in dofs:
        column = [row.values.get(dof) if row.values else None for row in rows]
        marked = smallest_per_group(column, groups)
        if marked:
            best[dof] = marked
    return Comparison(metric, list(dofs), rows, reference, best, units)
