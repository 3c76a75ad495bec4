"""The report of a sweep store: what was swept, the spread of the RMS errors, divergences and failures.

Figures (matplotlib, Agg, SVG): box plots of the RMS error (Eq. 43) of each DOF per controller; the max RMS
error over the DOFs against each swept parameter, per controller, the median as a line and the 25-75 %
band as its spread (a grid axis: at each value; a drawn axis: in bins of equal counts); the divergence and
failure rates per controller. Written as one self-contained HTML file (inline SVG) or as Markdown with the
SVGs in a sibling folder ``<name>_figures/``.
"""

from __future__ import annotations

import html
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..fileio import write_text_atomic
from ..metrics import sci
from .store import read_manifest
from .summary import CONTROLLER_COLUMNS, CORRUPT, controller_table, summary_frame

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BrokenSweepError", "render", "write_report"]


class BrokenSweepError(ValueError):
    """The sweep store has broken run directories; ``broken``: one located line each."""

    def __init__(self, broken: list[str]) -> None:
        self.broken = broken
        super().__init__("\n".join(broken))


_TABLE_HEAD = list(CONTROLLER_COLUMNS)


@dataclass(frozen=True)
class _Figure:
    name: str
    caption: str
    svg: str


@dataclass(frozen=True)
class _Table:
    header: list[str]
    rows: list[list[str]]


Block = str | _Figure | _Table  # a paragraph, a figure or a table


def _svg(fig) -> str:
    import matplotlib.pyplot as plt

    out = io.StringIO()
    fig.savefig(out, format="svg", bbox_inches="tight")
    plt.close(fig)
    text = out.getvalue()
    return text[text.index("<svg") :]  # no XML prolog: the SVG goes inline into HTML as it is


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _box_figure(frame: pd.DataFrame, controllers: list[str]) -> _Figure | None:
    dofs = [c.removeprefix("rms_error.") for c in frame.columns if c.startswith("rms_error.")]
    ok = frame[frame["status"] == "ok"]
    if not dofs or ok.empty:
        return None
    plt = _pyplot()
    cols = min(3, len(dofs))
    rows = -(-len(dofs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.6 * rows), squeeze=False)
    for ax, dof in zip(axes.flat, dofs, strict=False):
        data = [
            ok.loc[ok["controller"] == c, f"rms_error.{dof}"].dropna().astype(float).to_numpy() for c in controllers
        ]
        ax.boxplot(data, tick_labels=controllers, showfliers=True)
        ax.set_yscale("log")
        ax.set_title(f"{dof} ({'m' if dof in ('base_x', 'base_y', 'base_z') else 'rad'})", fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(dofs) :]:
        ax.set_visible(False)
    fig.suptitle("RMS error per DOF (Eq. 43), ok runs", fontsize=10)
    fig.tight_layout()
    caption = "RMS tracking error of each DOF per controller over the sweep's ok runs (box: 25-75 %, line: median)."
    return _Figure("rms_box", caption, _svg(fig))


