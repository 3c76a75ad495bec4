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
import dataclasses
import functools
import math
import os
import sys
import time
from collections import Counter, deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._version import __version__
from ..files.errors import exception_line
from ..sim.result import Status
from ..store.runs import store_root_problem
from ..store.sweep import open_sweep, read_manifest, store_state
from ..store.sweep_summary import summary_frame, write_summary
from ..store.sweep_table import TableWriter, set_aside
from .executors import Executor, ThreadExecutor, WorkerLost, cpu_workers
from .interrupts import GRACE, HARD_STOP, StopRequest, trapped
from .plan import Plan, PlanError, load_scenarios, plan_runs, plan_sweep
from .record import prepare_recording
from .worker import Job, Outcome, ScenarioRecipe, Watcher, land, make_remote_run, make_remote_runs, make_run, make_runs

if TYPE_CHECKING:
    import pandas as pd

    from ..scenario.resolve import Scenario
    from .expand import Sweep

__all__ = [
    "RunsInterrupted",
    "SweepInterrupted",
    "SweepResult",
    "execute",
    "run_prepared",
    "run_scenarios",
    "run_sweep",
    "run_threads",
]


def _nothing(_outcome: Outcome) -> None:
    pass


POLL = 0.1  # s: how often the loop looks at the stop request while runs are in progress
RETRIES = 1  # a run whose worker died is made again this many times, then left for --resume


BATCH = 32
"""Runs of one sweep made in one compiled loop at most (:func:`~spacectl.run.worker.make_runs`): a sweep's
jobs of one controller, consecutive samples, are given to a worker this many at a time, and the runs of a
planar robot under a built-in law step in lockstep in the structure-of-arrays loop
(:mod:`~spacectl.sim.planar_batch_loop`), bit for bit what each gives alone. Chosen by ``make bench``
(bench/bench_batch_loop.py, Case C's 10 s runs, ms per run alone and in lockstep at K = 16, 32, 64 on a
quiet 2-core machine: CTC 511, 260, 210, 206; CTC-SMC 128, 72, 53, 49; TDE-SMC 124, 52, 41, 40): the gain
levels off past 32, while each run's series are held until its batch ends (a worker cuts a batch to
:data:`~spacectl.sim.batch_loop.BATCH_BYTES` of them: 13 of Case C's CTC runs)."""


def execute(
    plan: Plan,
    executor: Executor,
    *,
    stop: StopRequest | None = None,
    watcher: Watcher | None = None,
    done: Callable[[Outcome], None] = _nothing,
    retrying: Callable[[Job, str], None] = lambda _job, _why: None,
    batch: int = 1,
    kept: Callable[[Outcome], Outcome] = lambda outcome: outcome,
) -> list[Outcome]:
    """Make the plan's runs to do on ``executor``, ``done(outcome)`` as each finishes; returns every job's
    outcome in the plan's order (those done before included), each as ``kept(outcome)`` (a sweep keeps no
    metrics: its rows hold them). An executor in this process is given the
    ``stop`` request and the ``watcher``; a pool or a cluster gets the jobs alone (pickled), and the loop
    carries the request out for it (:func:`_drive`). ``retrying(job, why)``: a run lost with its worker is
    made again. ``batch`` > 1: a sweep's runs of one controller are given to a worker up to that many at
    a time, made in lockstep where they share a compiled loop (:func:`~spacectl.run.worker.make_runs`). The
    workers of a remote executor (Dask) write nothing: each run comes back and is written here, before
    ``done`` (:func:`~spacectl.run.worker.land`)."""
    if executor.in_process:
        work = functools.partial(make_run, stop=stop, watcher=watcher)
        works = functools.partial(make_runs, stop=stop, watcher=watcher)
    else:
        work, works = make_remote_run, make_remote_runs
    todo = plan.todo
    if not executor.in_process:  # a worker elsewhere runs this version; one without the store ships its runs
        todo = [dataclasses.replace(job, version=__version__, ship=executor.remote) for job in todo]
    return plan.outcomes(
        _drive(
            executor, work, todo, stop, done, retrying, works=works, units=_units(todo, batch, executor.workers),
            kept=kept,
        )
    )  # fmt: skip


