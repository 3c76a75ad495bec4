"""One run made on a worker (a thread of this process, a pool process or a Dask worker): a :class:`Job` in,
an :class:`Outcome` out. ``spacectl run``, ``spacectl sweep`` and :func:`spacectl.run_scenarios` all make
their runs with :func:`make_run`.

A job names its scenario either resolved (a :class:`~spacectl.scenario.resolve.Scenario`: threads of the
process that loaded it) or as a :class:`ScenarioRecipe` (a sweep's checked document and the sample's
overrides: a worker process or machine resolves it, never opening the scenario files). The worker writes
the run directory itself and returns only the outcome (status and metrics), so nothing bigger than a
metrics record crosses back between processes or machines. A Dask worker on another machine needs the
store at the same path (a shared file system).
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ..files.errors import SpacectlFileError, exception_line
from ..files.yamlio import parse_yaml
from ..model import jitcache as _jitcache  # noqa: F401  (numba's cache location, before any kernel module)
from ..scenario.load import ScenarioSource
from ..scenario.overrides import Override
from ..sim.loop import Interrupted
from ..sim.result import Status
from ..store.runs import RunExists
from .executors import abandon_requested
from .record import Recorded, record_run, store_run

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress
    from .interrupts import StopRequest

__all__ = [
    "Job",
    "Outcome",
    "ScenarioRecipe",
    "Watcher",
    "exists_error",
    "make_remote_run",
    "make_remote_runs",
    "make_run",
    "make_runs",
]


@dataclass(frozen=True, eq=False)
class ScenarioRecipe:
    """A scenario as a worker elsewhere gets it: the base scenario's resolved document as the sweep checked
    it (``text``: every ``extends:`` applied, the robot inline, as YAML), the sample's overrides, and ``key``
    (a sweep's fingerprint), under which each worker process parses the text once. A worker never opens the
    scenario or robot files, so a file edited while the sweep runs changes nothing of it: its runs are those
    of the documents the sweep checked, whose hashes its manifest records. ``source`` and ``robot_file``
    (the files the document came from) are only recorded in the runs' provenance."""

    text: str
    overrides: tuple[Override, ...] = ()
    key: str = ""
    source: str = "<sweep>"
    robot_file: str | None = None

    def load(self) -> Scenario:
        """The resolved scenario; raises :class:`SpacectlFileError` as :func:`spacectl.load_scenario` does."""
        source = _SOURCES.get(self.key)
        if source is None:
            if len(_SOURCES) >= 8:  # a long-lived Dask worker serves sweep after sweep
                _SOURCES.clear()
            source = _SOURCES[self.key] = ScenarioSource(self.source, located=parse_yaml(self.text, self.source))
        scenario = source.load(self.overrides)
        robot_file = None if self.robot_file is None else Path(self.robot_file)
        return dataclasses.replace(scenario, documents=(Path(self.source),), robot_file=robot_file)


_SOURCES: dict[str, ScenarioSource] = {}  # per worker process: each sweep's document parsed once


@dataclass(frozen=True, eq=False)
class Job:
    """One run to make: a scenario, a controller, and its place in a store, ``root/name/controller``."""

    scenario: Scenario | ScenarioRecipe
    controller: str
    root: str  # the run store (spacectl run), or the sweep's directory
    name: str  # the run's folder under root: the scenario's name, or the sweep sample's id
    force: bool = False  # replace a stored run
    timeseries_every: int | None = 1  # what the store keeps of the time series (None: nothing)
    provenance: dict[str, Any] | None = None  # more provenance (a sweep's record of the sample)
    command: tuple[str, ...] = ()  # the command line the run was asked for, for its provenance

    @property
    def label(self) -> str:
        """``name/controller``: the run as the progress and the summaries name it."""
        return f"{self.name}/{self.controller}"


@dataclass(frozen=True)
class Outcome:
    """What became of a job: its status, and the stored run's place and metrics (``metrics.json``), or the
    reason it is not stored (``error``)."""

    name: str  # the run's folder under the store: the scenario's name, or the sweep sample's id
    controller: str
    status: Status
    path: str | None = None  # the run directory, when stored (or found already stored)
    metrics: dict[str, Any] | None = None  # metrics.json, as stored
    wall_time: float | None = None  # the simulation alone (s)
    compile_time: float | None = None  # compiling or loading the loop first (s)
    elapsed: float | None = None  # the whole job on the worker: load, simulate, store (s)
    error: str | None = None  # why it is not stored, in one line

    @property
    def label(self) -> str:
        return f"{self.name}/{self.controller}"

    @property
    def diverged_at(self) -> float | None:
        return None if self.metrics is None else self.metrics["diverged_at"]

    @property
    def max_rms_error(self) -> float | None:
        """The largest RMS tracking error over the DOFs (Eq. 43), m or rad; None unless ok."""
        errors = (self.metrics or {}).get("rms_error")
        return max(errors.values()) if errors else None


class Watcher(Protocol):
    """What shows the runs of this process as they go (``spacectl run``'s display)."""

    def tracker(self, label: str, duration: float) -> Progress:
        """The ``progress(phase, t)`` callback of one run (:func:`spacectl.sim.loop.closed_loop`)."""

    def finished(self, tracker: Progress, outcome: Outcome) -> None:
        """The run of ``tracker`` is over."""


def exists_error(path: str | os.PathLike[str]) -> str:
    """Why a run already stored was not made again: the outcome's ``error``, whoever finds it (the plan, before
    anything runs, or the store, when another process stored it since)."""
    return f"{os.fspath(path)} exists, use --force"


def make_run(job: Job, stop: StopRequest | None = None, watcher: Watcher | None = None) -> Outcome:
    """Make and store one run; never raises for a run that fails (the outcome says why). Asked to ``stop``
    before it starts, it does not start (not run); abandoned while it runs, nothing of it is stored."""
    if stop is not None and stop.no_new_runs():
        return Outcome(job.name, job.controller, Status.NOT_RUN)
    start = time.perf_counter()
    tracker: Progress | None = None
    try:
        scenario = job.scenario.load() if isinstance(job.scenario, ScenarioRecipe) else job.scenario
        if watcher is not None:
            tracker = watcher.tracker(job.label, scenario.spec.simulation.duration)
        outcome = _record(job, scenario, tracker, None if stop is None else stop.abandon, start)
    except Exception as exc:
        outcome = _failed(job, exc, start)
    if watcher is not None and tracker is not None:
        watcher.finished(tracker, outcome)
    return outcome


def _failed(job: Job, exc: BaseException, start: float) -> Outcome:
    """The outcome of a job that raised ``exc`` (its run not stored): abandoned, exists, a bad scenario, an error."""

    def failed(status: Status, error: str | None = None, path: str | None = None) -> Outcome:
        return Outcome(job.name, job.controller, status, path=path, elapsed=time.perf_counter() - start, error=error)

    if isinstance(exc, Interrupted):
        return failed(Status.ABANDONED)
    if isinstance(exc, RunExists):
        return failed(Status.EXISTS, exists_error(exc.path), os.fspath(exc.path))
    if isinstance(exc, SpacectlFileError):
        return failed(Status.ERROR, str(exc.problems[0]) if exc.problems else "invalid scenario")
    return failed(Status.ERROR, exception_line(exc))


def _record(
    job: Job, scenario: Scenario, tracker: Progress | None, stop: Callable[[], bool] | None, start: float
) -> Outcome:
    recorded = record_run(
        scenario, job.controller, job.root, job.name, command=job.command, force=job.force,
        timeseries_every=job.timeseries_every, extra=job.provenance, progress=tracker, stop=stop,
    )  # fmt: skip
    return _stored(job, recorded, start)


def _stored(job: Job, recorded: Recorded, start: float) -> Outcome:
    """The outcome of a job whose run is stored (``start``: when the job began on the worker)."""
    return Outcome(
        job.name,
        job.controller,
        Status(recorded.metrics["status"]),
        path=os.fspath(recorded.path),
        metrics=recorded.metrics,
        wall_time=recorded.result.wall_time,
        compile_time=recorded.result.compile_time,
        elapsed=time.perf_counter() - start,
    )


def make_runs(jobs: Sequence[Job], stop: StopRequest | None = None, watcher: Watcher | None = None) -> list[Outcome]:
    """Make and store several runs, one outcome per job in order, as :func:`make_run` would make each: the
    runs that can share one compiled loop (:func:`~spacectl.sim.batch_loop.batch_key`: the same law, period,
    duration and structure; a compiled law) in lockstep (:func:`~spacectl.run.simulation.simulate_batch`, bit
    for bit the single loop's results), each other alone. A job whose scenario cannot be loaded fails alone;
    abandoned while they run, the runs of the batch in progress are all abandoned (none of them stored)."""
    if stop is not None and stop.no_new_runs():
        return [Outcome(job.name, job.controller, Status.NOT_RUN) for job in jobs]
    from ..sim.batch_loop import batch_key, batchable
    from .simulation import loop_inputs

    start = time.perf_counter()
    outcomes: dict[int, Outcome] = {}
    groups: dict[Any, list[tuple[int, Scenario]]] = {}
    alone: list[int] = []
    for i, job in enumerate(jobs):
        try:
            scenario = job.scenario.load() if isinstance(job.scenario, ScenarioRecipe) else job.scenario
            inputs = loop_inputs(scenario, job.controller)
        except Exception as exc:
            outcomes[i] = _failed(job, exc, start)
            continue
        if watcher is not None or not batchable(inputs):
            alone.append(i)
        else:
            groups.setdefault(batch_key(inputs), []).append((i, scenario))
    for group in groups.values():
        if len(group) == 1:
            alone.append(group[0][0])
            continue
        outcomes.update(_make_batch([(jobs[i], scenario) for i, scenario in group], [i for i, _ in group], stop))
    for i in alone:
        outcomes[i] = make_run(jobs[i], stop, watcher)
    return [outcomes[i] for i in range(len(jobs))]


def _make_batch(batch: list[tuple[Job, Scenario]], where: list[int], stop: StopRequest | None) -> dict[int, Outcome]:
    """The runs of ``batch`` simulated in lockstep, then each stored as :func:`make_run` stores it; by index."""
    from ..store.provenance import utc_now
    from .simulation import simulate_batch

    start, started = time.perf_counter(), utc_now()
    try:
        results = simulate_batch([(s, job.controller) for job, s in batch], stop=None if stop is None else stop.abandon)
    except Exception as exc:
        return {i: _failed(job, exc, start) for i, (job, _s) in zip(where, batch, strict=True)}
    outcomes = {}
    for i, (job, scenario), result in zip(where, batch, results, strict=True):
        try:
            recorded = store_run(
                scenario, job.controller, result, job.root, job.name, started=started, command=job.command,
                force=job.force, timeseries_every=job.timeseries_every, extra=job.provenance,
            )  # fmt: skip
            outcomes[i] = _stored(job, recorded, start)
        except Exception as exc:
            outcomes[i] = _failed(job, exc, start)
    return outcomes


class _RemoteStop:
    """The stop request of a pool worker: never before a run (the parent submits no more), the job in
    progress abandoned when the parent asks (:func:`spacectl.run.executors.abandon_requested`)."""

    @staticmethod
    def no_new_runs() -> bool:
        return False

    @staticmethod
    def abandon() -> bool:
        return abandon_requested()


def make_remote_run(job: Job) -> Outcome:
    """:func:`make_run` in a worker process or on a Dask worker: abandoned when the pool asks."""
    return make_run(job, stop=_RemoteStop())  # type: ignore[arg-type]


def make_remote_runs(jobs: Sequence[Job]) -> list[Outcome]:
    """:func:`make_runs` in a worker process or on a Dask worker: abandoned when the pool asks."""
    return make_runs(jobs, stop=_RemoteStop())  # type: ignore[arg-type]
