"""``spacectl run`` (scenarios -> the run store), ``spacectl compare`` (stored runs -> a table) and
``spacectl report`` (stored runs -> an HTML or Markdown report): the command-line surface only.

Importing this module registers these commands on :data:`spacectl.cli.app.app`. The runs are planned and
made by :mod:`spacectl.run.plan` and :mod:`spacectl.run.execute` (as :func:`spacectl.run_scenarios` makes
them), the tables computed by :mod:`spacectl.views.compare` (printed by :mod:`spacectl.views.compare_text`),
the report by :mod:`spacectl.views.report`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..run.exits import Exit, for_runs
from ..run.interrupts import GRACE
from ..sim.metrics import INDICATORS, sci
from ..sim.result import Status
from ..store.runs import NotARunError, StoredRun, find_runs, store_root_problem
from .app import Grace, app, console, guarded, usage_error
from .progress import CompileNotice, RunProgress
from .shipped import FILE_HELP, shipped_paths
from .stored import BROKEN_HELP, RunPaths, SkipBroken, collect_runs, say_broken

if TYPE_CHECKING:
    from rich.console import Console

    from ..run.interrupts import StopRequest
    from ..run.plan import Plan
    from ..run.worker import Outcome

__all__ = ["compare", "report", "run"]


# == run ==================================================================================================


_SUMMARY_COLUMNS = ("scenario", "controller", "status", "diverged_at", "max RMS error", "wall", "compile", "path")
_NUMERIC = {"diverged_at", "max RMS error", "wall", "compile"}


def _summary(outcomes: list[Outcome], console: Console) -> None:
    from rich.markup import escape
    from rich.table import Table

    table = Table()
    for header in _SUMMARY_COLUMNS:
        table.add_column(header, justify="right" if header in _NUMERIC else "left", overflow="fold")
    for o in outcomes:
        table.add_row(
            o.name,
            o.controller,
            str(o.status),
            "" if o.diverged_at is None else f"{o.diverged_at:g} s",
            "" if o.max_rms_error is None else sci(o.max_rms_error),
            "" if o.wall_time is None else f"{o.wall_time:.2f} s",
            "" if o.compile_time is None else f"{o.compile_time:.2f} s",
            escape(o.path or ""),
        )
    console.print(table)


_RUN_HELP = "\n\n".join(
    [
        "Run every controller of every scenario (or only the -c ones) and store each run in DIR/SCENARIO/CONTROLLER.",
        "All scenarios are checked before anything runs: any problem exits 2 and writes nothing. A run already in "
        "the store is an error for that run unless --force (the other runs still run). Each run directory holds "
        "metrics.json, timeseries.parquet, scenario.yaml and provenance.json and appears atomically, complete. "
        "Progress goes to stderr (a live display on a terminal, a line per run otherwise; none with --quiet), the "
        "summary to stdout. Ctrl-C (or SIGTERM) stops new runs from starting and lets the ones in progress "
        "finish; a second one abandons them; only complete runs are ever stored. Exits 0 when every run is ok, 1 "
        "when any diverged or failed, 2 on invalid input, 3 when runs were already stored (and nothing else went "
        "wrong), 130 (143 for SIGTERM) when interrupted.",
        "Example:  spacectl run paper:case_a scenarios/paper/case_b.yaml -c tde_smc --out runs -j 2",
    ]
)


@app.command(help=_RUN_HELP)
@guarded
def run(
    scenarios: Annotated[
        list[Path],
        typer.Argument(
            metavar="SCENARIO", help=f"Scenario files to run: {FILE_HELP}.", callback=shipped_paths, show_default=False
        ),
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
    out: Annotated[Path, typer.Option("--out", "-o", metavar="DIR", help="Run store to write.")] = Path("runs"),
    force: Annotated[bool, typer.Option("--force", help="Replace runs that are already stored.")] = False,
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", min=0, metavar="N", help="Runs in parallel (threads); 0: one per CPU.")
    ] = 0,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress and no summary table (errors are still said).")
    ] = False,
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
    grace: Grace = GRACE,
) -> None:
    """`spacectl run`: scenarios into the run store (help text: _RUN_HELP)."""
    if (problem := store_root_problem(out)) is not None:
        raise usage_error(f"--out {out}: {problem}")
    from ..run.plan import PlanError, load_scenarios, plan_runs
    from ..scenario.overrides import parse_assignments

    with CompileNotice(show=not quiet) as notice:  # the first run compiles, from the checks of the scenarios on
        loaded = load_scenarios(scenarios, parse_assignments(assignments or []))
        try:
            plan = plan_runs(list(loaded.values()), out, controller or [], force=force, command=sys.argv)
        except PlanError as exc:
            raise usage_error(str(exc)) from None
        outcomes, stop = _run_planned(plan, jobs, quiet, notice, grace)
    if not quiet:
        _summary(outcomes, console())
    if stop.signum is not None:
        _interrupted(outcomes, stop)
    if (code := for_runs(o.status for o in outcomes)) is not Exit.OK:
        raise typer.Exit(code)


def _run_planned(
    plan: Plan, jobs: int, quiet: bool, notice: CompileNotice, grace: float
) -> tuple[list[Outcome], StopRequest]:
    """The planned runs made on threads, their progress shown (not with ``quiet``); an error always said;
    after a first signal the runs in progress have ``grace`` seconds."""
    from ..run.execute import run_threads
    from ..run.interrupts import trapped

    with RunProgress(len(plan.todo), show=not quiet, notice=notice) as display, trapped(grace) as stop:

        def said(outcome: Outcome) -> None:
            if outcome.error:
                display.say(f"error: {outcome.label}: {outcome.error}")

        for outcome in plan.done.values():
            said(outcome)
        outcomes = run_threads(plan, jobs, stop=stop, watcher=display, done=said)
    return outcomes, stop


def _interrupted(outcomes: list[Outcome], stop: StopRequest) -> None:
    """Say what an interrupt left stored and what not, then exit 128 + the signal."""
    import signal

    stored = [o for o in outcomes if o.path and o.status.stored]
    missing = [o for o in outcomes if o.status in (Status.NOT_RUN, Status.ABANDONED)]
    name = signal.Signals(stop.signum).name
    typer.echo(f"interrupted ({name}): {len(stored)} runs stored, {len(missing)} not stored", err=True)
    for o in missing:
        typer.echo(f"  {o.label}: {o.status}", err=True)
    raise typer.Exit(stop.exit_code)


# == compare ==============================================================================================


Metric = Enum("Metric", {i.name: i.name for i in INDICATORS}, type=str)  # type: ignore[misc]
"""Per-DOF indicators of ``metrics.json`` that compare can tabulate (:data:`spacectl.sim.metrics.INDICATORS`);
``sig.<name>``, a law's signal, is parsed by :func:`_metric`."""