UNITS_PER_WORKER = 4
"""A group of runs is cut into at least this many units per worker (then into :data:`BATCH` at most), so that
every worker has work until the end, and a stop request or a lost worker costs a few runs."""


def _units(jobs: list[Job], batch: int, workers: int = 1) -> list[tuple[int, ...]]:
    """The jobs as units of work, by index: a sweep's jobs (a recipe) of one controller and one sweep, in the
    plan's order, up to ``batch`` at a time and at least :data:`UNITS_PER_WORKER` units per worker; every
    other job alone."""

    def key(job: Job) -> tuple[str, str] | None:
        if batch <= 1 or not isinstance(job.scenario, ScenarioRecipe):
            return None
        return (job.scenario.key, job.controller)

    sizes = Counter(k for k in map(key, jobs) if k is not None)
    units: list[list[int]] = []  # in the order of each unit's first job, filled as its jobs come
    last: dict[tuple[str, str], list[int]] = {}
    for i, job in enumerate(jobs):
        k = key(job)
        if k is None:
            units.append([i])
            continue
        size = max(1, min(batch, math.ceil(sizes[k] / (UNITS_PER_WORKER * max(1, workers)))))
        unit = last.get(k)
        if unit is None or len(unit) >= size:
            unit = last[k] = []
            units.append(unit)
        unit.append(i)
    return [tuple(unit) for unit in units]


def _drive(
    executor: Executor,
    work: Callable[[Job], Outcome],
    jobs: list[Job],
    stop: StopRequest | None,
    done: Callable[[Outcome], None],
    retrying: Callable[[Job, str], None],
    *,
    works: Callable[[tuple[Job, ...]], list[Outcome]] | None = None,
    units: list[tuple[int, ...]] | None = None,
    kept: Callable[[Outcome], Outcome] = lambda outcome: outcome,
) -> list[Outcome]:
    """Every unit of jobs (``units``, by index; each job alone by default) on ``executor`` (``work(job)`` for
    one job, ``works(jobs)`` for several), as many at
    once as it has workers (so that a unit submitted is a unit started). After a first signal no unit is
    submitted (``not run``); once the runs in progress are to be abandoned (a second signal, or the grace
    period over) the executor asks them to stop between chunks, and after
    :data:`~spacectl.run.interrupts.HARD_STOP` more seconds ends them. A unit whose worker died is made again
    (:data:`RETRIES`), then each of its jobs fails with the reason; a job never raises here. What is kept of
    each outcome once ``done`` has seen it: ``kept(outcome)``."""
    outcomes: dict[int, Outcome] = {}
    waiting = deque(units if units is not None else [(i,) for i in range(len(jobs))])
    running: dict[Any, tuple[tuple[int, ...], int]] = {}  # future -> (job indices, tries)
    abandoned_at: float | None = None
    ended = False

    def record(i: int, outcome: Outcome) -> None:
        outcome = land(jobs[i], outcome)  # a shipped run written here, once
        done(outcome)
        outcomes[i] = kept(outcome)

    def submit(unit: tuple[int, ...]) -> Any:
        if len(unit) == 1 or works is None:
            return executor.submit(work, jobs[unit[0]])
        return executor.submit(works, tuple(jobs[i] for i in unit))

    try:
        while waiting or running:
            if stop is not None and stop.no_new_runs():
                while waiting:
                    for i in waiting.popleft():
                        record(i, Outcome(jobs[i].name, jobs[i].controller, Status.NOT_RUN))
            while waiting and len(running) < executor.workers:
                unit = waiting.popleft()
                running[submit(unit)] = (unit, 0)
            if stop is not None and stop.abandon():
                if abandoned_at is None:
                    abandoned_at = time.monotonic()
                    executor.abandon()
                elif not ended and time.monotonic() - abandoned_at > HARD_STOP:
                    executor.terminate(list(running))
                    ended = True
            if not running:
                continue
            for future in executor.finished(list(running), POLL):
                unit, tries = running.pop(future)
                made, lost = _outcomes(future, [jobs[i] for i in unit], abandoned_at is not None)
                if lost is not None and tries < RETRIES and not (stop is not None and stop.no_new_runs()):
                    for i in unit:
                        retrying(jobs[i], lost)
                    running[submit(unit)] = (unit, tries + 1)
                    continue
                for i, outcome in zip(unit, made, strict=True):
                    if lost is not None and tries:
                        outcome = dataclasses.replace(outcome, error=f"{lost}, on each of {tries + 1} tries")
                    record(i, outcome)
    except BaseException:
        executor.terminate(list(running))
        raise
    return [outcomes[i] for i in range(len(jobs))]


