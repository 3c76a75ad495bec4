"""Stored runs named on a command line (``compare``, ``report``, ``baseline``, ``check``): found, the broken
ones said on stderr, and ``--skip-broken``."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer

from ..run.exits import Exit
from ..store.runs import BrokenRun, NotARunError, StoredRun, StoreScan, scan_runs
from .app import usage_error

__all__ = ["BROKEN_HELP", "RunPaths", "SkipBroken", "collect_runs", "say_broken", "scan_stored"]

BROKEN_HELP = (
    "A run's identity is its place in the store (DIR/SCENARIO/CONTROLLER). A run whose files are missing, "
    "not strict JSON (NaN, Infinity), disagree with that place or with each other (status and numbers), or hold "
    "negative or non-finite indicators is broken: each is named on stderr with the reason, the others are still "
    "used, and the exit status is 2; --skip-broken says 'skipped:' instead and goes on (exit 0)."
)
RunPaths = Annotated[
    list[Path],
    typer.Argument(metavar="RUN", help="Run directories or run stores (every run under them).", show_default=False),
]
"""A command's stored runs: run directories or stores, as compare, report, baseline and check take them."""
SkipBroken = Annotated[
    bool, typer.Option("--skip-broken", help="Skip broken runs (still named on stderr) instead of exiting 2.")
]


def scan_stored(paths: Sequence[Path]) -> tuple[list[StoredRun], list[BrokenRun | str]]:
    """The sound runs named on the command line, each once, in the order given (a store's sorted; a sweep
    store's rows of its dataset too: :mod:`spacectl.store.sweep_rows`), and the broken ones (and a sweep
    dataset's damaged parts, one line each)."""
    from ..store.sweep import is_sweep_store
    from ..store.sweep_rows import dataset_runs

    seen: dict[Path, StoredRun] = {}
    broken: list[BrokenRun | str] = []
    for path in paths:
        rows, damaged = dataset_runs(path) if is_sweep_store(path) else ([], [])  # a sweep's rows without folders
        broken += map(str, damaged)
        try:
            found = scan_runs(path)
        except NotARunError as exc:
            if not rows:
                raise usage_error(str(exc)) from None
            found = StoreScan([], [])
        if not found.runs and not found.broken and not rows:
            raise usage_error(f"{path}: no runs found")
        broken += found.broken
        for stored in [*found.runs, *rows]:
            seen.setdefault(stored.path.resolve(), stored)
    return list(seen.values()), broken


def say_broken(broken: Sequence[BrokenRun | str], skip_broken: bool) -> None:
    """One stderr line per broken run: ``error: PATH: reason``, or ``skipped: ...`` with --skip-broken."""
    for b in broken:
        typer.echo(f"{'skipped' if skip_broken else 'error'}: {b}", err=True)


def collect_runs(paths: Sequence[Path], skip_broken: bool = False) -> tuple[list[StoredRun], bool]:
    """:func:`scan_stored`, the broken runs said on stderr; whether the command must end with
    :attr:`Exit.BROKEN <spacectl.run.exits.Exit>` (broken runs and no --skip-broken). Exits so at once when no
    sound run is left."""
    runs, broken = scan_stored(paths)
    say_broken(broken, skip_broken)
    if not runs:  # every run named is broken: nothing to show
        raise typer.Exit(Exit.BROKEN)
    return runs, bool(broken) and not skip_broken
