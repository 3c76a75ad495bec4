"""``spacectl compare``'s output formats of a :class:`~spacectl.views.compare.Comparison`: a terminal table,
Markdown, CSV and JSON.

The terminal table has one row per run while it fits the terminal; when wider, it turns to one row per DOF
and one column per run, in as many tables as it takes to fit (:func:`table_width`, :func:`split_columns`: the
rule the HTML and Markdown reports lay their tables out by too). The smallest value of a DOF among the runs of
one scenario is marked (bold and ``*``; Markdown: bold). CSV and JSON carry the exact numbers of
``metrics.json``.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..sim.result import Status
from .compare import Comparison, Row

if TYPE_CHECKING:
    from rich.console import Console

    from ..store.runs import StoredRun

__all__ = [
    "render_csv",
    "render_json",
    "render_markdown",
    "render_terminal",
    "split_columns",
    "table_width",
    "text_width",
]

_FIXED = ("scenario", "controller", "status")
_NO_VALUES = "—"
_MARK = "*"


def _ratio_text(r: float | None) -> str:
    return "n/a" if r is None else f"{r:.3g}"


def _value_cells(c: Comparison, i: int, row: Row, mark: Callable[[str], str]) -> list[str]:
    if row.values is None:
        return [_NO_VALUES] * len(c.dofs)
    return [mark(row.cell(d)) if c.is_best(i, d) else row.cell(d) for d in c.dofs]


def _ratio_cells(c: Comparison, row: Row) -> list[str]:
    if row.ratios is None:
        return [_NO_VALUES] * len(c.dofs)
    return [_ratio_text(row.ratios[d]) if d in row.ratios else "" for d in c.dofs]


def _legend(c: Comparison, marker: str) -> str:
    return f"{marker} {c.mark_word} per DOF among the runs of one scenario"


# -- terminal -------------------------------------------------------------------------------------------


def text_width(text: str) -> int:
    """The width of a cell's text: its longest line."""
    return max(len(line) for line in text.split("\n"))


def table_width(headers: list[str], rows: list[list[str]]) -> int:
    """The width rich's default box table needs: the widest cell of each column plus 3 (padding, rule)."""
    widths = [max([text_width(h), *(text_width(r[k]) for r in rows)]) for k, h in enumerate(headers)]
    return sum(w + 3 for w in widths) + 1


def split_columns(first: int, needs: list[int], width: int) -> list[list[int]]:
    """The columns (by index, each ``needs[k]`` wide) of each table when they are shared out, in order, among
    as few tables as fit in ``width`` beside a first column ``first`` wide that each table repeats."""
    parts: list[list[int]] = []
    used = first + 1
    for k, need in enumerate(needs):
        if not parts or (parts[-1] and used + need > width):
            parts.append([])
            used = first + 1
        parts[-1].append(k)
        used += need
    return parts


def _grids(c: Comparison, title: str, cells: list[list[str]], width: int) -> list[tuple[str, list[str], list]]:
    """(title, headers, rows) of the tables to print: one per run if it fits ``width``, else transposed."""
    headers = [*_FIXED, *(c.header(d) for d in c.dofs)]
    rows = [[r.run.scenario, r.run.controller, r.status_text(), *cells[i]] for i, r in enumerate(c.rows)]
    if table_width(headers, rows) <= width:
        return [(title, headers, rows)]
    first = max([len("DOF [unit]"), *(len(c.header(d)) for d in c.dofs)]) + 3
    columns = []  # (header, status, values) per run
    for i, r in enumerate(c.rows):
        status = Status.OK.value if r.values is not None else r.status_text().replace(" at ", "\nat ", 1)
        columns.append((f"{r.run.scenario}\n{r.run.controller}", status, cells[i]))
    needs = [max(text_width(text) for text in (col[0], col[1], *col[2])) + 3 for col in columns]
    grids = [[columns[k] for k in part] for part in split_columns(first, needs, width)]
    out = []
    for k, part in enumerate(grids):
        part_title = title if len(grids) == 1 else f"{title}  ({k + 1}/{len(grids)})"
        body = [["status", *(col[1] for col in part)]]
        body += [[c.header(d), *(col[2][j] for col in part)] for j, d in enumerate(c.dofs)]
        out.append((part_title, ["DOF [unit]", *(col[0] for col in part)], body))
    return out


