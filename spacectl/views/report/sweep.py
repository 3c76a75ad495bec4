"""The report of a sweep store: what was swept, the spread of the RMS errors, divergences and failures.

Figures (:mod:`spacectl.views.report.figures`' matplotlib style, SVG): box plots of the RMS error (Eq. 43) of each
DOF per controller; the max RMS error over the DOFs against each swept parameter, per controller, the median
as a line and the 25-75 % band as its spread (a grid axis: at each value; a drawn axis: in bins of equal
counts); the same for each indicator of a sliding-mode study (its max over the DOFs: settled RMS error,
peak input, control energy, chattering, time at saturation; linear axes where a value is 0); the
divergence and failure rates per controller. Laid out by the templates ``sweep.html.j2`` and
``sweep.md.j2`` with the paper report's table and figure macros and style (:mod:`spacectl.views.report.render`):
one self-contained HTML file (inline SVG) or Markdown with the SVGs in a sibling folder ``<name>_figures/``.

It reads only the dataset's columns it draws on (:data:`REPORTED`, each DOF's RMS error), computes every
statistic from them in numpy, and draws what does not grow with the runs (a box plot's outliers thinned to
what the eye can tell apart: :func:`_thinned`), so that a 100,000-run store is reported in seconds.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._version import __version__
from ...files.errors import SpacectlFileError
from ...model.coordinates import dof_units, joint_of
from ...scenario.units import path_unit
from ...sim.metrics import indicator, sci
from ...sim.result import Status
from ...store.runs import NotARunError, read_run
from ...store.sweep import BASE_SCENARIO, read_manifest, run_folders
from ...store.sweep_summary import CONTROLLER_COLUMNS, SWEPT, controller_table, summary_frame
from ...store.sweep_table import has_table
from .figures import (
    Figure,
    Style,
    decades_axis,
    dof_groups,
    figure_of,
    labelled,
    law_styles,
    log_ticks,
    new_panel,
    short_name,
)
from .noise import noise_blocks
from .render import write_pages
from .tables import Cell, Row, Table

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BrokenSweepError", "axis_panel", "box_panels", "rate_panel", "write_report"]


class BrokenSweepError(ValueError):
    """The sweep store has broken run directories; ``broken``: one located line each."""

    def __init__(self, broken: list[str]) -> None:
        self.broken = broken
        super().__init__("\n".join(broken))


_TABLE_HEAD = list(CONTROLLER_COLUMNS)
LISTED = 200
"""The most runs that diverged, failed or are corrupt the report lists one by one."""
REPORTED = ("diverged_at", "max_rms_error", *(f"max_{name}" for name in SWEPT))
"""The columns of the sweep's dataset the report reads (and every DOF's ``rms_error.<dof>``): its figures
and tables draw on these alone, so that the rest of a 100,000-run dataset is never read."""


def _table(header: list[str], rows: list[list[str]], labels: int, anchor: str, wrap: bool = False) -> Table:
    """A table of the report's kind (:class:`spacectl.views.report.tables.Table`): the first ``labels`` columns
    name the row, the others hold its values; ``wrap``: a list of records with text (split, never turned)."""
    body = [Row(labels=r[:labels], cells=[Cell(c) for c in r[labels:]]) for r in rows]
    return Table("", "", header[:labels], header[labels:], body, anchor, wrap=wrap)


Block = str | Figure | Table  # a paragraph, a figure or a table


def _box_figure(frame: pd.DataFrame, controllers: list[str], styles: dict[str, Style]) -> Figure | None:
    panels = box_panels(frame, controllers, styles)
    if not panels:
        return None
    caption = "RMS tracking error of each DOF per controller over the sweep's ok runs (box: 25-75 %, line: median)."
    return figure_of("rms_box", caption, panels, "RMS error")


def box_panels(frame: pd.DataFrame, controllers: list[str], styles: dict[str, Style]) -> list:
    """Box plots of the RMS error of each DOF over the ok runs, one panel per DOF group (one unit each), the
    controllers side by side at each DOF in their report colours; none without ok runs. The boxes' numbers
    are matplotlib's own (:func:`matplotlib.cbook.boxplot_stats`: quartiles, whiskers at 1.5 IQR); of the
    outliers, one marker per :data:`FLIER_STEPS`-th of the axis' decades (:func:`_thinned`), so that the
    figure costs the same whatever the number of runs."""
    from matplotlib.cbook import boxplot_stats
    from matplotlib.patches import Patch

    dofs = [c.removeprefix("rms_error.") for c in frame.columns if c.startswith("rms_error.")]
    ok = frame.loc[frame["status"] == Status.OK, ["controller", *(f"rms_error.{d}" for d in dofs)]]
    if not dofs or ok.empty:
        return []
    width = 0.8 / len(controllers)
    handles = [Patch(facecolor=styles[c].color, alpha=0.45, edgecolor=styles[c].color, label=c) for c in controllers]
    panels = []
    lengths = frame.attrs.get("prismatic", ())
    for g in dof_groups(dofs, lambda d: dof_units(d, joint_of(d, lengths))[0]):
        fig, ax = new_panel(controllers)
        stats: list[tuple[str, list[float], list[dict[str, Any]]]] = []
        for k, c in enumerate(controllers):
            rows = ok.loc[ok["controller"] == c, [f"rms_error.{d}" for d in g.names]].to_numpy(dtype=float)
            at = [j + (k - (len(controllers) - 1) / 2) * width for j in range(len(g.names))]
            data = [rows[:, j][~np.isnan(rows[:, j])] for j in range(len(g.names))]
            kept = [(x, boxplot_stats(v)[0]) for x, v in zip(at, data, strict=True) if len(v)]
            if kept:
                stats.append((c, [x for x, _ in kept], [b for _, b in kept]))
        _thinned([b for _, _, boxes in stats for b in boxes])
        for c, positions, boxes in stats:
            colour = styles[c].color
            ax.bxp(boxes, positions=positions, widths=0.85 * width, patch_artist=True,
                   boxprops={"facecolor": colour, "alpha": 0.45, "edgecolor": colour},
                   medianprops={"color": colour}, whiskerprops={"color": colour}, capprops={"color": colour},
                   flierprops={"markeredgecolor": colour, "markersize": 2.5}, manage_ticks=False)  # fmt: skip
        ax.set_xticks(range(len(g.names)), [short_name(d) for d in g.names])
        ax.set_xlim(-0.5, len(g.names) - 0.5)
        ax.set_yscale("log")
        log_ticks(ax.yaxis)
        title = f"RMS error per DOF (Eq. 43): {g.label}"
        panels.append((g, labelled(fig, ax, title, "", f"RMS error [{g.unit}]", handles=handles, labels=controllers)))
    return panels


FLIER_STEPS = 1000
"""The outliers of a box plot drawn one marker per this fraction of the panel's log span (a 2.5 pt marker is
about 1/60 of the axes' height): markers closer than that would cover each other."""