def _metric(value: str) -> str:
    """An indicator of ``metrics.json`` or ``sig.<name>``, a law's signal (its RMS over the time series)."""
    from ..files.names import SIGNAL_NAME  # not control's: compare never imports numba
    from ..sim.result import SIGNAL_PREFIX

    if value in Metric.__members__ or (
        value.startswith(SIGNAL_PREFIX) and SIGNAL_NAME.fullmatch(value.removeprefix(SIGNAL_PREFIX))
    ):
        return value
    known = ", ".join(Metric.__members__)
    raise typer.BadParameter(f"{value!r} is none of {known}, nor sig.<name> (a law's signal: sig.s, sig.N_hat)")


class Format(str, Enum):
    """Output formats of compare."""

    table = "table"
    markdown = "markdown"
    csv = "csv"
    json = "json"


def _reference_run(path: Path | None) -> StoredRun | None:
    if path is None:
        return None
    try:
        found = find_runs(path)
    except NotARunError as exc:  # a broken reference too: the comparison is relative to it
        raise usage_error(f"--reference: {' / '.join(str(exc).splitlines())}") from None
    if len(found) != 1:
        raise usage_error(f"--reference: {path} must be one run directory (found {len(found)} runs)")
    if found[0].status != Status.OK:
        raise usage_error(f"--reference: {path} diverged, it has no metrics to compare with")
    return found[0]


