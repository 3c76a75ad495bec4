"""``spacectl sweep``: a sweep file's runs on a local process pool or a Dask cluster, resumable.

Importing this module registers the command on :data:`spacectl.cli.app.app`.
"""

from __future__ import annotations

import contextlib
import shlex
import signal
from collections.abc import Callable, Iterator
from fnmatch import fnmatchcase
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..run.exits import Exit, interrupted
from ..run.interrupts import GRACE
from ..sim.result import Status
from .app import Grace, app, guarded, usage_error
from .shipped import FILE_HELP, shipped_path

if TYPE_CHECKING:
    from ..run.execute import SweepResult
    from ..run.executors import Executor
    from ..run.expand import Sweep
    from ..run.worker import Job, Outcome

__all__ = ["sweep"]

_SWEEP_HELP = "\n\n".join(
    [
        "Run a sweep file: every sample of its grid axes and seeded draws, for each of its controllers, stored in "
        "DIR/NAME/ as a row per run (results/, Parquet: the swept values and every metric) with a manifest "
        "(sweep.json) and a summary (summary.md); a folder per run (with its time series) only with store: full, "
        "or for the runs --keep names.",
        "Everything is checked before anything runs (exit 2, nothing written). Runs go to a local process pool "
        "(--workers, one per CPU by default) or, with --scheduler tcp://host:8786, to a Dask cluster "
        "(pip install 'spacectl\\[dask]'; --scheduler local starts a LocalCluster of --workers processes). "
        "Ctrl-C or SIGTERM lets the runs in progress finish (--grace seconds at most, then they are abandoned; "
        "again to abandon them at once), writes the summary and exits 130 (143). A run whose worker dies is "
        "made once more. --resume runs exactly the runs not stored, and the damaged ones again (a damaged part "
        "of results/ is named and set aside), and refuses a sweep file or scenario changed since; one sweep "
        "store is run by one spacectl at a time. Exits 0 when every run is ok, 1 when any diverged or "
        "failed. spacectl compare DIR/NAME gives the spread per controller, spacectl report DIR/NAME draws its "
        "figures.",
        "Example:  spacectl sweep scenarios/sweeps/payload_mc.yaml --out sweeps --workers 2",
    ]
)


class _Progress:
    """A rich progress bar on stderr: finished and failed runs, with an ETA; silent when not ``show``."""

    def __init__(self, show: bool) -> None:
        self.show = show
        self.bar = None
        self.job = None
        self.failed = self.diverged = 0

    @contextlib.contextmanager
    def running(self) -> Iterator[_Progress]:
        if not self.show:
            yield self
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        columns = (
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[failed]} failed, {task.fields[diverged]} diverged"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=Console(stderr=True)) as bar:
            self.bar = bar
            yield self

    def started(self, todo: int, stored: int) -> None:
        if self.bar is not None:
            name = f"sweep ({stored} stored before)" if stored else "sweep"
            self.job = self.bar.add_task(name, total=todo, failed=0, diverged=0)

    def say(self, line: str) -> None:
        """A line on stderr, above the bar when there is one (it stays at the bottom)."""
        if self.bar is not None:
            self.bar.console.print(line, markup=False, highlight=False)
        else:
            typer.echo(line, err=True)

    def retrying(self, job: Job, why: str) -> None:
        self.say(f"retrying {job.label}: {why}")

    def redoing(self, damaged: dict[str, str]) -> None:
        self.say(f"making {len(damaged)} damaged runs again:")
        for label, why in damaged.items():
            self.say(f"  {label}: {why}")

    def damaged_part(self, line: str) -> None:
        self.say(f"damaged: {line}")

    def done(self, outcome: Outcome) -> None:
        self.failed += outcome.status == Status.ERROR
        self.diverged += outcome.status == Status.DIVERGED
        if outcome.error:
            self.say(f"error: {outcome.label}: {outcome.error}")
        if self.bar is not None and self.job is not None:
            self.bar.update(self.job, advance=1, failed=self.failed, diverged=self.diverged)


