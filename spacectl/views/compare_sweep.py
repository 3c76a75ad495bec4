"""``spacectl compare`` of a sweep store: the spread of an indicator per controller, not a table per sample.

For each controller, over the sweep's runs: how many there are and what became of them (ok, diverged,
failed, missing, corrupt), then over the ok runs the indicator's largest value over the DOFs (``max_<metric>``
of the sweep's table, :mod:`spacectl.store.sweep_summary`: for ``rms_error`` the largest RMS tracking error
of Eq. 43) as its median, its 5, 25, 75 and 95 % quantiles (linear interpolation, as pandas' ``quantile``),
its least and its worst value, and the worst run's sample with its swept values. Reads only the columns it
needs of the sweep's dataset (:mod:`spacectl.store.sweep_table`), so a sweep of 100,000 runs takes seconds.
Output: a terminal table, Markdown, CSV (a row per controller, the worst sample's values as columns) or JSON.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..model.coordinates import dof_units, joint_of
from ..sim.metrics import indicator, sci
from ..sim.result import Status
from ..store.sweep_summary import status_counts, summary_frame
from ..store.sweep_table import column_units, has_table

if TYPE_CHECKING:
    from rich.console import Console

__all__ = [
    "QUANTILES",
    "ControllerSpread",
    "SweepComparison",
    "compare_sweep",
    "sweep_csv",
    "sweep_json",
    "sweep_markdown",
    "sweep_terminal",
]

QUANTILES = (0.05, 0.25, 0.75, 0.95)
"""The quantiles shown beside the median (as ``p5``, ``p25``, ``p75``, ``p95``)."""
COUNTS = ("runs", "ok", "diverged", "failed", "missing", "corrupt")
SPREAD = ("median", *(f"p{round(100 * q)}" for q in QUANTILES), "min", "worst")


@dataclass(frozen=True)
class ControllerSpread:
    """One controller's runs: the counts by status, the spread of the indicator over its ok runs, the worst."""

    controller: str
    counts: dict[str, int]
    spread: dict[str, float | None]
    worst_sample: str | None = None
    worst_values: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepComparison:
    """The sweep's spread of ``metric`` per controller; ``damaged``: parts of its dataset, or run folders,
    that cannot be read (one located line each; their runs show as missing or corrupt)."""

    name: str
    metric: str
    unit: str
    axes: list[str]
    rows: list[ControllerSpread]
    damaged: list[str]

    @property
    def column(self) -> str:
        return f"max_{self.metric}"

    @property
    def title(self) -> str:
        return f"sweep {self.name}: max {self.metric} over the DOFs [{self.unit}], over the ok runs"


def compare_sweep(root: str | os.PathLike[str], metric: str = "rms_error") -> SweepComparison:
    """The spread of ``metric`` (an indicator of :data:`spacectl.sim.metrics.INDICATORS`) per controller."""
    column = f"max_{metric}"
    table = has_table(root)
    frame = summary_frame(Path(root), columns=[column] if table else None)
    unit = column_units(root).get(column) if table else None
    if unit is None:  # a store written before its dataset: from the DOFs of its runs' columns
        prismatic = frozenset(frame.attrs.get("prismatic", []))
        dofs = [c.partition(".")[2] for c in frame.columns if c.startswith(f"{metric}.")]
        found = {indicator(metric).unit(dof_units(d, joint_of(d, prismatic))[0] == "m"): None for d in dofs}
        unit = " or ".join(sorted(found, key=lambda u: (len(u), u))) or indicator(metric).unit(False)
    axes = list(frame.attrs["axes"])
    if column not in frame:
        frame[column] = None
    status = frame["status"]
    rows = []
    for controller, runs in frame.groupby("controller", sort=False):
        s = status[runs.index]
        counts = status_counts(s)
        ok = runs.loc[(s == Status.OK) & runs[column].notna(), column].astype(float)
        spread: dict[str, float | None] = dict.fromkeys(SPREAD)
        worst_sample, worst_values = None, {}
        if len(ok):
            spread["median"] = float(ok.median())
            for q, name in zip(QUANTILES, SPREAD[1:5], strict=True):
                spread[name] = float(ok.quantile(q))
            spread["min"], spread["worst"] = float(ok.min()), float(ok.max())
            at = ok.idxmax()
            worst_sample = str(runs.at[at, "sample"])
            worst_values = {a: _plain(runs.at[at, a]) for a in axes}
        rows.append(ControllerSpread(str(controller), counts, spread, worst_sample, worst_values))
    damaged = [*frame.attrs.get("damaged_parts", []), *frame.loc[status == Status.CORRUPT, "error"].astype(str)]
    return SweepComparison(str(frame.attrs["name"]), metric, unit, axes, rows, damaged)


