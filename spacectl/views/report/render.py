"""Render a report with jinja2 (autoescape on) from the templates in ``spacectl/views/report/templates``: one
self-contained HTML page (SVG and CSS inline, nothing fetched) or Markdown with the figures as sibling SVG
files in ``<stem>_figures/``. Writing is atomic: nothing is left half-written.

The output is deterministic for the same store: everything in sorted order, SVG without dates. The HTML
page shows each run's whole provenance (commit, start, wall time); the Markdown, made to be committed, only
what follows from the runs' content (status, version, scenario hash), so that it changes with the numbers
and not with when or where they were made.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from markupsafe import Markup

from ..._version import __version__
from ...files.fileio import replacing_dir, write_text_atomic
from ...store.runs import BrokenRun
from .collect import MAX_RUNS, Collection, ReportError, ScenarioGroup, collect
from .figures import Figure, Style, controller_styles, scenario_figures
from .lawcost import law_cost_tables, read_law_costs
from .paper_section import DOC, paper_section
from .settings import ABSENT, Section, differences, plant_against_model, scenario_settings
from .tables import Cell, Row, Table, indicator_tables

__all__ = ["FORMATS", "build_context", "render", "report_format", "write_figures", "write_pages", "write_report"]

FORMATS = {".html": "html", ".htm": "html", ".md": "md"}
DEFAULT_TITLE = "spacectl report"


def report_format(path: Path) -> str:
    """``html`` or ``md`` from the file's suffix; anything else is a :class:`ReportError`."""
    kind = FORMATS.get(Path(path).suffix.lower())
    if kind is None:
        raise ReportError(f"{path}: the report file must end in .html or .md (the format follows the suffix)")
    return kind


def _settings_table(section: Section, anchor: str) -> Table:
    rows = [
        Row([r.path], [Cell(f"{r.value} (default)" if r.default else r.value), Cell(r.meaning)])
        for r in section.settings
    ]
    return Table(
        f"Settings: {section.key}", section.about, ["field"], ["value", "description (unit)"], rows, anchor, wrap=True
    )


def _settings(group: ScenarioGroup) -> dict[str, Any]:
    """What the scenario's section says of its settings: the robot, where the plant differs from the
    controllers' model, and every setting, section by section (:mod:`spacectl.views.report.settings`)."""
    doc = group.document
    robot = doc.get("robot")
    name = robot.get("name", "(inline)") if isinstance(robot, dict) else os.path.basename(str(robot))
    try:
        dofs = group.dofs
    except ReportError:
        dofs = []
    sections = scenario_settings(doc, dofs)
    anchor = _slug(group.anchor)
    return {
        "description": str(doc.get("description") or ""),
        "robot": f"{name} ({len(dofs)} DOFs: {', '.join(dofs)})" if dofs else name,
        "plant": plant_against_model(doc),
        "sections": [_settings_table(s, f"settings-{anchor}-{s.key}") for s in sections if s.settings],
    }


def _differences(collection: Collection) -> Table | None:
    """The fields whose values differ between the report's scenarios, a column per scenario (None: fewer
    than two scenarios, or nothing differs but the name)."""
    if len(collection.groups) < 2:
        return None
    rows = differences({g.anchor: g.document for g in collection.groups})
    if not rows:
        return None
    return Table(
        "",
        f"The fields whose values are not the same in every scenario, a column per scenario ({ABSENT}: not"
        " in that scenario's document, the schema's default applies); the name and description left out.",
        ["field"],
        [g.anchor for g in collection.groups],
        [Row([path], [Cell(v) for v in values]) for path, values in rows],
        "differences",
        wrap=True,
    )


def _provenance(group: ScenarioGroup) -> list[dict[str, str]]:
    rows = []
    for run in group.runs:
        p = run.provenance
        commit = str(p.get("git_commit") or "-")[:12] + (" (dirty)" if p.get("git_dirty") else "")
        wall = p.get("wall_time")
        rows.append(
            {
                "controller": run.controller,
                "status": run.status,
                "version": str(p.get("spacectl_version") or "-"),
                "commit": commit,
                "scenario": str(p.get("scenario_sha256") or "-")[:16],
                "started": str(p.get("started_at") or "-"),
                "wall": f"{wall:.3g} s" if isinstance(wall, int | float) else "-",
            }
        )
    return rows


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text)


def _scenario(group: ScenarioGroup, styles: dict[str, Style]) -> dict[str, Any]:
    figures, notes = scenario_figures(group, f"{_slug(group.anchor)}_", styles)
    shipped = None
    if group.paper_case:
        shipped = f"the shipped scenarios/paper/{group.paper_case}.yaml"
    elif group.diagnostic:
        shipped = f"the shipped scenarios/diagnostics/{group.diagnostic}.yaml"
    return {
        "name": group.name,
        "anchor": _slug(group.anchor),
        "digest": group.digest,
        "shipped": shipped,
        "warning": group.warning,
        "settings": _settings(group),
        "figures": figures,
        "notes": notes,
        "provenance": _provenance(group),
    }


