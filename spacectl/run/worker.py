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
from collections.abc import Callable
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
from .record import measure_run, record_run

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress
    from .interrupts import StopRequest

__all__ = ["Job", "Outcome", "ScenarioRecipe", "Watcher", "exists_error", "make_remote_run", "make_run"]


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
    keep: bool = True  # write the run's folder; False: only measured, the outcome's metrics for a sweep's dataset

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

    def failed(status: Status, error: str | None = None, path: str | None = None) -> Outcome:
        return Outcome(job.name, job.controller, status, path=path, elapsed=time.perf_counter() - start, error=error)

    tracker: Progress | None = None
    try:
        scenario = job.scenario.load() if isinstance(job.scenario, ScenarioRecipe) else job.scenario
        if watcher is not None:
            tracker = watcher.tracker(job.label, scenario.spec.simulation.duration)
        outcome = _record(job, scenario, tracker, None if stop is None else stop.abandon, start)
    except Interrupted:
        outcome = failed(Status.ABANDONED)
    except RunExists as exc:
        outcome = failed(Status.EXISTS, exists_error(exc.path), os.fspath(exc.path))
    except SpacectlFileError as exc:
        outcome = failed(Status.ERROR, str(exc.problems[0]) if exc.problems else "invalid scenario")
    except Exception as exc:
        outcome = failed(Status.ERROR, exception_line(exc))
    if watcher is not None and tracker is not None:
        watcher.finished(tracker, outcome)
    return outcome


def _record(
    job: Job, scenario: Scenario, tracker: Progress | None, stop: Callable[[], bool] | None, start: float
) -> Outcome:
    if not job.keep:  # a sweep's run of its dataset alone: the parent writes its row
        found, result = measure_run(scenario, job.controller, job.name, progress=tracker, stop=stop)
        return Outcome(
            job.name, job.controller, Status(found["status"]), metrics=found, wall_time=result.wall_time,
            compile_time=result.compile_time, elapsed=time.perf_counter() - start,
        )  # fmt: skip
    recorded = record_run(
        scenario, job.controller, job.root, job.name, command=job.command, force=job.force,
        timeseries_every=job.timeseries_every, extra=job.provenance, progress=tracker, stop=stop,
    )  # fmt: skip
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
