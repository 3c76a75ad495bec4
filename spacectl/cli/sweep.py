"""``spacectl sweep``: a sweep file's runs on a local process pool or a Dask cluster, resumable.

Importing this module registers the command on :data:`spacectl.cli.app.app`.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..run.exits import Exit, interrupted
from ..sim.result import Status
from .app import app, guarded, usage_error
from .shipped import FILE_HELP, shipped_path

if TYPE_CHECKING:
    from ..run.executors import Executor
    from ..run.worker import Outcome

__all__ = ["sweep"]

_SWEEP_HELP = "\n\n".join(
    [
        "Run a sweep file: every sample of its grid axes and seeded draws, for each of its controllers, stored in "
        "DIR/NAME/<sample>/<controller>/ with a manifest (sweep.json) and a summary (summary.parquet, summary.md).",
        "Everything is checked before anything runs (exit 2, nothing written). Runs go to a local process pool "
        "(--workers, one per CPU by default) or, with --scheduler tcp://host:8786, to a Dask cluster "
        "(pip install 'spacectl\\[dask]'; --scheduler local starts a LocalCluster of --workers processes). "
        "An interrupted sweep keeps every finished run: --resume runs exactly the missing ones, and refuses a "
        "sweep file or scenario changed since. Exits 0 when every run is ok, 1 when any diverged or failed, "
        "130 when interrupted. spacectl report DIR/NAME draws its figures.",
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

    def done(self, outcome: Outcome) -> None:
        self.failed += outcome.status == Status.ERROR
        self.diverged += outcome.status == Status.DIVERGED
        if outcome.error:
            line = f"error: {outcome.label}: {outcome.error}"
            if self.bar is not None:  # above the bar, which stays at the bottom
                self.bar.console.print(line, markup=False, highlight=False)
            else:
                typer.echo(line, err=True)
        if self.bar is not None and self.job is not None:
            self.bar.update(self.job, advance=1, failed=self.failed, diverged=self.diverged)


def _executor(workers: int, scheduler: str | None) -> Executor:
    from ..run.executors import DaskExecutor, ProcessExecutor

    if scheduler is None:
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers)


def _print_summary(frame, root: Path) -> None:
    from rich.table import Table

    from ..sim.metrics import sci
    from ..store.sweep_summary import controller_table
    from .app import console

    table = Table(title=f"{root}: max RMS error over the DOFs (ok runs)", title_justify="left")
    columns = ("controller", "runs", "ok", "diverged", "failed", "missing", "median", "p25", "p75", "min", "max")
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
) -> None:
    """`spacectl sweep` (help text: _SWEEP_HELP)."""
    from ..run.execute import run_prepared
    from ..run.expand import load_sweep
    from ..store.runs import store_root_problem
    from ..store.sweep import SweepStoreError, prepare

    if (problem := store_root_problem(out)) is not None:
        raise usage_error(f"--out {out}: {problem}")
    loaded, _ = load_sweep(sweep_file)
    try:
        root = prepare(loaded, out, resume)
    except SweepStoreError as exc:
        raise usage_error(str(exc)) from None
    progress = _Progress(show=not quiet)
    try:
        with _executor(workers, scheduler) as executor, progress.running():
            result = run_prepared(loaded, root, executor, started=progress.started, done=progress.done)
    except KeyboardInterrupt:
        typer.echo(
            f"interrupted: the finished runs are stored in {root}; "
            f"spacectl sweep {sweep_file} --out {out} --resume runs the rest",
            err=True,
        )
        raise typer.Exit(interrupted(signal.SIGINT)) from None
    frame = result.frame
    if not quiet and frame is not None:
        _print_summary(frame, root)
        typer.echo(f"wrote {root / 'summary.parquet'} and {root / 'summary.md'}")
    if frame is not None and (frame["status"] != Status.OK).any():
        raise typer.Exit(Exit.FAILED)
