"""``spacectl run`` (scenarios -> the run store), ``spacectl compare`` (stored runs -> a table) and
``spacectl report`` (stored paper runs -> the Markdown report).

Importing this module registers these commands on :data:`spacectl.cli.app`.

``compare`` marks the best (smallest) value of each DOF column: bold in markdown, bold with a trailing
``*`` in the table; csv and json carry the raw numbers (full precision, so they equal ``metrics.json``)
and json lists the best runs per DOF under ``"best"``. A column is marked only when two or more runs have
a value in it.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from .cli import _guarded, app
from .errors import SpacectlFileError
from .metrics import sci
from .provenance import provenance, utc_now
from .runner import ThreadExecutor, cpu_workers, run_all
from .simulate import OK
from .store import NotARunError, RunExists, StoredRun, find_runs, read_metrics, run_dir, write_run

if TYPE_CHECKING:
    from rich.console import Console

    from .overrides import Override
    from .scenario import Scenario

__all__ = ["compare", "report", "run"]

ERROR = "error"  # a run that failed to run or to be stored (OK and DIVERGED: spacectl.simulate)


def _usage_error(message: str) -> typer.Exit:
    """Print one ``error:`` line and return the exit-2 exception to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(2)


def _one_line(exc: BaseException) -> str:
    reason = " ".join(str(exc).split()) or "no details"
    return f"{type(exc).__name__}: {reason}"


def _console() -> Console:
    from rich.console import Console

    tty = sys.stdout.isatty()
    return Console(file=sys.stdout, width=None if tty else 250, highlight=False, soft_wrap=not tty)


def _diverged_text(t: float | None) -> str:
    return f"diverged at t={t:g} s" if t is not None else "diverged"


# == run ==================================================================================================


@dataclass(frozen=True)
class _Task:
    """One run to make: which scenario file and controller, where to store it, and how it was asked for."""

    path: str
    scenario: str
    controller: str
    out: str
    force: bool
    command: tuple[str, ...]

    @property
    def label(self) -> str:
        return f"{self.scenario}/{self.controller}"


@dataclass(frozen=True)
class _Outcome:
    """What became of a task: status ok / diverged / error, and the numbers the summary shows."""

    task: _Task
    status: str
    diverged_at: float | None = None
    max_rms_error: float | None = None
    wall_time: float | None = None
    path: str | None = None
    error: str | None = None


def _load(path: str, overrides: Sequence[Override] = ()) -> tuple[Scenario, dict]:
    from .scenario_loader import load_scenario

    scenario = load_scenario(path, overrides)
    return scenario, scenario.document


def _execute(task: _Task, loaded: tuple[Scenario, dict]) -> _Outcome:
    """Simulate one controller of one scenario and store the run; never raises for a failed run."""
    try:
        scenario, doc = loaded
        started = utc_now()
        result = scenario.simulate(task.controller)
        prov = provenance(
            doc, wall_time=result.wall_time, compile_time=result.compile_time, started_at=started, command=task.command
        )
        path = write_run(task.out, task.scenario, task.controller, result, doc, prov, force=task.force)
        stored = read_metrics(path)
    except RunExists as exc:
        return _Outcome(task, ERROR, path=str(exc.path), error=f"{exc.path} exists, use --force")
    except SpacectlFileError as exc:
        return _Outcome(task, ERROR, error=str(exc.problems[0]) if exc.problems else "invalid scenario")
    except Exception as exc:
        return _Outcome(task, ERROR, error=_one_line(exc))
    errors = stored["rms_error"]
    return _Outcome(
        task,
        stored["status"],
        diverged_at=stored["diverged_at"],
        max_rms_error=max(errors.values()) if errors else None,
        wall_time=result.wall_time,
        path=str(path),
    )