def _print_grids(grids: list[tuple[str, list[str], list]], console: Console) -> None:
    """Print the tables; text is never read as rich markup (``[m]`` is a unit), marked values are bold."""
    from rich.table import Table
    from rich.text import Text

    def text(cell: str) -> Text:
        return Text(cell, style="bold" if cell.endswith(_MARK) else "")

    for title, headers, rows in grids:
        table = Table(title=Text(title), title_justify="left")
        for k, header in enumerate(headers):
            table.add_column(Text(header), justify="left" if k == 0 else "right", no_wrap=True)
        for row in rows:
            table.add_row(*map(text, row))
        console.print(table)


def render_terminal(c: Comparison, console: Console) -> None:
    """Print the comparison as rich tables no wider than the console."""
    cells = [_value_cells(c, i, r, lambda s: f"{s}{_MARK}") for i, r in enumerate(c.rows)]
    _print_grids(_grids(c, f"{c.title}  ({_legend(c, _MARK)})", cells, console.width), console)
    if c.reference is not None:
        ratios = [_ratio_cells(c, r) for r in c.rows]
        title = f"{c.metric} / {c.reference.scenario}/{c.reference.controller}"
        _print_grids(_grids(c, title, ratios, console.width), console)


# -- markdown, csv, json --------------------------------------------------------------------------------


def _markdown_grid(c: Comparison, lines: list[list[str]]) -> str:
    head = [*_FIXED, *(c.header(d) for d in c.dofs)]
    rule = ["---", "---", "---", *(["---:"] * len(c.dofs))]
    return "\n".join("| " + " | ".join(cells) + " |" for cells in [head, rule, *lines])


def render_markdown(c: Comparison) -> str:
    rows = [
        [r.run.scenario, r.run.controller, r.status_text(), *_value_cells(c, i, r, lambda s: f"**{s}**")]
        for i, r in enumerate(c.rows)
    ]
    text = f"{c.title} ({_legend(c, 'bold:')})\n\n{_markdown_grid(c, rows)}\n"
    if c.reference is not None:
        ratios = [[r.run.scenario, r.run.controller, r.status_text(), *_ratio_cells(c, r)] for r in c.rows]
        text += f"\n{c.metric} / {c.reference.scenario}/{c.reference.controller}\n\n{_markdown_grid(c, ratios)}\n"
    return text


def render_csv(c: Comparison) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    ratio_head = [f"ratio.{d}" for d in c.dofs] if c.reference is not None else []
    writer.writerow([*_FIXED, "diverged_at", *c.dofs, *ratio_head])
    for row in c.rows:
        values = row.values or {}
        diverged_at = row.run.metrics["diverged_at"]
        diverged_at = "" if diverged_at is None else repr(diverged_at)
        cells = [repr(values[d]) if d in values else "" for d in c.dofs]
        if c.reference is not None:
            ratios = row.ratios or {}
            cells += ["" if ratios.get(d) is None else repr(ratios[d]) for d in c.dofs]
        writer.writerow([row.run.scenario, row.run.controller, row.run.status, diverged_at, *cells])
    return out.getvalue()


def render_json(c: Comparison) -> str:
    def ident(stored: StoredRun) -> dict[str, Any]:
        return {"scenario": stored.scenario, "controller": stored.controller, "path": str(stored.path)}

    doc = {
        "metric": c.metric,
        "dofs": c.dofs,
        "reference": ident(c.reference) if c.reference is not None else None,
        "runs": [
            {
                **ident(row.run),
                "status": row.run.status,
                "diverged_at": row.run.metrics["diverged_at"],
                "values": row.values,
                **({"ratio": row.ratios} if c.reference is not None else {}),
            }
            for row in c.rows
        ],
        c.mark_word: c.best_labels(),
        **({"units": c.units} if c.units is not None else {}),  # a law signal's unit per DOF
    }
    return json.dumps(doc, indent=2, allow_nan=False)  # strict JSON: the store holds finite numbers only
