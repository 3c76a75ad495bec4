"""Executing a plan (:mod:`spacectl.run.plan`): one loop over any executor (:mod:`spacectl.run.executors`),
each run made and stored by :func:`~spacectl.run.worker.make_run`.

- :func:`run_scenarios` (``spacectl.run_scenarios``) runs scenarios into a run store from Python, as
  ``spacectl run`` does; ``spacectl report`` and ``spacectl compare`` read the store::

      import spacectl

      outcomes = spacectl.run_scenarios("scenarios/paper/case_a.yaml", out="runs", controllers=["tde_smc"])
      [(o.label, o.status, o.path, o.max_rms_error) for o in outcomes]

- :func:`run_threads` is how ``spacectl run`` executes its plan: threads of this process (the compiled loop
  releases the GIL, numba ``nogil``, so runs use every core without starting and importing new processes),
  Ctrl-C as a request (:mod:`spacectl.run.interrupts`).
- :func:`run_sweep` is a whole sweep, on any executor (``spacectl sweep``: a process pool or Dask)::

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
import functools
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..store.runs import store_root_problem
from ..store.sweep import prepare
from ..store.sweep_summary import write_summary
from .executors import Executor, ThreadExecutor, cpu_workers, run_all
from .interrupts import StopRequest, trapped
from .plan import Plan, PlanError, load_scenarios, plan_runs, plan_sweep
from .record import prepare_recording
from .worker import Outcome, Watcher, make_run

if TYPE_CHECKING:
    import pandas as pd

    from ..scenario.resolve import Scenario
    from .expand import Sweep

__all__ = ["RunsInterrupted", "SweepResult", "execute", "run_prepared", "run_scenarios", "run_sweep", "run_threads"]


def _nothing(_outcome: Outcome) -> None:
    pass


def execute(
    plan: Plan,
    executor: Executor,
    *,
    stop: StopRequest | None = None,
    watcher: Watcher | None = None,
    done: Callable[[Outcome], None] = _nothing,
) -> list[Outcome]:
    """Make the plan's runs to do on ``executor``, ``done(outcome)`` as each finishes; returns every job's
    outcome in the plan's order (those done before included). An executor in this process is given the
    ``stop`` request and the ``watcher``; a pool or a cluster gets the jobs alone (pickled)."""
    work = functools.partial(make_run, stop=stop, watcher=watcher) if executor.in_process else make_run
    return plan.outcomes(run_all(executor, work, plan.todo, lambda _job, outcome: done(outcome)))


def run_threads(
    plan: Plan,
    jobs: int = 0,
    *,
    stop: StopRequest | None = None,
    watcher: Watcher | None = None,
    done: Callable[[Outcome], None] = _nothing,
) -> list[Outcome]:
    """:func:`execute` on ``jobs`` threads of this process (0: one per CPU), never more than runs to make;
    what storing needs besides the simulation is prepared on a core the runs leave idle."""
    todo = len(plan.todo)
    workers = max(1, min(cpu_workers(jobs), todo))
    if todo and workers < cpu_workers():
        prepare_recording()
    with ThreadExecutor(workers) as executor:
        return execute(plan, executor, stop=stop, watcher=watcher, done=done)


class RunsInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped :func:`run_scenarios`: the runs in progress finished (or were abandoned at
    a second signal), none started after; ``outcomes``: what became of each run, ``signum``: the signal."""

    def __init__(self, outcomes: list[Outcome], signum: int) -> None:
        self.outcomes, self.signum = outcomes, signum
        stored = sum(o.status.stored for o in outcomes)
        super().__init__(f"interrupted: {stored} runs stored, {len(outcomes) - stored} not")


def run_scenarios(
    scenarios: Scenario | str | os.PathLike[str] | Sequence[Scenario | str | os.PathLike[str]],
    out: str | os.PathLike[str] = "runs",
    *,
    controllers: Sequence[str] | None = None,
    force: bool = False,
    jobs: int | None = None,
) -> list[Outcome]:
    """Run every controller of the scenarios (or only ``controllers``) into the run store ``out``, as
    ``spacectl run`` does: each run stored as ``out/<scenario>/<controller>`` with its metrics, time
    series, resolved scenario and provenance, for ``spacectl report`` and ``spacectl compare``.

    ``scenarios``: a scenario (:func:`spacectl.load_scenario`'s) or a scenario file, or a sequence of them.
    A run already stored is not made again (status ``exists``) unless ``force``. ``jobs``: runs at once, on
    threads of this process (None or 0: one per CPU). Returns the outcome of every run in order (status,
    ``path``, ``metrics``, ``error``); a run that fails does not raise. Raises
    :class:`~spacectl.files.errors.SpacectlFileError` for invalid scenario files and :class:`PlanError` for
    runs that cannot be planned (an unknown controller, two scenarios of one name, an ``out`` that cannot
    be written), before anything runs; :class:`RunsInterrupted` after Ctrl-C or SIGTERM.
    """
    if (problem := store_root_problem(out)) is not None:
        raise PlanError(f"out {os.fspath(out)}: {problem}")
    if isinstance(scenarios, str | os.PathLike) or not isinstance(scenarios, Sequence):
        scenarios = [scenarios]
    files = load_scenarios([s for s in scenarios if isinstance(s, str | os.PathLike)])
    given = [files[os.fspath(s)] if isinstance(s, str | os.PathLike) else s for s in scenarios]
    plan = plan_runs(given, out, controllers or (), force=force, command=sys.argv)
    with trapped() as stop:
        outcomes = run_threads(plan, jobs or 0, stop=stop)
    if stop.signum is not None:
        raise RunsInterrupted(outcomes, stop.signum)
    return outcomes


# -- sweeps ---------------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """A sweep's directory, what this invocation ran, how many runs were already stored, and the summary."""

    root: Path
    outcomes: list[Outcome] = field(default_factory=list)
    skipped: int = 0
    frame: pd.DataFrame | None = None


def run_sweep(
    sweep: Sweep,
    out: str | os.PathLike[str],
    executor: Executor,
    *,
    resume: bool = False,
    started: Callable[[int, int], None] = lambda _todo, _stored: None,
    done: Callable[[Outcome], None] = _nothing,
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
    done: Callable[[Outcome], None] = _nothing,
    command: Sequence[str] | None = None,
) -> SweepResult:
    """:func:`run_sweep` in a directory :func:`~spacectl.store.sweep.prepare` has made ready."""
    plan = plan_sweep(sweep, root, sys.argv if command is None else command)
    result = SweepResult(root, skipped=len(plan.done))
    started(len(plan.todo), len(plan.done))

    def finished(outcome: Outcome) -> None:
        result.outcomes.append(outcome)
        done(outcome)

    def errors() -> dict[tuple[str, str], str]:
        return {(o.name, o.controller): o.error for o in result.outcomes if o.error}

    try:
        execute(plan, executor, done=finished)
    except BaseException:
        with contextlib.suppress(Exception):  # the summary of what is stored; never hides what stopped us
            write_summary(root, errors())
        raise
    result.frame = write_summary(root, errors())
    return result