def _load_all(paths: Sequence[Path], overrides: Sequence[Override] = ()) -> dict[str, tuple[Scenario, dict]]:
    """Every scenario (each with ``overrides``), keyed by path; all problems of all files in one
    :class:`SpacectlFileError`."""
    loaded: dict[str, tuple[Scenario, dict]] = {}
    problems = []
    for path in paths:
        key = os.fspath(path)
        if key in loaded:
            continue
        try:
            loaded[key] = _load(key, overrides)
        except SpacectlFileError as exc:
            problems.extend(exc.problems)
    if problems:
        raise SpacectlFileError(problems)
    by_name: dict[str, str] = {}
    for key, (scenario, _) in loaded.items():
        if scenario.name in by_name:
            raise _usage_error(f"{by_name[scenario.name]} and {key} both define the scenario {scenario.name!r}")
        by_name[scenario.name] = key
    return loaded


def _plan(loaded: dict[str, tuple[Scenario, dict]], wanted: Sequence[str], out: Path, force: bool) -> list[_Task]:
    """The runs to make: every controller of every scenario, or the ``wanted`` ones where they exist."""
    known = {name for scenario, _ in loaded.values() for name in scenario.controllers}
    unknown = [name for name in dict.fromkeys(wanted) if name not in known]
    if unknown:
        have = "; ".join(f"{s.name}: {', '.join(s.controllers)}" for s, _ in loaded.values())
        raise _usage_error(f"unknown controller {', '.join(map(repr, unknown))} (scenarios have {have})")
    command = tuple(sys.argv)
    tasks = []
    for path, (scenario, _) in loaded.items():
        names = [c for c in scenario.controllers if not wanted or c in wanted]
        tasks.extend(_Task(path, scenario.name, c, os.fspath(out), force, command) for c in names)
    return tasks


@contextlib.contextmanager
def _progress(total: int, show: bool) -> Iterator[Callable[[str], None]]:
    """A rich progress bar on stdout when ``show``; yields ``advance(label)``."""
    if not show:
        yield lambda _label: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=_console(), transient=True) as bar:
        job = bar.add_task("running", total=total)
        yield lambda label: bar.update(job, advance=1, description=f"{label} done")


def _execute_all(
    tasks: list[_Task], loaded: dict[str, tuple[Scenario, dict]], jobs: int, done: Callable[[_Outcome], None]
) -> list[_Outcome]:
    """Run the tasks on ``jobs`` threads of this process (0: one per CPU); outcomes in task order.

    Threads suffice: the compiled loop releases the GIL (numba ``nogil``), so runs proceed on every core
    without starting and importing new processes (:class:`spacectl.runner.ThreadExecutor`).
    """
    with ThreadExecutor(max(1, min(cpu_workers(jobs), len(tasks)))) as executor:
        return run_all(executor, lambda task: _execute(task, loaded[task.path]), tasks, lambda _t, o: done(o))


_SUMMARY_COLUMNS = ("scenario", "controller", "status", "diverged_at", "max RMS error", "wall time", "path")
_NUMERIC = {"diverged_at", "max RMS error", "wall time"}


def _summary(outcomes: list[_Outcome], console: Console) -> None:
    from rich.markup import escape
    from rich.table import Table

    table = Table()
    for header in _SUMMARY_COLUMNS:
        table.add_column(header, justify="right" if header in _NUMERIC else "left", overflow="fold")
    for o in outcomes:
        table.add_row(
            o.task.scenario,
            o.task.controller,
            o.status,
            "" if o.diverged_at is None else f"{o.diverged_at:g} s",
            "" if o.max_rms_error is None else sci(o.max_rms_error),
            "" if o.wall_time is None else f"{o.wall_time:.2f} s",
            escape(o.path or ""),
        )
    console.print(table)


_RUN_HELP = "\n\n".join(
    [
        "Run every controller of every scenario (or only the -c ones) and store each run in DIR/SCENARIO/CONTROLLER.",
        "All scenarios are checked before anything runs: any problem exits 2 and writes nothing. A run already in "
        "the store is an error for that run unless --force (the other runs still run). Each run directory holds "
        "metrics.json, timeseries.parquet, scenario.yaml and provenance.json and appears atomically, complete. "
        "Exits 0 when every run is ok, 1 when any diverged or failed.",
        "Example:  spacectl run scenarios/paper/case_a.yaml scenarios/paper/case_b.yaml -c tde_smc --out runs -j 2",
    ]
)