def _thinned(boxes: list[dict[str, Any]]) -> None:
    """Each box's outliers (``fliers``) thinned in place to one per :data:`FLIER_STEPS`-th of the log span of
    every box's values (the panel's y axis), the least and the largest always kept: what is drawn is the same
    to the eye, and bounded whatever the number of runs."""
    lows = [b["whislo"] for b in boxes] + [float(b["fliers"].min()) for b in boxes if len(b["fliers"])]
    highs = [b["whishi"] for b in boxes] + [float(b["fliers"].max()) for b in boxes if len(b["fliers"])]
    positive = [v for v in lows if v > 0.0]
    if not positive or not highs:
        return
    lo, hi = math.log10(min(positive)), math.log10(max(highs))
    step = max(hi - lo, 1e-12) / FLIER_STEPS
    for b in boxes:
        fliers = np.asarray(b["fliers"], dtype=float)
        shown = fliers[fliers > 0.0]
        if len(shown) <= 2:
            continue
        cells = np.floor((np.log10(shown) - lo) / step)
        _, first = np.unique(cells, return_index=True)
        b["fliers"] = np.unique(np.concatenate([shown[first], [shown.min(), shown.max()]]))


def _groups(x: np.ndarray, numeric: bool, grid: bool) -> list[tuple[Any, np.ndarray]]:
    """(position, mask of the rows in it) for each value of a grid axis or each bin of a drawn one."""
    import pandas as pd

    values = pd.unique(pd.Series(x))  # a hash table: a drawn axis has as many values as runs
    if grid or not numeric or len(values) <= 8:
        plain = [v.item() if hasattr(v, "item") else v for v in values]
        return [(v, x == v) for v in sorted(plain, key=lambda v: (str(type(v)), v))]
    x = x.astype(float)
    edges = np.unique(np.quantile(x, np.linspace(0, 1, min(10, max(2, len(x) // 10)) + 1)))
    bins = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    return [(float(np.median(x[bins == b])), bins == b) for b in range(len(edges) - 1) if (bins == b).any()]


def _axis_figure(frame: pd.DataFrame, axis: str, unit: str | None, grid: bool, controllers: list[str],
                 styles: dict[str, Style], i: int) -> Figure | None:  # fmt: skip
    fig = axis_panel(frame, axis, unit, grid, controllers, styles)
    if fig is None:
        return None
    how = "at each grid value" if grid else "in bins of equal counts (x: the bin's median)"
    caption = f"Max RMS error against {axis}: median per controller {how}, band 25-75 %."
    return figure_of(f"rms_vs_{i}", caption, [(None, fig)], f"Max RMS error against {axis}")


def _indicator_figures(frame: pd.DataFrame, axis: str, unit: str | None, grid: bool, controllers: list[str],
                       styles: dict[str, Style], i: int) -> list[Figure]:  # fmt: skip
    """Each indicator of a sliding-mode study (its max over the DOFs) against one swept field."""
    how = "at each grid value" if grid else "in bins of equal counts (x: the bin's median)"
    figures = []
    for name in SWEPT:
        ind = indicator(name)
        units = ind.unit(True) if ind.unit(True) == ind.unit(False) else f"{ind.unit(True)} or {ind.unit(False)}"
        what = f"max {name} over the DOFs [{units}]"
        fig = axis_panel(frame, axis, unit, grid, controllers, styles, f"max_{name}", what, f"Max {name}")
        if fig is not None:
            caption = f"{ind.title}, its max over the DOFs, against {axis}: median per controller {how}, band 25-75 %."
            figures.append(figure_of(f"{name}_vs_{i}", caption, [(None, fig)], f"Max {name} against {axis}"))
    return figures


def axis_panel(frame: pd.DataFrame, axis: str, unit: str | None, grid: bool, controllers: list[str],
               styles: dict[str, Style], column: str = "max_rms_error",
               what: str = "max RMS error over the DOFs [m or rad]", title: str = "Max RMS error"):  # fmt: skip
    """The max RMS error (or another ``column`` of the summary, ``what`` on the y axis) against one swept
    field, one line per controller; the x label carries the field's unit when the schema states one
    (:func:`spacectl.scenario.units.path_unit`), else none. None without ok runs that have the column."""
    from pandas.api.types import is_bool_dtype, is_numeric_dtype

    if column not in frame:
        return None
    ok = frame.loc[(frame["status"] == Status.OK) & frame[column].notna(), [axis, "controller", column]]
    if ok.empty:
        return None
    numeric = is_numeric_dtype(frame[axis]) and not is_bool_dtype(frame[axis])  # else JSON text (a list, a word)
    drawn = [c for c in controllers if (ok["controller"] == c).any()]
    fig, ax = new_panel(drawn)
    labels: list[Any] = []
    for c in drawn:
        runs = ok[ok["controller"] == c]
        x, values = runs[axis].to_numpy(), runs[column].to_numpy(dtype=float)
        xs, med, lo, hi = [], [], [], []
        for pos, inside in _groups(x, bool(numeric), grid):
            y = values[inside]
            if numeric:
                xs.append(pos)
            else:
                labels = labels or [p for p, _ in _groups(ok[axis].to_numpy(), False, True)]
                xs.append(labels.index(pos))
            q25, q75 = np.quantile(y, (0.25, 0.75))  # linear, as pandas' quantile
            med.append(np.median(y))
            lo.append(q25)
            hi.append(q75)
        style = styles[c]
        ax.plot(xs, med, marker=style.marker, markersize=3.5, color=style.color, linestyle=style.linestyle, label=c)
        ax.fill_between(xs, lo, hi, alpha=0.2, color=style.color, linewidth=0)
    if not numeric:
        ax.set_xticks(range(len(labels)), [str(v) for v in labels], rotation=30, fontsize=7)
    else:
        decades_axis(ax, ok[axis].astype(float))
        if ax.get_xscale() == "log":  # two labelled ticks or more, however narrow the bins' span
            log_ticks(ax.xaxis)
    if (ok[column].to_numpy(dtype=float) > 0.0).all():  # a log axis shows no 0 (no time at saturation, say)
        ax.set_yscale("log")
        log_ticks(ax.yaxis)
    title = f"{title} against {axis.rsplit('.', 1)[-1]}"
    return labelled(fig, ax, title, f"{axis} [{unit}]" if unit else axis, what)


def _rate_figure(frame: pd.DataFrame, controllers: list[str]) -> Figure | str:
    fig = rate_panel(frame, controllers)
    if isinstance(fig, str):
        return fig
    return figure_of("failure_rate", "Divergence and failure rate per controller.", [(None, fig)], "Failure rate")


def rate_panel(frame: pd.DataFrame, controllers: list[str]):
    """The divergence and failure rates per controller, or the sentence that no run diverged or failed."""
    runs = frame.groupby("controller")["status"]
    diverged = [float((runs.get_group(c) == Status.DIVERGED).mean()) for c in controllers]
    failed = [float((runs.get_group(c) == Status.ERROR).mean()) for c in controllers]
    if not any(diverged) and not any(failed):
        apart = ", ".join(f"{n} {s}" for s in (Status.MISSING, Status.CORRUPT) if (n := int((frame.status == s).sum())))
        whole = f"{len(frame)} runs of {len(controllers)} controller{'s' * (len(controllers) != 1)}"
        return f"No run diverged or failed ({whole}{f'; {apart}, listed below' if apart else ''})."
    labels = ["diverged", "failed (not stored)"]
    fig, ax = new_panel(labels)
    ax.bar(controllers, diverged, label=labels[0], color="#b2182b")
    ax.bar(controllers, failed, bottom=diverged, label=labels[1], color="#7f7f7f")
    top = max(d + f for d, f in zip(diverged, failed, strict=True)) * 1.25
    ax.set_ylim(0, top)
    for i, c in enumerate(controllers):  # the counts, so that a bar of none reads as none at a glance
        n = len(runs.get_group(c))
        text = f"{round(diverged[i] * n)} diverged, {round(failed[i] * n)} failed\nof {n}"
        ax.text(i, diverged[i] + failed[i] + 0.02 * top, text, ha="center", va="bottom", fontsize=7)
    return labelled(fig, ax, "Divergence and failure rate", "", "fraction of runs [1]")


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


def _scenario_document(root: Path, man: dict[str, Any]) -> dict[str, Any]:
    """The sweep's base scenario resolved (``base_scenario.yaml``, stored once), else a stored sample's (a store
    written before it was kept once): the types of its controllers name their fields' units; or {}."""
    from ...files.yamlio import load_yaml

    with contextlib.suppress(SpacectlFileError, OSError):
        document = load_yaml(root / BASE_SCENARIO).data
        return document if isinstance(document, dict) else {}
    for sample, controller in run_folders(root, man):
        try:
            document = read_run(root / sample["id"] / controller).scenario_document()
        except (NotARunError, SpacectlFileError, OSError):
            continue
        return document if isinstance(document, dict) else {}
    return {}


def _blocks(root: Path, frame: pd.DataFrame, man: dict[str, Any]) -> list[Block]:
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
    document = _scenario_document(root, man)
    styles = law_styles(controllers, document)  # a (law, period) its colour and marker in every figure
    blocks += noise_blocks(frame, man, document, styles)  # a sweep of the noise level: where each law breaks
    box = _box_figure(frame, controllers, styles)
    if box is not None:
        blocks.append(box)
    for i, axis in enumerate(frame.attrs["axes"]):
        fig = _axis_figure(frame, axis, path_unit(axis, document), axis in man["grid"], controllers, styles, i)
        if fig is not None:
            blocks.append(fig)
        grid = axis in man["grid"]
        blocks += _indicator_figures(frame, axis, path_unit(axis, document), grid, controllers, styles, i)
    blocks.append(_rate_figure(frame, controllers))
    bad = frame[frame["status"].isin([Status.DIVERGED.value, Status.ERROR.value, Status.CORRUPT.value])]
    if not bad.empty:
        more = len(bad) - LISTED
        bad = bad.head(LISTED)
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
        blocks += [
            "Runs that diverged, failed or are corrupt (not counted):",
            _table(head, rows, 2, "not-counted", wrap=True),
        ]
        if more > 0:
            blocks.append(f"... and {more} more, not listed here (the sweep's dataset, results/, has every run).")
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
    out, root = Path(out), Path(root)
    man = read_manifest(root)
    columns = REPORTED if has_table(root) else None  # a store of run folders alone (older): every column
    frame = summary_frame(root, columns=columns, prefixes=("rms_error.",), manifest=man)
    broken = [*frame.attrs.get("damaged_parts", []), *map(str, frame.loc[frame["status"] == Status.CORRUPT, "error"])]
    if broken and not skip_broken:
        raise BrokenSweepError(broken)
    for line in broken:
        skipped(line)
    blocks = _blocks(root, frame, man)
    title, *rest = blocks
    context = {"title": title, "blocks": rest, "figures": [b for b in rest if isinstance(b, Figure)]}
    kind = "html" if out.suffix.lower() in (".html", ".htm") else "md"
    page, *figures = write_pages(out, kind, {**context, "version": __version__}, page="sweep")
    return [*figures, page]
