"""The report of a sweep store: what was swept, the spread of the RMS errors, divergences and failures.

Figures (:mod:`spacectl.views.report.figures`' matplotlib style, SVG): box plots of the RMS error (Eq. 43) of each
DOF per controller; the max RMS error over the DOFs against each swept parameter, per controller, the median
as a line and the 25-75 % band as its spread (a grid axis: at each value; a drawn axis: in bins of equal
counts); the divergence and failure rates per controller. Laid out by the templates ``sweep.html.j2`` and
``sweep.md.j2`` with the paper report's table and figure macros and style (:mod:`spacectl.views.report.render`):
one self-contained HTML file (inline SVG) or Markdown with the SVGs in a sibling folder ``<name>_figures/``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..._version import __version__
from ...model.coordinates import dof_units
from ...sim.metrics import sci
from ...sim.result import Status
from ...store.sweep import read_manifest
from ...store.sweep_summary import CONTROLLER_COLUMNS, controller_table, summary_frame
from .figures import Figure, pyplot, to_svg
from .render import write_pages
from .tables import Cell, Row, Table

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BrokenSweepError", "write_report"]


class BrokenSweepError(ValueError):
    """The sweep store has broken run directories; ``broken``: one located line each."""

    def __init__(self, broken: list[str]) -> None:
        self.broken = broken
        super().__init__("\n".join(broken))


_TABLE_HEAD = list(CONTROLLER_COLUMNS)


def _table(header: list[str], rows: list[list[str]], labels: int, anchor: str) -> Table:
    """A table of the report's kind (:class:`spacectl.views.report.tables.Table`): the first ``labels`` columns
    name the row, the others hold its values."""
    body = [Row(labels=r[:labels], cells=[Cell(c) for c in r[labels:]]) for r in rows]
    return Table("", "", header[:labels], header[labels:], body, anchor)


Block = str | Figure | Table  # a paragraph, a figure or a table


def _box_figure(frame: pd.DataFrame, controllers: list[str]) -> Figure | None:
    dofs = [c.removeprefix("rms_error.") for c in frame.columns if c.startswith("rms_error.")]
    ok = frame[frame["status"] == Status.OK]
    if not dofs or ok.empty:
        return None
    plt = pyplot()
    cols = min(3, len(dofs))
    rows = -(-len(dofs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.6 * rows), squeeze=False)
    for ax, dof in zip(axes.flat, dofs, strict=False):
        data = [
            ok.loc[ok["controller"] == c, f"rms_error.{dof}"].dropna().astype(float).to_numpy() for c in controllers
        ]
        ax.boxplot(data, tick_labels=controllers, showfliers=True)
        ax.set_yscale("log")
        ax.set_title(f"{dof} ({dof_units(dof)[0]})", fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(dofs) :]:
        ax.set_visible(False)
    fig.suptitle("RMS error per DOF (Eq. 43), ok runs", fontsize=10)
    fig.tight_layout()
    caption = "RMS tracking error of each DOF per controller over the sweep's ok runs (box: 25-75 %, line: median)."
    return Figure("rms_box", caption, to_svg(fig))


def _groups(x: pd.Series, numeric: bool, grid: bool) -> list[tuple[Any, Any]]:
    """(position, index of the rows in it) for each value of a grid axis or each bin of a drawn one."""
    import numpy as np

    if grid or not numeric or x.nunique() <= 8:
        return [(v, x.index[x == v]) for v in sorted(x.unique(), key=lambda v: (str(type(v)), v))]
    edges = np.unique(np.quantile(x.astype(float), np.linspace(0, 1, min(10, max(2, len(x) // 10)) + 1)))
    bins = np.clip(np.searchsorted(edges, x.astype(float), side="right") - 1, 0, len(edges) - 2)
    return [(float(x[bins == b].median()), x.index[bins == b]) for b in range(len(edges) - 1) if (bins == b).any()]


def _axis_figure(frame: pd.DataFrame, axis: str, grid: bool, controllers: list[str], i: int) -> Figure | None:
    ok = frame[frame["status"] == Status.OK]
    if ok.empty:
        return None
    plt = pyplot()
    numeric = frame[axis].map(lambda v: isinstance(v, int | float)).all()
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    labels: list[Any] = []
    for c in controllers:
        runs = ok[ok["controller"] == c]
        if runs.empty:
            continue
        xs, med, lo, hi = [], [], [], []
        for pos, idx in _groups(runs[axis], bool(numeric), grid):
            y = runs.loc[idx, "max_rms_error"].astype(float)
            if numeric:
                xs.append(pos)
            else:
                labels = labels or [p for p, _ in _groups(ok[axis], False, True)]
                xs.append(labels.index(pos))
            med.append(y.median())
            lo.append(y.quantile(0.25))
            hi.append(y.quantile(0.75))
        (line,) = ax.plot(xs, med, marker="o", markersize=3, label=c)
        ax.fill_between(xs, lo, hi, alpha=0.2, color=line.get_color())
    if not numeric:
        ax.set_xticks(range(len(labels)), [str(v) for v in labels], rotation=30, fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel(axis)
    ax.set_ylabel("max RMS error over the DOFs")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    how = "at each grid value" if grid else "in bins of equal counts (x: the bin's median)"
    caption = f"Max RMS error against {axis}: median per controller {how}, band 25-75 %."
    return Figure(f"rms_vs_{i}", caption, to_svg(fig))


def _rate_figure(frame: pd.DataFrame, controllers: list[str]) -> Figure:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 3.0))
    runs = frame.groupby("controller")["status"]
    diverged = [float((runs.get_group(c) == Status.DIVERGED).mean()) for c in controllers]
    failed = [float((runs.get_group(c) == Status.ERROR).mean()) for c in controllers]
    ax.bar(controllers, diverged, label="diverged")
    ax.bar(controllers, failed, bottom=diverged, label="failed (not stored)")
    top = max(0.05, max(d + f for d, f in zip(diverged, failed, strict=True)) * 1.2)
    ax.set_ylim(0, top)
    for i, c in enumerate(controllers):  # the counts, so that an empty chart reads as "none" at a glance
        n = len(runs.get_group(c))
        text = f"{round(diverged[i] * n)} diverged, {round(failed[i] * n)} failed\nof {n}"
        ax.text(i, diverged[i] + failed[i] + 0.02 * top, text, ha="center", va="bottom", fontsize=7)
    ax.set_ylabel("fraction of runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return Figure("failure_rate", "Divergence and failure rate per controller.", to_svg(fig))


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and value != value):
        return ""
    return sci(value) if isinstance(value, float) else str(value)


def _axes_text(man: dict[str, Any]) -> list[str]:
    lines = []
    for path, values in man["grid"].items():
        lines.append(f"grid {path}: {', '.join(map(str, values))}")
    for path, dist in man["draws"].items():
        (kind, params), *_ = dist.items()
        lines.append(f"draws {path}: {kind} {params}")
    return lines


def _blocks(root: Path, frame: pd.DataFrame) -> list[Block]:
    man = read_manifest(root)
    controllers = list(man["controllers"])
    per = controller_table(frame)
    n = len(man["samples"])
    blocks: list[Block] = [
        f"Sweep {man['name']}: {man['description']}".rstrip(": "),
        f"Base scenario {Path(man['scenario']).name}, {n} samples x {len(controllers)} controllers "
        f"({', '.join(controllers)}), seed {man['seed']}, store: {man['store']}. Axes: {'; '.join(_axes_text(man))}.",
        "Max RMS error: the largest RMS tracking error (Eq. 43) over the DOFs (m or rad), over the ok runs.",
        _table(_TABLE_HEAD, [[_cell(r[h]) for h in _TABLE_HEAD] for r in per.to_dict("records")], 1, "controllers"),
    ]
    for fig in (_box_figure(frame, controllers),):
        if fig is not None:
            blocks.append(fig)
    for i, axis in enumerate(frame.attrs["axes"]):
        fig = _axis_figure(frame, axis, axis in man["grid"], controllers, i)
        if fig is not None:
            blocks.append(fig)
    blocks.append(_rate_figure(frame, controllers))
    bad = frame[frame["status"].isin([Status.DIVERGED.value, Status.ERROR.value, Status.CORRUPT.value])]
    if not bad.empty:
        rows = [
            [
                r["sample"],
                r["controller"],
                r["status"],
                "" if r["diverged_at"] is None else f"{r['diverged_at']:g} s",
                r["error"] if r["status"] == Status.CORRUPT else "",
            ]
            for r in bad.to_dict("records")
        ]
        head = ["sample", "controller", "status", "diverged at", "why (corrupt)"]
        blocks += ["Runs that diverged, failed or are corrupt (not counted):", _table(head, rows, 2, "not-counted")]
    return blocks


def write_report(
    root: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    skip_broken: bool = False,
    skipped: Callable[[str], None] = lambda _line: None,
) -> list[Path]:
    """Write the report to ``out``: ``.html``: one self-contained file; otherwise Markdown, figures in
    ``<out stem>_figures/``. Returns the files written (each atomically). Corrupt run directories raise
    :class:`BrokenSweepError` before anything is written, unless ``skip_broken`` (then ``skipped`` is told
    each, and the report lists them)."""
    out = Path(out)
    frame = summary_frame(Path(root))
    broken = [str(e) for e in frame.loc[frame["status"] == Status.CORRUPT, "error"]]
    if broken and not skip_broken:
        raise BrokenSweepError(broken)
    for line in broken:
        skipped(line)
    blocks = _blocks(Path(root), frame)
    title, *rest = blocks
    context = {"title": title, "blocks": rest, "figures": [b for b in rest if isinstance(b, Figure)]}
    kind = "html" if out.suffix.lower() in (".html", ".htm") else "md"
    page, *figures = write_pages(out, kind, {**context, "version": __version__}, page="sweep")
    return [*figures, page]