def _groups(x: pd.Series, numeric: bool, grid: bool) -> list[tuple[Any, Any]]:
    """(position, index of the rows in it) for each value of a grid axis or each bin of a drawn one."""
    import numpy as np

    if grid or not numeric or x.nunique() <= 8:
        return [(v, x.index[x == v]) for v in sorted(x.unique(), key=lambda v: (str(type(v)), v))]
    edges = np.unique(np.quantile(x.astype(float), np.linspace(0, 1, min(10, max(2, len(x) // 10)) + 1)))
    bins = np.clip(np.searchsorted(edges, x.astype(float), side="right") - 1, 0, len(edges) - 2)
    return [(float(x[bins == b].median()), x.index[bins == b]) for b in range(len(edges) - 1) if (bins == b).any()]


def _axis_figure(frame: pd.DataFrame, axis: str, grid: bool, controllers: list[str], i: int) -> _Figure | None:
    ok = frame[frame["status"] == "ok"]
    if ok.empty:
        return None
    plt = _pyplot()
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
    return _Figure(f"rms_vs_{i}", caption, _svg(fig))


def _rate_figure(frame: pd.DataFrame, controllers: list[str]) -> _Figure:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 3.0))
    runs = frame.groupby("controller")["status"]
    diverged = [float((runs.get_group(c) == "diverged").mean()) for c in controllers]
    failed = [float((runs.get_group(c) == "error").mean()) for c in controllers]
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
    return _Figure("failure_rate", "Divergence and failure rate per controller.", _svg(fig))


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
        _Table(_TABLE_HEAD, [[_cell(r[h]) for h in _TABLE_HEAD] for r in per.to_dict("records")]),
    ]
    for fig in (_box_figure(frame, controllers),):
        if fig is not None:
            blocks.append(fig)
    for i, axis in enumerate(frame.attrs["axes"]):
        fig = _axis_figure(frame, axis, axis in man["grid"], controllers, i)
        if fig is not None:
            blocks.append(fig)
    blocks.append(_rate_figure(frame, controllers))
    bad = frame[frame["status"].isin(["diverged", "error", CORRUPT])]
    if not bad.empty:
        rows = [
            [
                r["sample"],
                r["controller"],
                r["status"],
                "" if r["diverged_at"] is None else f"{r['diverged_at']:g} s",
                r["error"] if r["status"] == CORRUPT else "",
            ]
            for r in bad.to_dict("records")
        ]
        head = ["sample", "controller", "status", "diverged at", "why (corrupt)"]
        blocks += ["Runs that diverged, failed or are corrupt (not counted):", _Table(head, rows)]
    return blocks


def _markdown(blocks: list[Block], figures: str | None) -> str:
    out = []
    for i, b in enumerate(blocks):
        if isinstance(b, str):
            out.append(f"# {b}\n" if i == 0 else f"{b}\n")
        elif isinstance(b, _Table):
            rule = ["---"] + ["---:"] * (len(b.header) - 1)
            out.append("\n".join("| " + " | ".join(r) + " |" for r in [b.header, rule, *b.rows]) + "\n")
        elif figures is not None:
            out.append(f"![{b.caption}]({figures}/{b.name}.svg)\n\n{b.caption}\n")
    return "\n".join(out)


def _html(blocks: list[Block]) -> str:
    body = []
    for i, b in enumerate(blocks):
        if isinstance(b, str):
            body.append(f"<h1>{html.escape(b)}</h1>" if i == 0 else f"<p>{html.escape(b)}</p>")
        elif isinstance(b, _Table):
            head = "".join(f"<th>{html.escape(h)}</th>" for h in b.header)
            rows = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in b.rows)
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        else:
            body.append(f"<figure>{b.svg}<figcaption>{html.escape(b.caption)}</figcaption></figure>")
    style = (
        "body{font-family:sans-serif;max-width:60rem;margin:2rem auto;padding:0 1rem}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
        "td:first-child,th:first-child{text-align:left}figure{margin:1.5rem 0}svg{max-width:100%;height:auto}"
    )
    title = html.escape(blocks[0]) if blocks and isinstance(blocks[0], str) else "sweep"
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{title}</title>'
        f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def render(root: str | os.PathLike[str]) -> str:
    """The report as Markdown, without figures (for stdout)."""
    return _markdown(_blocks(Path(root), summary_frame(Path(root))), None)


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
    broken = [str(e) for e in frame.loc[frame["status"] == CORRUPT, "error"]]
    if broken and not skip_broken:
        raise BrokenSweepError(broken)
    for line in broken:
        skipped(line)
    blocks = _blocks(Path(root), frame)
    written = []
    if out.suffix.lower() in (".html", ".htm"):
        text = _html(blocks)
    else:
        folder = out.parent / f"{out.stem}_figures"
        folder.mkdir(parents=True, exist_ok=True)
        for b in blocks:
            if isinstance(b, _Figure):
                written.append(write_text_atomic(folder / f"{b.name}.svg", b.svg))
        text = _markdown(blocks, folder.name)
    written.append(write_text_atomic(out, text))
    return written