@app.command(help=_RUN_HELP)
@_guarded
def run(
    scenarios: Annotated[
        list[Path], typer.Argument(metavar="SCENARIO", help="Scenario files to run.", show_default=False)
    ],
    controller: Annotated[
        list[str] | None,
        typer.Option(
            "--controller",
            "-c",
            metavar="NAME",
            help="Run only this controller (repeatable); scenarios without it skip it.",
            show_default=False,
        ),
    ] = None,
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Run store to write.")] = Path("runs"),
    force: Annotated[bool, typer.Option("--force", help="Replace runs that are already stored.")] = False,
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", min=0, metavar="N", help="Runs in parallel (threads); 0: one per CPU.")
    ] = 0,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar and no summary table.")] = False,
    assignments: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="PATH=VALUE",
            help="Override a field of every scenario (repeatable), e.g. --set controllers.tde_smc.period=0.002; "
            "VALUE is YAML.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """`spacectl run`: scenarios into the run store (help text: _RUN_HELP)."""
    if out.exists() and not out.is_dir():
        raise _usage_error(f"--out {out} is not a directory")
    from .overrides import parse_assignments

    loaded = _load_all(scenarios, parse_assignments(assignments or []))
    tasks = _plan(loaded, controller or [], out, force)
    pending: list[_Task] = []
    outcomes: dict[_Task, _Outcome] = {}
    for task in tasks:
        target = run_dir(task.out, task.scenario, task.controller)
        if not force and os.path.lexists(target):
            outcomes[task] = _Outcome(task, ERROR, path=str(target), error=f"{target} exists, use --force")
        else:
            pending.append(task)

    def report(outcome: _Outcome) -> None:
        if outcome.error:
            typer.echo(f"error: {outcome.task.label}: {outcome.error}", err=True)

    for outcome in outcomes.values():
        report(outcome)
    with _progress(len(pending), show=not quiet and sys.stdout.isatty()) as advance:

        def done(outcome: _Outcome) -> None:
            report(outcome)
            advance(outcome.task.label)

        for outcome in _execute_all(pending, loaded, jobs, done):
            outcomes[outcome.task] = outcome
    ordered = [outcomes[task] for task in tasks]
    if not quiet:
        _summary(ordered, _console())
    if any(o.status != OK for o in ordered):
        raise typer.Exit(1)


# == compare ==============================================================================================


class Metric(str, Enum):
    """Per-DOF indicators of ``metrics.json`` that compare can tabulate."""

    rms_error = "rms_error"
    rms_input = "rms_input"
    peak_error = "peak_error"
    final_error = "final_error"


class Format(str, Enum):
    """Output formats of compare."""

    table = "table"
    markdown = "markdown"
    csv = "csv"
    json = "json"


@dataclass(frozen=True)
class _Row:
    run: StoredRun
    values: dict[str, float] | None  # None: the run diverged
    ratios: dict[str, float | None] | None  # run / reference per DOF, with --reference

    @property
    def label(self) -> str:
        return f"{self.run.scenario}/{self.run.controller}"

    def status_text(self) -> str:
        return OK if self.values is not None else _diverged_text(self.run.metrics["diverged_at"])


@dataclass(frozen=True)
class _Comparison:
    metric: str
    dofs: list[str]
    rows: list[_Row]
    reference: StoredRun | None
    best: dict[str, set[int]]  # DOF -> indices of the rows holding the smallest value

    def is_best(self, i: int, dof: str) -> bool:
        return i in self.best.get(dof, set())


def _ratio(value: float | None, ref: float | None) -> float | None:
    if value is None or ref is None or ref == 0.0:
        return None
    return value / ref


def _compare(runs: list[StoredRun], metric: str, reference: StoredRun | None) -> _Comparison:
    ref_values = reference.metrics[metric] if reference is not None else None
    dofs: dict[str, None] = {}
    rows = []
    for stored in runs:
        values = stored.metrics[metric]
        dofs.update(dict.fromkeys(values or {}))
        ratios = None
        if ref_values is not None and values is not None:
            ratios = {d: _ratio(values.get(d), ref_values.get(d)) for d in values}
        rows.append(_Row(stored, values, ratios))
    best: dict[str, set[int]] = {}
    for dof in dofs:
        column = {i: row.values[dof] for i, row in enumerate(rows) if row.values and dof in row.values}
        if len(column) >= 2:
            smallest = min(column.values())
            best[dof] = {i for i, v in column.items() if v == smallest}
    return _Comparison(metric, list(dofs), rows, reference, best)


def _collect(paths: Sequence[Path]) -> list[StoredRun]:
    """The runs named on the command line, each once, in the order given (a store's sorted)."""
    seen: dict[Path, StoredRun] = {}
    for path in paths:
        try:
            found = find_runs(path)
        except NotARunError as exc:
            raise _usage_error(str(exc)) from None
        if not found:
            raise _usage_error(f"{path}: no runs found")
        for stored in found:
            seen.setdefault(stored.path.resolve(), stored)
    return list(seen.values())


def _reference_run(path: Path | None) -> StoredRun | None:
    if path is None:
        return None
    try:
        found = find_runs(path)
    except NotARunError as exc:
        raise _usage_error(f"--reference: {exc}") from None
    if len(found) != 1:
        raise _usage_error(f"--reference: {path} must be one run directory (found {len(found)} runs)")
    if found[0].status != OK:
        raise _usage_error(f"--reference: {path} diverged, it has no metrics to compare with")
    return found[0]


def _ratio_text(r: float | None) -> str:
    return "n/a" if r is None else f"{r:.3g}"


def _value_cells(c: _Comparison, i: int, row: _Row, mark: Callable[[str], str]) -> list[str]:
    if row.values is None:
        return ["—"] * len(c.dofs)
    cells = []
    for dof in c.dofs:
        if dof not in row.values:
            cells.append("")
            continue
        text = sci(row.values[dof])
        cells.append(mark(text) if c.is_best(i, dof) else text)
    return cells


def _ratio_cells(c: _Comparison, row: _Row) -> list[str]:
    if row.ratios is None:
        return ["—"] * len(c.dofs)
    return [_ratio_text(row.ratios[d]) if d in row.ratios else "" for d in c.dofs]


def _render_table(c: _Comparison, console: Console) -> None:
    from rich.table import Table

    def grid(title: str) -> Table:
        table = Table(title=title, title_justify="left")
        for header in ("scenario", "controller", "status"):
            table.add_column(header, overflow="fold")
        for dof in c.dofs:
            table.add_column(dof, justify="right", overflow="fold")
        return table

    values = grid(f"{c.metric}  (* best per DOF)")
    for i, row in enumerate(c.rows):
        cells = _value_cells(c, i, row, lambda s: f"[bold]{s}*[/bold]")
        values.add_row(row.run.scenario, row.run.controller, row.status_text(), *cells)
    console.print(values)
    if c.reference is not None:
        ratios = grid(f"{c.metric} / {c.reference.scenario}/{c.reference.controller}")
        for row in c.rows:
            ratios.add_row(row.run.scenario, row.run.controller, row.status_text(), *_ratio_cells(c, row))
        console.print(ratios)


def _markdown_grid(c: _Comparison, lines: list[list[str]]) -> str:
    head = ["scenario", "controller", "status", *c.dofs]
    rule = ["---", "---", "---", *(["---:"] * len(c.dofs))]
    return "\n".join("| " + " | ".join(cells) + " |" for cells in [head, rule, *lines])


def _render_markdown(c: _Comparison) -> str:
    rows = [
        [r.run.scenario, r.run.controller, r.status_text(), *_value_cells(c, i, r, lambda s: f"**{s}**")]
        for i, r in enumerate(c.rows)
    ]
    text = f"{c.metric} (best per DOF in bold)\n\n{_markdown_grid(c, rows)}\n"
    if c.reference is not None:
        ratios = [[r.run.scenario, r.run.controller, r.status_text(), *_ratio_cells(c, r)] for r in c.rows]
        text += f"\n{c.metric} / {c.reference.scenario}/{c.reference.controller}\n\n{_markdown_grid(c, ratios)}\n"
    return text


def _render_csv(c: _Comparison) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    ratio_head = [f"ratio.{d}" for d in c.dofs] if c.reference is not None else []
    writer.writerow(["scenario", "controller", "status", "diverged_at", *c.dofs, *ratio_head])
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


def _render_json(c: _Comparison) -> str:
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
        "best": {dof: [c.rows[i].label for i in sorted(rows)] for dof, rows in c.best.items()},
    }
    return json.dumps(doc, indent=2)