def build_context(collection: Collection, title: str | None) -> dict[str, Any]:
    """Everything the templates show, computed from the collected runs."""
    notes = []
    if collection.paper.missing and not collection.paper.digests:
        notes.append(
            f"The shipped paper scenarios were not found ({collection.paper.missing}): no run can be identified as"
            " one of the paper's cases, so there is no paper section."
        )
    paper = paper_section(collection)
    figures: list[Figure] = []
    styles = controller_styles(r.controller for g in collection.groups for r in g.runs)  # one per report
    scenarios = [_scenario(g, styles) for g in collection.groups]
    for s in scenarios:
        figures.extend(s["figures"])
    if paper is not None and paper.case_d is not None:
        figures.append(paper.case_d)
    return {
        "title": title or DEFAULT_TITLE,
        "version": __version__,
        "runs": sum(len(g.runs) for g in collection.groups),
        "warnings": collection.warnings,
        "notes": notes,
        "paper": paper,
        "doc": DOC,
        "tables": indicator_tables(collection),
        "differences": _differences(collection),
        "scenarios": scenarios,
        "figures": figures,
    }


def _md(text: Any) -> Markup:
    """Text for Markdown: HTML escaped (code hosts render inline HTML), and the characters Markdown reads
    as formatting or table structure backslash-escaped."""
    escaped = str(text).replace("&", "&amp;").replace("<", "&lt;")
    return Markup(re.sub(r"([\\`*\[\]|])", r"\\\1", escaped))


def _lines(text: Any) -> Markup:
    """HTML of a cell whose text has lines (a turned table's header): each escaped, joined by ``<br>``."""
    return Markup("<br>").join(str(text).split("\n"))


def _paths(text: Any) -> Markup:
    """HTML of a field path that may break after each dot (``<wbr>``), never inside a name."""
    return Markup(".<wbr>").join(str(text).split("."))


def _md_lines(text: Any) -> Markup:
    """:func:`_md` of each line, joined by ``<br>`` (code hosts render it in a table cell)."""
    return Markup("<br>").join(_md(line) for line in str(text).split("\n"))


def _environment():
    from jinja2 import Environment, PackageLoader, StrictUndefined

    env = Environment(
        loader=PackageLoader("spacectl.views.report", "templates"),
        autoescape=True,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["md"] = _md
    env.filters["lines"] = _lines
    env.filters["paths"] = _paths
    env.filters["md_lines"] = _md_lines
    return env


def render(context: dict[str, Any], kind: str, figure_dir: str = "", page: str = "report") -> str:
    """The text of the template ``<page>.<kind>.j2`` (the paper report's by default); Markdown refers to the
    figures as ``<figure_dir>/<name>.svg``."""
    template = _environment().get_template(f"{page}.{kind}.j2")
    text = template.render(**context, figure_dir=figure_dir)
    return re.sub(r"\n{3,}", "\n\n", text) if kind == "md" else text


def write_pages(out: Path, kind: str, context: dict[str, Any], page: str = "report") -> list[Path]:
    """Render the page and write it to ``out``: HTML alone (the figures inline), or Markdown with the
    figures of ``context["figures"]`` as SVG files in ``<stem>_figures/`` (written first); each atomically.
    Returns the page, then the figure files."""
    if kind == "html":
        return [write_text_atomic(out, render(context, "html", page=page))]
    folder = out.with_name(f"{out.stem}_figures")
    text = render(context, "md", folder.name, page)
    files = write_figures(folder, context["figures"])
    return [write_text_atomic(out, text), *files]


def write_figures(folder: Path, figures: Sequence[Figure]) -> list[Path]:
    """Write the figures' panels as ``<name>.svg`` into a fresh folder that then takes the place of ``folder``
    (atomically: :func:`spacectl.files.fileio.replacing_dir`); returns the files as they are named once in place."""
    panels = [panel for figure in figures for panel in figure.panels]
    with replacing_dir(folder) as tmp:
        for panel in panels:
            (tmp / f"{panel.name}.svg").write_text(panel.svg, encoding="utf-8")
    return [folder / f"{panel.name}.svg" for panel in panels]


def write_report(
    paths: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    kind: str | None = None,
    *,
    title: str | None = None,
    scenarios_dir: Path | None = None,
    skip_broken: bool = False,
    skipped: Callable[[BrokenRun], None] = lambda _broken: None,
    max_runs: int = MAX_RUNS,
    law_cost: Sequence[str | os.PathLike[str]] = (),
) -> list[Path]:
    """Collect the runs under ``paths`` and write the report to ``out``; returns the paths written. Broken
    runs raise :class:`~spacectl.views.report.collect.BrokenRunsError` before anything is written, unless
    ``skip_broken`` (then the report names them, and ``skipped`` is told each); more than ``max_runs`` runs
    raise :class:`~spacectl.views.report.collect.TooManyRunsError`, before any time series is read. ``law_cost``:
    bench-law JSON files, each a "Cost of each law" table beside the indicator tables."""
    out = Path(out)
    kind = kind or report_format(out)
    costs = read_law_costs(law_cost)
    collection = collect(paths, scenarios_dir, skip_broken, max_runs)
    for broken in collection.broken:
        skipped(broken)
    context = build_context(collection, title)
    context["tables"] = [*context["tables"], *law_cost_tables(costs, collection)]
    written = write_pages(out, kind, context)
    return written if kind == "html" else [out, out.with_name(f"{out.stem}_figures")]