def _plain(value: Any) -> Any:
    """A cell as a plain Python value (a numpy float as a float; JSON text as what it says)."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, str):
        try:
            return json.loads(value)
        except ValueError:
            return value
    return value


def _number(value: float | None) -> str:
    return "" if value is None or (isinstance(value, float) and math.isnan(value)) else sci(value)


def _value_text(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else json.dumps(value)


def _worst_text(row: ControllerSpread) -> str:
    if row.worst_sample is None:
        return ""
    values = ", ".join(f"{axis}={_value_text(v)}" for axis, v in row.worst_values.items())
    return f"{row.worst_sample} ({values})" if values else row.worst_sample


def _cells(row: ControllerSpread) -> list[str]:
    return [row.controller, *(str(row.counts[c]) for c in COUNTS), *(_number(row.spread[s]) for s in SPREAD)]


def sweep_terminal(c: SweepComparison, console: Console) -> None:
    """Two rich tables: the counts and spread per controller, then each controller's worst sample."""
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(c.title), title_justify="left")
    for name in ("controller", *COUNTS, *SPREAD):
        table.add_column(name, justify="left" if name == "controller" else "right")
    for row in c.rows:
        table.add_row(*_cells(row))
    console.print(table)
    worst = Table(title=f"the worst ok run of each controller (largest max {c.metric})", title_justify="left")
    for name in ("controller", "sample", "worst", *c.axes):
        worst.add_column(name, justify="right" if name not in ("controller", "sample") else "left")
    for row in c.rows:
        if row.worst_sample is not None:
            values = [_value_text(row.worst_values[a]) for a in c.axes]
            worst.add_row(row.controller, row.worst_sample, _number(row.spread["worst"]), *values)
    console.print(worst)


def sweep_markdown(c: SweepComparison) -> str:
    head = ["controller", *COUNTS, *SPREAD, "worst sample"]
    rule = ["---", *(["---:"] * (len(COUNTS) + len(SPREAD))), "---"]
    lines = [head, rule, *([*_cells(r), _worst_text(r)] for r in c.rows)]
    table = "\n".join("| " + " | ".join(cells) + " |" for cells in lines)
    return f"{c.title}\n\n{table}\n"


def sweep_csv(c: SweepComparison) -> str:
    """A row per controller; the numbers exact (repr), the worst sample's swept values as columns."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["controller", *COUNTS, *SPREAD, "worst_sample", *c.axes])
    for r in c.rows:
        spread = ["" if r.spread[s] is None else repr(r.spread[s]) for s in SPREAD]
        values = [
            "" if r.worst_sample is None else _value_text(r.worst_values[a]) if not isinstance(
                r.worst_values[a], float) else repr(r.worst_values[a]) for a in c.axes
        ]  # fmt: skip
        writer.writerow([r.controller, *(r.counts[k] for k in COUNTS), *spread, r.worst_sample or "", *values])
    return out.getvalue()


def sweep_json(c: SweepComparison) -> str:
    doc = {
        "sweep": c.name,
        "metric": c.metric,
        "column": c.column,
        "unit": c.unit,
        "quantiles": list(QUANTILES),
        "controllers": [
            {
                "controller": r.controller,
                **r.counts,
                **r.spread,
                "worst_sample": r.worst_sample,
                "worst_values": r.worst_values if r.worst_sample is not None else None,
            }
            for r in c.rows
        ],
        "damaged": c.damaged,
    }
    return json.dumps(doc, indent=2, allow_nan=False)