def _outcomes(future: Any, unit: list[Job], abandoning: bool) -> tuple[list[Outcome], str | None]:
    """The outcomes of a finished future's jobs (one, or a batch's), and why its worker was lost (None: it
    was not)."""
    if len(unit) == 1:
        outcome, lost = _outcome(future, unit[0], abandoning)
        return [outcome], lost
    if not future.cancelled():
        try:
            return list(future.result()), None
        except Exception:
            pass  # said per job below
    made = [_outcome(future, job, abandoning) for job in unit]
    return [m[0] for m in made], made[0][1]


def _outcome(future: Any, job: Job, abandoning: bool) -> tuple[Outcome, str | None]:
    """The outcome of a finished future, and why its worker was lost (None: it was not)."""
    if future.cancelled():
        return Outcome(job.name, job.controller, Status.ABANDONED if abandoning else Status.NOT_RUN), None
    try:
        return future.result(), None
    except WorkerLost as exc:
        if abandoning:
            return Outcome(job.name, job.controller, Status.ABANDONED), None
        return Outcome(job.name, job.controller, Status.ERROR, error=str(exc)), str(exc)
    except Exception as exc:  # an executor's own failure (a Dask worker killed too often, ...): this run's
        return Outcome(job.name, job.controller, Status.ERROR, error=exception_line(exc)), None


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
    """A sweep's directory, what this invocation ran (each outcome without its metrics: the dataset has
    them), how many runs were already stored, the damaged runs it made again (``{"sample/controller":
    why}``), the summary ``summary.md`` was written from (:data:`~spacectl.store.sweep_summary.SUMMARY_COLUMNS`
    of each run) and, read when asked, :attr:`frame`."""

    root: Path
    outcomes: list[Outcome] = field(default_factory=list)
    skipped: int = 0
    damaged: dict[str, str] = field(default_factory=dict)
    summary: pd.DataFrame | None = None

    @functools.cached_property
    def frame(self) -> pd.DataFrame | None:
        """The sweep's table with every column (:func:`~spacectl.store.sweep_summary.summary_frame`), read from
        the store on first use (None before its summary is written): the parent never holds it while it runs."""
        if self.summary is None:
            return None
        return summary_frame(self.root, {(o.name, o.controller): o.error for o in self.outcomes if o.error})

    @property
    def unstored(self) -> list[Outcome]:
        """The runs of this invocation that are not stored (failed, lost, abandoned, not run): --resume's."""
        return [o for o in self.outcomes if not o.status.stored]


class SweepInterrupted(RunsInterrupted):
    """SIGINT or SIGTERM stopped :func:`run_sweep`: the runs in progress finished (or were abandoned), none
    started after, the summary was written; ``result``: the sweep as it stands."""

    def __init__(self, result: SweepResult, signum: int) -> None:
        self.result = result
        super().__init__(result.outcomes, signum)


def run_sweep(
    sweep: Sweep,
    out: str | os.PathLike[str],
    executor: Executor,
    *,
    resume: bool = False,
    started: Callable[[int, int], None] = lambda _todo, _stored: None,
    done: Callable[[Outcome], None] = _nothing,
    retrying: Callable[[Job, str], None] = lambda _job, _why: None,
    redoing: Callable[[dict[str, str]], None] = lambda _damaged: None,
    command: Sequence[str] | None = None,
    keep: Callable[[str, str], bool] | None = None,
    batch: int = BATCH,
    grace: float = GRACE,
) -> SweepResult:
    """Run the sweep's missing (and damaged) runs on ``executor`` and write its summary (also when interrupted).

    ``started(todo, stored)`` is called once the plan is known (after ``redoing({"sample/controller": why})``
    when damaged runs are to be made again), ``done(outcome)`` after each run, ``retrying(job, why)`` when a
    run lost with its worker is made again; ``keep(sample, controller)``: runs whose folder is written too
    (``--keep``). The store
    is locked while the sweep runs. Raises :class:`~spacectl.store.sweep.SweepStoreError` when ``out`` holds
    another or a changed sweep (or another process runs it), :class:`SweepInterrupted` after SIGINT or SIGTERM.
    ``batch``: runs of one controller given to a worker at a time, made in lockstep where they share a
    compiled loop (1: each alone; the results are the same, bit for bit). ``grace``: seconds the runs in
    progress may go on after a first SIGINT or SIGTERM before they are abandoned.
    """
    with open_sweep(sweep, out, resume) as root:
        return run_prepared(
            sweep, root, executor, started=started, done=done, retrying=retrying, redoing=redoing, command=command,
            keep=keep, batch=batch, grace=grace,
        )  # fmt: skip