_COMPARE_HELP = "\n\n".join(
    [
        "Tabulate a per-DOF indicator of stored runs: one row per run, one column per DOF, units in the headers. "
        "RUN is a run directory or a run store (every run under it). A table wider than the terminal turns to one "
        "row per DOF and one column per run, split into as many tables as it takes to fit.",
        "Values have three significant digits (4.09e-04) in table and markdown, where the smallest value of each "
        "DOF among the runs of one scenario is marked (table: bold and a trailing *, markdown: bold): the best "
        "for an error, only the smallest for an input. csv and json give the exact numbers of metrics.json; json "
        "also lists the marked runs per DOF (under best, or smallest for an indicator of the input). A diverged "
        "run shows 'diverged at t = ...', a run stored before an indicator existed 'not stored'. The indicators "
        "and their units: spacectl list. With --reference, a second table gives run / reference per DOF.",
        "A sweep store (spacectl sweep's DIR/NAME) is compared on its own, per controller: the runs and what "
        "became of them (ok, diverged, failed, missing, corrupt), then over the ok runs the indicator's largest "
        "value over the DOFs as its median, 5/25/75/95 % quantiles, least and worst, and the worst run's sample "
        "with its swept values.",
        BROKEN_HELP,
        "Example:  spacectl compare runs --metric rms_error --reference runs/case_a/ctc --format markdown",
    ]
)


@app.command(help=_COMPARE_HELP)
@guarded
def compare(
    runs: RunPaths,
    metric: Annotated[
        str,
        typer.Option(
            "--metric",
            parser=_metric,
            metavar="[rms_error|rms_input|peak_error|final_error|sig.NAME]",
            help="Which indicator to tabulate; sig.NAME: the RMS of a law's signal over the stored series (sig.s).",
        ),
    ] = "rms_error",
    reference: Annotated[
        Path | None,
        typer.Option("--reference", metavar="RUN", help="Also show run / reference per DOF.", show_default=False),
    ] = None,
    output: Annotated[Format, typer.Option("--format", help="Output format.")] = Format.table,
    skip_broken: SkipBroken = False,
) -> None:
    """`spacectl compare`: a per-DOF indicator of stored runs (help text: _COMPARE_HELP)."""
    from ..store.sweep import is_sweep_store
    from ..views.compare import NoSignalError
    from ..views.compare import compare as tabulate
    from ..views.compare_text import render_csv, render_json, render_markdown, render_terminal

    if any(is_sweep_store(path) for path in runs):
        _compare_sweep(runs, metric, reference, output, skip_broken)
        return
    ref = _reference_run(reference)
    stored, failed = collect_runs(runs, skip_broken)
    try:
        comparison = tabulate(stored, metric, ref)
    except NoSignalError as exc:
        raise usage_error(str(exc)) from None
    _emit(output, comparison, render_terminal, (render_markdown, render_csv, render_json))
    if failed:
        raise typer.Exit(Exit.BROKEN)


def _emit(output: Format, comparison: Any, terminal: Callable, texts: tuple[Callable, Callable, Callable]) -> None:
    """A comparison in the format asked for: ``terminal(comparison, console)``, else the text of ``texts``
    (markdown, csv, json)."""
    if output is Format.table:
        terminal(comparison, console())
        return
    markdown, csv, json = texts
    text = {Format.markdown: markdown, Format.csv: csv}.get(output, json)(comparison)
    typer.echo(text, nl=output is Format.json)


def _compare_sweep(runs: list[Path], metric: str, reference: Path | None, output: Format, skip_broken: bool) -> None:
    """compare of a sweep store: the spread per controller (:mod:`spacectl.views.compare_sweep`)."""
    from ..views.compare_sweep import compare_sweep, sweep_csv, sweep_json, sweep_markdown, sweep_terminal

    if len(runs) != 1:
        raise usage_error("a sweep store is compared on its own: spacectl compare SWEEP_DIR")
    if reference is not None:
        raise usage_error("--reference: a sweep store is compared per controller, not against one run")
    if metric not in Metric.__members__:
        raise usage_error(
            f"--metric {metric}: a sweep's table holds the indicators, not the law's signals; "
            "compare a run kept with spacectl sweep --keep"
        )
    comparison = compare_sweep(runs[0], metric)
    say_broken(comparison.damaged, skip_broken)
    _emit(output, comparison, sweep_terminal, (sweep_markdown, sweep_csv, sweep_json))
    if comparison.damaged and not skip_broken:
        raise typer.Exit(Exit.BROKEN)