def _executor(workers: int, scheduler: str | None) -> Executor:
    """The process pool, or the Dask cluster (refused as a usage error when it does not answer in time)."""
    from ..run.executors import CONNECT_TIMEOUT, DaskExecutor, ProcessExecutor

    if scheduler is None:
        return ProcessExecutor(workers)
    try:
        return DaskExecutor(scheduler, workers)
    except (OSError, TimeoutError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise usage_error(
            f"--scheduler {scheduler}: no Dask scheduler answered within {CONNECT_TIMEOUT:g} s ({reason})"
        ) from None


def _print_summary(frame, root: Path) -> None:
    from rich.table import Table

    from ..sim.metrics import sci
    from ..store.sweep_summary import CONTROLLER_COLUMNS, controller_table
    from .app import console

    table = Table(title=f"{root}: max RMS error over the DOFs (ok runs)", title_justify="left")
    columns = CONTROLLER_COLUMNS
    for c in columns:
        table.add_column(c, justify="left" if c == "controller" else "right")
    for row in controller_table(frame).to_dict("records"):
        table.add_row(*(sci(row[c]) if isinstance(row[c], float) else str(row[c] or "") for c in columns))
    console().print(table)


@app.command(help=_SWEEP_HELP)
@guarded
def sweep(
    sweep_file: Annotated[
        Path,
        typer.Argument(
            metavar="SWEEP", help=f"The sweep file: {FILE_HELP}.", callback=shipped_path, show_default=False
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", metavar="DIR", help="Where the sweep's directory goes.")] = Path(
        "sweeps"
    ),
    workers: Annotated[
        int, typer.Option("--workers", "-w", min=0, metavar="N", help="Worker processes; 0: one per CPU.")
    ] = 0,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            metavar="ADDRESS",
            help="A Dask scheduler (tcp://host:8786), or 'local' for a LocalCluster of --workers processes.",
            show_default=False,
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Finish an interrupted sweep: only the missing runs.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar and no summary table.")] = False,
    keep: Annotated[
        list[str] | None,
        typer.Option(
            "--keep",
            metavar="SELECTION",
            help="Also keep these runs' folders, with their time series (repeatable, or comma-separated): a "
            "sample id (s0042), a controller (tde_smc), SAMPLE/CONTROLLER (s0042/ctc); shell patterns (s00*).",
            show_default=False,
        ),
    ] = None,
    grace: Grace = GRACE,
) -> None:
    """`spacectl sweep` (help text: _SWEEP_HELP)."""
    from ..run.executors import scheduler_problem, stop_helpers
    from ..run.expand import load_sweep
    from ..store.runs import store_root_problem

    if (problem := store_root_problem(out)) is not None:
        raise usage_error(f"--out {out}: {problem}")
    if scheduler is not None and (problem := scheduler_problem(scheduler)) is not None:
        raise usage_error(f"--scheduler {scheduler}: {problem}")
    loaded, _ = load_sweep(sweep_file)
    kept = _keep(loaded, keep or [])
    again = shlex.join(["spacectl", "sweep", str(sweep_file), "--out", str(out), "--resume"])
    progress = _Progress(show=not quiet)
    try:
        _run(loaded, out, resume, _executor(workers, scheduler), progress, quiet, again, kept, grace)
    finally:
        stop_helpers()  # the forkserver and the resource tracker: no process outlives the command


def _keep(loaded: Sweep, selection: list[str]) -> Callable[[str, str], bool] | None:
    """``--keep``'s runs as a test of (sample, controller); an item that selects no run is a usage error."""
    items = [item.strip() for given in selection for item in given.split(",") if item.strip()]
    if not items:
        return None
    runs = [(s, c) for s in loaded.sample_ids for c in loaded.controllers]
    chosen: set[tuple[str, str]] = set()
    for item in items:
        sample, slash, controller = item.partition("/")
        if slash:
            found = {(s, c) for s, c in runs if fnmatchcase(s, sample) and fnmatchcase(c, controller)}
        else:
            found = {(s, c) for s, c in runs if fnmatchcase(s, item) or fnmatchcase(c, item)}
        if not found:
            raise usage_error(
                f"--keep {item}: no run of the sweep (its samples are {loaded.sample_ids[0]}..."
                f"{loaded.sample_ids[-1]}, its controllers {', '.join(loaded.controllers)})"
            )
        chosen |= found
    return lambda sample, controller: (sample, controller) in chosen


def _run(
    loaded: Sweep, out: Path, resume: bool, executor: Executor, progress: _Progress, quiet: bool, again: str,
    keep: Callable[[str, str], bool] | None = None, grace: float = GRACE,
) -> None:  # fmt: skip
    """The sweep on ``executor`` (already reached: before anything is written), then its summary and exit;
    after a first signal the runs in progress have ``grace`` seconds."""
    from ..run.execute import SweepInterrupted, run_prepared
    from ..store.sweep import SweepStoreError, open_sweep

    with executor:
        try:
            with open_sweep(loaded, out, resume) as root, progress.running():
                result = run_prepared(
                    loaded, root, executor, started=progress.started, done=progress.done,
                    retrying=progress.retrying, redoing=progress.redoing, keep=keep,
                    damaged_part=progress.damaged_part, grace=grace,
                )  # fmt: skip
        except SweepStoreError as exc:
            raise usage_error(str(exc)) from None
        except SweepInterrupted as exc:
            _finish(exc.result, quiet)
            stored = sum(o.status.stored for o in exc.result.outcomes)
            name = signal.Signals(exc.signum).name
            typer.echo(
                f"interrupted ({name}): {stored} runs stored in this run, {len(exc.result.unstored)} not; "
                f"the finished runs are in {exc.result.root}; {again} runs the rest",
                err=True,
            )
            raise typer.Exit(interrupted(exc.signum)) from None
    _finish(result, quiet)
    if result.unstored:
        typer.echo(f"{len(result.unstored)} runs not stored: {again} makes them again", err=True)
    if result.summary is not None and (result.summary["status"] != Status.OK).any():
        raise typer.Exit(Exit.FAILED)


def _finish(result: SweepResult, quiet: bool) -> None:
    """The summary table (unless ``quiet``) and where the summary files are."""
    if not quiet and result.summary is not None:
        _print_summary(result.summary, result.root)
        typer.echo(f"wrote {result.root / 'results'} (a row per run) and {result.root / 'summary.md'}")
