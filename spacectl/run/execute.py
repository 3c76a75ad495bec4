"""Running a sweep: the runs its store lacks, on any executor, then its summary.

:func:`run_sweep` is the whole sweep from Python::

    from spacectl.run.executors import ProcessExecutor
    from spacectl.run.expand import load_sweep
    from spacectl.run.execute import run_sweep

    sweep, _ = load_sweep("scenarios/sweeps/payload_mc.yaml")
    with ProcessExecutor(2) as executor:
        result = run_sweep(sweep, "sweeps", executor)
    result.frame          # the summary (spacectl.store.sweep_summary)

A script that starts a process pool (or a LocalCluster) runs it under ``if __name__ == "__main__":``:
workers are started by forkserver or spawn, which import the main module again.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..store.sweep import prepare, stored_runs
from ..store.sweep_summary import write_summary
from .executors import Executor, run_all
from .expand import Sweep
from .worker import Job, Outcome, run_job

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SweepResult", "plan", "run_prepared", "run_sweep"]


@dataclass
class SweepResult:
    """A sweep's directory, what this invocation ran, how many runs were already stored, and the summary."""

    root: Path
    outcomes: list[Outcome] = field(default_factory=list)
    skipped: int = 0
    frame: pd.DataFrame | None = None


def plan(sweep: Sweep, root: Path, command: Sequence[str] = ()) -> tuple[list[Job], int]:
    """The jobs for every (sample, controller) without a stored run, and how many are stored already."""
    done = stored_runs(root, sweep)
    fingerprint = sweep.fingerprint()
    jobs = [
        Job(
            root=os.fspath(root),
            scenario=os.fspath(sweep.scenario_path),
            fingerprint=fingerprint,
            sweep=sweep.name,
            sample=sample.id,
            values=sample.values,
            controller=controller,
            overrides=tuple(sweep.overrides(sample)),
            timeseries_every=sweep.timeseries_every,
            command=tuple(command),
        )
        for sample in sweep.samples
        for controller in sweep.controllers
        if (sample.id, controller) not in done
    ]
    return jobs, len(done)


def run_sweep(
    sweep: Sweep,
    out: str | os.PathLike[str],
    executor: Executor,
    *,
    resume: bool = False,
    started: Callable[[int, int], None] = lambda _todo, _stored: None,
    done: Callable[[Outcome], None] = lambda _outcome: None,
    command: Sequence[str] | None = None,
) -> SweepResult:
    """Run the sweep's missing runs on ``executor`` and write its summary (also when interrupted).

    ``started(todo, stored)`` is called once the plan is known, ``done(outcome)`` after each run.
    Raises :class:`~spacectl.store.sweep.SweepStoreError` when ``out`` holds another or a changed sweep.
    """
    root = prepare(sweep, out, resume)
    return run_prepared(sweep, root, executor, started=started, done=done, command=command)


def run_prepared(
    sweep: Sweep,
    root: Path,
    executor: Executor,
    *,
    started: Callable[[int, int], None] = lambda _todo, _stored: None,
    done: Callable[[Outcome], None] = lambda _outcome: None,
    command: Sequence[str] | None = None,
) -> SweepResult:
    """:func:`run_sweep` in a directory :func:`~spacectl.store.sweep.prepare` has made ready."""
    jobs, stored = plan(sweep, root, sys.argv if command is None else command)
    result = SweepResult(root, skipped=stored)
    started(len(jobs), stored)

    def finished(_job: Job, outcome: Outcome) -> None:
        result.outcomes.append(outcome)
        done(outcome)

    def errors() -> dict[tuple[str, str], str]:
        return {(o.sample, o.controller): o.error for o in result.outcomes if o.error}

    try:
        run_all(executor, run_job, jobs, finished)
    except BaseException:
        with contextlib.suppress(Exception):  # the summary of what is stored; never hides what stopped us
            write_summary(root, errors())
        raise
    result.frame = write_summary(root, errors())
    return result