_REPORT_HELP = "\n\n".join(
    [
        "Write the report of stored runs: RUN is any mix of run stores and run directories; the format follows "
        "the suffix of FILE (.html: one self-contained page; .md: Markdown with its figures as SVG files in "
        "FILE's folder, in <stem>_figures/). The store is only read, never re-simulated.",
        "Per scenario: RMS error and input tables (Tables 4-5 style), peak and final error, figures of the "
        "error, the inputs, the reference and the robot, the settings and the provenance of every run. When "
        "runs of the shipped paper scenarios are present (identified by their scenario hash, not their name), "
        "a section puts them beside the paper's Tables 4-5 and judges the paper's claims on them.",
        "A sweep store (spacectl sweep) is reported on its own: box plots of RMS per controller, RMS against "
        "each swept field, and the divergence and failure rates.",
        "More runs than --max-runs (default 200) are refused before any time series is read, exit 2: the "
        "report draws every run (for a sweep, report its store).",
        "A broken run (see spacectl compare --help; here also one without its time series) is named on stderr "
        "and nothing is written, exit 2; with --skip-broken the report is written of the other runs and says "
        "which runs it skipped and why.",
        "Example:  spacectl report runs/paper -o reports/paper.html --title 'The paper cases'",
    ]
)


@app.command(help=_REPORT_HELP)
@guarded
def report(
    runs: RunPaths,
    out: Annotated[
        Path, typer.Option("--out", "-o", metavar="FILE", help="FILE.html or FILE.md to write.", show_default=False)
    ],
    title: Annotated[str | None, typer.Option("--title", help="The report's title.", show_default=False)] = None,
    skip_broken: SkipBroken = False,
    max_runs: Annotated[
        int | None,
        typer.Option(
            "--max-runs",
            metavar="N",
            min=1,
            help="Refuse to report more than N runs (default 200): a report draws every run; a sweep store's "
            "report summarises any number.",
            show_default=False,
        ),
    ] = None,
    law_cost: Annotated[
        list[Path] | None,
        typer.Option(
            "--law-cost",
            metavar="FILE",
            help="A spacectl bench-law JSON file (repeatable): a 'Cost of each law' table beside the accuracy.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """`spacectl report`: :func:`spacectl.views.report.write_report`, or :mod:`spacectl.views.report.sweep` for a sweep
    store (help text: _REPORT_HELP)."""
    from ..store.sweep import is_sweep_store
    from ..views.report import BrokenRunsError, ReportError, report_format, write_report

    if any(is_sweep_store(path) for path in runs):
        if len(runs) != 1:
            raise usage_error("a sweep store is reported on its own: spacectl report SWEEP_DIR -o FILE")
        _sweep_report(runs[0], out, skip_broken)
        return
    try:
        kind = report_format(out)
        for path in runs:
            if not path.exists():
                raise ReportError(f"{path}: no such run or store")
        limit = {} if max_runs is None else {"max_runs": max_runs}
        written = write_report(
            runs, out, kind, title=title, skip_broken=skip_broken, skipped=lambda b: say_broken([b], True),
            law_cost=law_cost or [], **limit,
        )  # fmt: skip
    except BrokenRunsError as exc:
        say_broken(exc.broken, skip_broken=False)
        raise typer.Exit(Exit.BROKEN) from None
    except ReportError as exc:
        raise usage_error(str(exc)) from None
    typer.echo(f"wrote {', '.join(map(str, written))}")


def _sweep_report(store: Path, out: Path, skip_broken: bool) -> None:
    """A sweep store's report: FILE.html (self-contained) or FILE.md (with its SVG figures); its broken runs
    as for any store (exit 2 and nothing written, or skipped and shown as corrupt with --skip-broken)."""
    from ..views.report.sweep import BrokenSweepError, write_report

    try:
        written = write_report(store, out, skip_broken=skip_broken, skipped=lambda b: say_broken([b], True))
    except BrokenSweepError as exc:
        say_broken(exc.broken, skip_broken=False)
        raise typer.Exit(Exit.BROKEN) from None
    for path in written:
        typer.echo(f"wrote {path}")