_COMPARE_HELP = "\n\n".join(
    [
        "Tabulate a per-DOF indicator of stored runs: one row per run, one column per DOF. "
        "RUN is a run directory or a run store (every run under it).",
        "Values have three significant digits (4.09e-04) in table and markdown, where the smallest value of each "
        "DOF is marked (table: bold and a trailing *, markdown: bold). csv and json give the exact numbers of "
        "metrics.json; json also lists the best runs per DOF. A diverged run shows 'diverged at t=...'. With "
        "--reference, a second table gives run / reference per DOF.",
        "Example:  spacectl compare runs --metric rms_error --reference runs/case_a/ctc --format markdown",
    ]
)


@app.command(help=_COMPARE_HELP)
@_guarded
def compare(
    runs: Annotated[
        list[Path],
        typer.Argument(metavar="RUN", help="Run directories or run stores (every run under them).", show_default=False),
    ],
    metric: Annotated[Metric, typer.Option("--metric", help="Which indicator to tabulate.")] = Metric.rms_error,
    reference: Annotated[
        Path | None,
        typer.Option("--reference", metavar="RUN", help="Also show run / reference per DOF.", show_default=False),
    ] = None,
    output: Annotated[Format, typer.Option("--format", help="Output format.")] = Format.table,
) -> None:
    """`spacectl compare`: a per-DOF indicator of stored runs (help text: _COMPARE_HELP)."""
    comparison = _compare(_collect(runs), metric.value, _reference_run(reference))
    if output is Format.table:
        _render_table(comparison, _console())
    elif output is Format.markdown:
        typer.echo(_render_markdown(comparison), nl=False)
    elif output is Format.csv:
        typer.echo(_render_csv(comparison), nl=False)
    else:
        typer.echo(_render_json(comparison))