def _bare(outcome: Outcome) -> Outcome:
    """An outcome without its metrics (its row of the dataset has them): what a sweep keeps of each run."""
    return outcome if outcome.metrics is None else dataclasses.replace(outcome, metrics=None)


def run_prepared(
    sweep: Sweep,
    root: Path,
    executor: Executor,
    *,
    started: Callable[[int, int], None] = lambda _todo, _stored: None,
    done: Callable[[Outcome], None] = _nothing,
    retrying: Callable[[Job, str], None] = lambda _job, _why: None,
    redoing: Callable[[dict[str, str]], None] = lambda _damaged: None,
    command: Sequence[str] | None = None,
    keep: Callable[[str, str], bool] | None = None,
    damaged_part: Callable[[str], None] = lambda _line: None,
    batch: int = BATCH,
    grace: float = GRACE,
) -> SweepResult:
    """:func:`run_sweep` in a directory :func:`~spacectl.store.sweep.open_sweep` has made ready (and locks).

    SIGINT and SIGTERM are requests while it runs (:mod:`spacectl.run.interrupts`): the runs in progress
    finish (at most ``grace`` seconds, then they are abandoned), none starts, the summary is written, then
    :class:`SweepInterrupted` is raised.

    Each run's row goes to the sweep's dataset (:class:`~spacectl.store.sweep_table.TableWriter`, in chunks,
    the last on every way out); a run folder is written only with ``store: full`` or where ``keep(sample,
    controller)`` (``--keep``). A damaged part of the dataset is set aside, ``damaged_part(line)`` told, and
    its runs made again."""
    with trapped(grace, hard_stop=False) as stop:  # from the first look at the store: a signal while planning counts
        man = read_manifest(root)
        state = store_state(root, man)
        for part in state.damaged_parts:  # its runs are missing: made again
            aside = set_aside(part)
            damaged_part(f"{part}; set aside as {aside.name}, its runs made again")
        plan = plan_sweep(sweep, root, sys.argv if command is None else command, state, keep)
        damaged = {f"{s}/{c}": why for (s, c), why in state.damaged.items()}
        result = SweepResult(root, skipped=len(plan.done), damaged=damaged)
        if result.damaged:
            redoing(result.damaged)
        started(len(plan.todo), len(plan.done))
        table = TableWriter(root, man, values={s.id: s.values for s in sweep.samples})
        del man, state  # what the parent holds while the runs go: the sweep, its plan, an outcome per run
        failed: dict[tuple[str, str], str] = {}

        def finished(outcome: Outcome) -> None:
            table.add(outcome.name, outcome.controller, outcome.status, outcome.metrics, outcome.error,
                      outcome.wall_time, outcome.compile_time)  # fmt: skip
            if outcome.error:
                failed[outcome.name, outcome.controller] = outcome.error
            done(outcome)

        try:
            made = execute(plan, executor, stop=stop, done=finished, retrying=retrying, batch=batch, kept=_bare)
        except BaseException:
            with contextlib.suppress(Exception):  # the runs gathered and the summary; never hides what stopped us
                table.close()
                write_summary(root, failed)
            raise
        table.close()
        result.outcomes = [o for i, o in enumerate(made) if i not in plan.done]
        result.summary = write_summary(root, failed)
    if stop.signum is not None:
        raise SweepInterrupted(result, stop.signum)
    return result
