"""One run made on a worker (a thread of this process, a pool process or a Dask worker): a :class:`Job` in,
an :class:`Outcome` out. ``spacectl run``, ``spacectl sweep`` and :func:`spacectl.run_scenarios` all make
their runs with :func:`make_run`.

A job names its scenario either resolved (a :class:`~spacectl.scenario.resolve.Scenario`: threads of the
process that loaded it) or as a :class:`ScenarioRecipe` (the file and the overrides: a worker process or
machine loads it, each file's chain once). The worker writes the run directory itself and returns only the
outcome (status and metrics), so nothing bigger than a metrics record crosses between processes or
machines. A Dask worker on another machine needs the scenario files and the store at the same paths (a
shared file system).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from ..files.errors import SpacectlFileError, exception_line
from ..model import jitcache as _jitcache  # noqa: F401  (numba's cache location, before any kernel module)
from ..scenario.load import ScenarioSource
from ..scenario.overrides import Override
from ..sim.loop import Interrupted
from ..sim.result import Status
from ..store.runs import RunExists
from .record import record_run

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress
    from .interrupts import StopRequest

__all__ = ["Job", "Outcome", "ScenarioRecipe", "Watcher", "exists_error", "make_run"]


@dataclass(frozen=True)
class ScenarioRecipe:
    """A scenario as a worker elsewhere gets it: the file, the overrides, and ``key`` (a sweep's fingerprint),
    under which each worker process reads the file's extends chain once."""

    path: str
    overrides: tuple[Override, ...] = ()
    key: str = ""

    def load(self) -> Scenario:
        """The resolved scenario; raises :class:`SpacectlFileError` as :func:`spacectl.load_scenario` does."""
        source = _SOURCES.get((self.path, self.key))
        if source is None:
            source = _SOURCES[self.path, self.key] = ScenarioSource(self.path)
        return source.load(self.overrides)


_SOURCES: dict[tuple[str, str], ScenarioSource] = {}  # per worker process: each chain read once per key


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