@app.command(
    help="Write the Markdown report of the paper's scenarios from a run store: our RMS indicators beside the "
    "paper's Tables 4-5, the Case D sweep, diverged runs and the paper's claims checked on our numbers.\n\n"
    "Given a sweep store (spacectl sweep), its report: box plots of the RMS errors per controller, the RMS error "
    "against each swept field, divergence and failure rates; -o x.html: one self-contained page, -o x.md: "
    "Markdown with its SVGs in x_figures/.\n\n"
    "Example:  spacectl report runs -o reports/paper.md"
)
@_guarded
def report(
    store: Annotated[
        Path, typer.Argument(help="A run store holding the paper's runs, or a sweep's.", show_default=False)
    ],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Write here (atomically) instead of stdout.")] = None,
) -> None:
    """`spacectl report`: render :func:`spacectl.report.render_markdown` (a sweep: spacectl.sweep.report)."""
    from .sweep.store import is_sweep_store

    if is_sweep_store(store):
        _sweep_report(store, out)
        return
    from .cli import _write_atomic
    from .report import render_markdown

    text = render_markdown(_collect([store]))
    if out is None:
        typer.echo(text, nl=False)
    else:
        _write_atomic(out, text)
        typer.echo(f"wrote {out}")


def _sweep_report(store: Path, out: Path | None) -> None:
    """A sweep store's report: Markdown on stdout, or ``-o`` report.html (self-contained) / report.md (+ SVGs)."""
    from .sweep.report import render, write_report

    if out is None:
        typer.echo(render(store), nl=False)
        return
    for path in write_report(store, out):
        typer.echo(f"wrote {path}")
