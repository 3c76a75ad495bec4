"""The report's tables, as plain data the templates lay out: the Table-4/5-like indicator tables of any
store (one row per scenario and controller, units in the header, three significant digits, the best per
column marked among the runs of one scenario, a diverged run as ``diverged at t = ...``), one table of the
indicators of a sliding-mode study (a column per indicator and unit: its largest value over the DOFs of
that unit, so that a reader sees at a glance which law chatters, spends energy or saturates; the per-DOF
values are ``spacectl compare --metric``'s) and the paper's tables beside ours with the ratio ours / paper.

A table never runs past the page: laid out (:meth:`Table.parts`) by ``spacectl compare``'s rule
(:func:`spacectl.views.compare_text.table_width`, :func:`~spacectl.views.compare_text.split_columns`), it keeps
one row per run while it fits :data:`PAGE_COLUMNS` characters, and otherwise turns to one row per DOF and one
column per run, in as many tables as it takes, each mark kept on its value. Headers and labels may wrap at
their spaces (the HTML lets them), so their widest word counts, a value's whole text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...sim.metrics import indicator, sci
from ...store.runs import StoredRun
from ...store.sweep_summary import SWEPT
from ..compare import METRICS, Comparison, compare, diverged_text, metric_unit, prismatic_dofs, smallest_per_group
from ..compare_text import split_columns, table_width, text_width
from ..paper import TABLE4_RMS_ERROR, TABLE5_RMS_INPUT
from .collect import Collection, ScenarioGroup

__all__ = ["PAGE_COLUMNS", "Cell", "Row", "Table", "beside_paper", "indicator_tables", "ratio_text"]

PAGE_COLUMNS = 140
"""The characters of table text that fit the 1280 px page (0.8 rem type, 0.3 rem padding: about 8.5 px a
character, 3 characters a column for its padding and rule; measured in headless Chromium)."""
NO_VALUES = "—"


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
    turned_label: str = ""  # the header of the first column once turned: what the headers are ("DOF [unit]")
    wrap: bool = False  # a table of text (settings): cells wrap at spaces, labels (paths) at dots; split, never turned

    @property
    def width(self) -> int:
        return len(self.label_headers) + len(self.headers)

    def parts(self, columns: int = PAGE_COLUMNS) -> list[Table]:
        """The table as it is laid out in ``columns`` characters: itself if it fits, else turned (one row per
        header, one column per row, a ``status`` row when a row is a note) and split (titles ``(k/n)``)."""
        words = [_words(h) for h in [*self.label_headers, *self.headers]]
        value = _words if self.wrap else str
        label = (lambda text: _words(text.replace(".", ". "))) if self.wrap else _words  # a path breaks at its dots
        texts = [[*map(label, r.labels), *(value(c.text) for c in r.cells)] for r in self.rows]
        texts = [t + [""] * (len(words) - len(t)) for t in texts]
        if not self.rows or table_width(words, texts) <= columns:
            return [self]
        if self.wrap:
            return self._split(words, texts, columns)
        noted = any(r.note is not None for r in self.rows)
        turned = [_words(" ".join(r.labels)) for r in self.rows]
        values = [r.cells or [Cell(NO_VALUES)] * len(self.headers) for r in self.rows]
        first = max(map(text_width, [*(_words(h) for h in self.headers), _words(self.turned_label)])) + 3
        needs = [
            max(map(text_width, (turned[i], r.note or "", *(c.text for c in values[i])))) + 3
            for i, r in enumerate(self.rows)
        ]
        split = split_columns(first, needs, columns)
        out = []
        for k, part in enumerate(split):
            rows = [Row(["status"], [Cell(self.rows[i].note or "ok") for i in part])] if noted else []
            rows += [Row([h], [values[i][j] for i in part]) for j, h in enumerate(self.headers)]
            headers = ["\n".join(self.rows[i].labels) for i in part]
            title = self.title if len(split) == 1 else f"{self.title} ({k + 1}/{len(split)})"
            anchor = self.anchor if k == 0 else f"{self.anchor}-{k + 1}"
            out.append(Table(title, self.caption, [self.turned_label], headers, rows, anchor, self.turned_label))
        return out

    def _split(self, words: list[str], texts: list[list[str]], columns: int) -> list[Table]:
        """The table split by its value columns, the label columns repeated in each part."""
        n = len(self.label_headers)
        first = table_width(words[:n], [t[:n] for t in texts]) - 1
        needs = [table_width([words[k]], [[t[k]] for t in texts]) - 1 for k in range(n, len(words))]
        split = split_columns(first, needs, columns)
        out = []
        for k, part in enumerate(split):
            rows = [Row(r.labels, [r.cells[j] for j in part if j < len(r.cells)], r.note, r.kind) for r in self.rows]
            title = f"{self.title} ({k + 1}/{len(split)})".strip()
            anchor = self.anchor if k == 0 else f"{self.anchor}-{k + 1}"
            headers = [self.headers[j] for j in part]
            out.append(Table(title, self.caption, self.label_headers, headers, rows, anchor, wrap=True))
        return out


def _words(text: str) -> str:
    """A header or label as it may wrap: one word a line."""
    return "\n".join(text.split()) or " "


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
    for metric in METRICS[:4]:  # Eq. 43 and the error's peak and end, as the paper's Tables 4-5
        for k, (dofs, members) in enumerate(by_dofs.items()):
            c = compare([run for _, run in members], metric)
            labels = {i: [scenario_label(g), run.controller] for i, (g, run) in enumerate(members)}
            robot = f" ({len(dofs)} DOFs: {dofs[0]} ... {dofs[-1]})" if len(by_dofs) > 1 else ""
            tables.append(
                Table(
                    title=f"{c.title}{robot}",
                    caption=f"Units in the headers; bold: the {c.mark_word} per DOF among the runs of one scenario.",
                    label_headers=["scenario", "controller"],
                    headers=[c.header(d) for d in dofs],
                    rows=_rows(c, labels, dofs),
                    anchor=f"table-{metric}-{k}",
                    turned_label="DOF [unit]",
                )
            )
    for k, (dofs, members) in enumerate(by_dofs.items()):
        robot = f" ({len(dofs)} DOFs: {dofs[0]} ... {dofs[-1]})" if len(by_dofs) > 1 else ""
        table = study_table([run for _, run in members], dofs, robot, k, [scenario_label(g) for g, _ in members])
        if table.headers:  # none for runs stored before these indicators
            tables.append(table)
    return tables


def study_table(runs: list[StoredRun], dofs: tuple[str, ...], robot: str, k: int, scenarios: list[str]) -> Table:
    """The indicators of a sliding-mode study of ``runs``: per indicator and unit its max over the DOFs of that
    unit (the DOFs of every unit listed under the table); the smallest per scenario bold, as elsewhere."""
    prismatic = prismatic_dofs(runs)
    columns: list[tuple[str, str, list[str]]] = []  # (indicator, unit, its DOFs)
    for name in SWEPT:
        by_unit: dict[str, list[str]] = {}
        for d in dofs:
            by_unit.setdefault(metric_unit(name, d, prismatic), []).append(d)
        columns += [(name, unit, members) for unit, members in by_unit.items()]
    columns = [c for c in columns if any(r.metrics.get(c[0]) for r in runs)]  # input_tv_cmd: runs with F_cmd
    groups = [(scenarios[i], str(r.provenance.get("scenario_sha256") or "")) for i, r in enumerate(runs)]
    table: list[list[float | None]] = []
    for r in runs:
        ok = r.metrics.get("status") == "ok"
        table.append([_max_of(r.metrics.get(name), members) if ok else None for name, _, members in columns])
    marked = [smallest_per_group([row[j] for row in table], groups) for j in range(len(columns))]
    rows = []
    for i, r in enumerate(runs):
        labels = [scenarios[i], r.controller]
        if r.metrics.get("status") != "ok":
            rows.append(Row(labels, note=diverged_text(r.metrics.get("diverged_at"))))
        else:
            cells = [Cell(NO_VALUES if v is None else sci(v), i in marked[j]) for j, v in enumerate(table[i])]
            rows.append(Row(labels, cells))
    lengths = [d for d in dofs if metric_unit("rms_error", d, prismatic) == "m"]
    turns = [d for d in dofs if d not in lengths]
    where = "; ".join(
        f"{what} {', '.join(members)}" for what, members in (("lengths:", lengths), ("rotations:", turns)) if members
    )
    settings = {(r.metrics.get("chattering_hz"), r.metrics.get("settled_after")) for r in runs} - {(None, None)}
    chosen = "; ".join(f"f_c {hz:g} Hz, settled after {after:g} s" for hz, after in sorted(settings, key=str))
    return Table(
        title=f"Indicators of a sliding-mode study, max over the DOFs{robot}",
        caption=(
            "Each column is the largest value over the DOFs of its unit (the DOFs that are " + where + "; a unit"
            " of 1 or s: every DOF); "
            + "; ".join(f"{n}: {indicator(n).title}" for n in dict.fromkeys(c[0] for c in columns))
            + f". Computed with {chosen or 'the defaults'}. "
            "Bold: the smallest among the runs of one scenario; per DOF: spacectl compare --metric <name>."
        ),
        label_headers=["scenario", "controller"],
        headers=[f"{name} [{unit}]" for name, unit, _ in columns],
        rows=rows,
        anchor=f"table-study-{k}",
        turned_label="indicator [unit]",
    )


def _max_of(values: dict[str, float] | None, dofs: list[str]) -> float | None:
    found = [values[d] for d in dofs if values and d in values]
    return max(found) if found else None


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
        turned_label="DOF [unit]",
    )
