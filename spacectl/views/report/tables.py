"""The report's tables, as plain data the templates lay out: the Table-4/5-like indicator tables of any
store (one row per scenario and controller, units in the header, three significant digits, the best per
column marked among the runs of one scenario, a diverged run as ``diverged at t = ...``) and the paper's
tables beside ours with the ratio ours / paper.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...sim.metrics import sci
from ...store.runs import StoredRun
from ..compare import METRICS, Comparison, compare, diverged_text, metric_unit
from ..paper import TABLE4_RMS_ERROR, TABLE5_RMS_INPUT
from .collect import Collection, ScenarioGroup

__all__ = ["Cell", "Row", "Table", "beside_paper", "indicator_tables", "ratio_text"]


@dataclass(frozen=True)
class Cell:
    text: str
    best: bool = False


@dataclass(frozen=True)
class Row:
    """Label cells, then either value cells or, for a diverged run, one note across the value columns."""

    labels: list[str]
    cells: list[Cell] = field(default_factory=list)
    note: str | None = None
    kind: str = ""  # "", "paper" or "ratio": how the row is styled


@dataclass(frozen=True)
class Table:
    title: str
    caption: str
    label_headers: list[str]
    headers: list[str]
    rows: list[Row]
    anchor: str = ""

    @property
    def width(self) -> int:
        return len(self.label_headers) + len(self.headers)


def ratio_text(ratio: float) -> str:
    return f"{ratio:.3g}"


def scenario_label(group: ScenarioGroup) -> str:
    return group.name if group.paper_case is None and group.diagnostic is None else f"{group.name} (shipped)"


def _rows(c: Comparison, labels: dict[int, list[str]], dofs: tuple[str, ...]) -> list[Row]:
    out = []
    for i, row in enumerate(c.rows):
        if row.values is None:
            out.append(Row(labels[i], note=diverged_text(row.run.metrics.get("diverged_at"))))
        else:
            out.append(Row(labels[i], [Cell(row.cell(d), c.is_best(i, d)) for d in dofs]))
    return out


def indicator_tables(collection: Collection) -> list[Table]:
    """For each indicator, one table per set of DOFs (scenarios of different robots do not share columns)."""
    by_dofs: dict[tuple[str, ...], list[tuple[ScenarioGroup, StoredRun]]] = {}
    for group in collection.groups:
        by_dofs.setdefault(tuple(group.dofs), []).extend((group, run) for run in group.runs)
    tables = []
    for metric in METRICS:
        for k, (dofs, members) in enumerate(by_dofs.items()):
            c = compare([run for _, run in members], metric)
            labels = {i: [scenario_label(g), run.controller] for i, (g, run) in enumerate(members)}
            robot = f" ({len(dofs)} DOFs: {dofs[0]} ... {dofs[-1]})" if len(by_dofs) > 1 else ""
            tables.append(
                Table(
                    title=f"{c.title}{robot}",
                    caption=f"Units in the headers; bold: the {c.mark_word} per DOF among the runs of one scenario.",
                    label_headers=["scenario", "controller"],
                    headers=[f"{d} [{metric_unit(metric, d)}]" for d in dofs],
                    rows=_rows(c, labels, dofs),
                    anchor=f"table-{metric}-{k}",
                )
            )
    return tables


def beside_paper(collection: Collection, metric: str) -> Table | None:
    """Our indicator for the paper's Cases A-C beside the paper's Table 4 (errors) or Table 5 (inputs): for
    every case and controller ours, the paper's and ours / paper."""
    from ..paper import CASE_OF_SCENARIO

    paper = TABLE4_RMS_ERROR if metric == "rms_error" else TABLE5_RMS_INPUT
    rows, dofs = [], None
    for stem, case in CASE_OF_SCENARIO.items():
        group = collection.paper_group(stem)
        if group is None:
            continue
        for run in group.runs:
            theirs = paper.get((case, run.controller))
            if theirs is None:
                continue
            dofs = dofs or group.dofs
            label = [f"{case}", run.controller]
            ours = run.metrics.get(metric)
            if ours is None:
                rows.append(Row([*label, "ours"], note=diverged_text(run.metrics.get("diverged_at"))))
            else:
                rows.append(Row([*label, "ours"], [Cell(sci(ours[d])) for d in dofs]))
            rows.append(Row([*label, "paper"], [Cell(sci(v)) for v in theirs], kind="paper"))
            if ours is not None:
                ratios = [Cell(ratio_text(ours[d] / v)) if v else Cell("") for d, v in zip(dofs, theirs, strict=True)]
                rows.append(Row([*label, "ours / paper"], ratios, kind="ratio"))
    if not rows or dofs is None:
        return None
    which = "Table 4 (RMS tracking error)" if metric == "rms_error" else "Table 5 (RMS input, its legible row)"
    return Table(
        title=f"Ours beside the paper's {which}",
        caption="Three rows per case and controller: ours, the paper's, and the ratio ours / paper.",
        label_headers=["case", "controller", "source"],
        headers=[f"{d} [{metric_unit(metric, d)}]" for d in dofs],
        rows=rows,
        anchor=f"paper-{metric}",
    )
