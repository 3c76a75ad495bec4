"""One run made on a worker (a thread of this process, a pool process or a Dask worker): a :class:`Job` in,
an :class:`Outcome` out. ``spacectl run``, ``spacectl sweep`` and :func:`spacectl.run_scenarios` all make
their runs with :func:`make_run`.

A job names its scenario either resolved (a :class:`~spacectl.scenario.resolve.Scenario`: threads of the
process that loaded it) or as a :class:`ScenarioRecipe` (a sweep's checked document and the sample's
overrides: a worker process or machine resolves it, never opening the scenario files). A worker of this
machine (a thread, a pool process) writes the run directory itself and returns only the outcome (status
and metrics). A job marked ``ship`` (a Dask worker, which may be on a machine without the store) writes
nothing: its outcome carries the files the run directory is to hold (:class:`~spacectl.store.runs.RunFiles`),
and the client writes them (:func:`land`) with the same atomic writer, so a run is stored once, by the
client, whatever became of the workers. A job carries the client's spacectl version: a worker of another
version fails the run, saying both.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from .. import _version
from ..files.errors import SpacectlFileError, exception_line
from ..files.yamlio import parse_yaml
from ..model import jitcache as _jitcache  # noqa: F401  (numba's cache location, before any kernel module)
from ..scenario.load import ScenarioSource
from ..scenario.overrides import Override
from ..sim.loop import Interrupted
from ..sim.result import Status
from ..store.runs import RunExists, RunFiles, write_run_files
from .executors import abandon_requested
from .record import measure_run, record_run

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
    "land",
    "make_remote_run",
    "make_run",
    "version_error",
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
        scenario = self._parsed().load(self.overrides)
        robot_file = None if self.robot_file is None else Path(self.robot_file)
        return dataclasses.replace(scenario, documents=(Path(self.source),), robot_file=robot_file)

    def inlined(self) -> ScenarioRecipe:
        """The recipe with no file left to open: a ``robot:`` override naming a robot file (a sweep axis over
        robots) replaced by that robot inline, read here (the client), as the base document's robot is."""
        if not any(o.path == "robot" and isinstance(o.value, str) for o in self.overrides):
            return self
        source = self._parsed()
        merged = source.merged(self.overrides)
        robot = source.document(self.overrides)["robot"]
        path = merged.robot_path()
        overrides = tuple(dataclasses.replace(o, value=robot) if o.path == "robot" else o for o in self.overrides)
        return dataclasses.replace(self, overrides=overrides, robot_file=None if path is None else os.fspath(path))

    def _parsed(self) -> ScenarioSource:
        """The document parsed, once per process and sweep (``key``)."""
        source = _SOURCES.get(self.key)
        if source is None:
            if len(_SOURCES) >= 8:  # a long-lived Dask worker serves sweep after sweep
                _SOURCES.clear()
            source = _SOURCES[self.key] = ScenarioSource(self.source, located=parse_yaml(self.text, self.source))
        return source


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
    ship: bool = False  # return the run's files in the outcome, write nothing (a worker without the store)
    version: str | None = None  # the client's spacectl version, which the worker must run (None: not checked)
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
    files: RunFiles | None = None  # a shipped job's run, for the client to write (land); None once written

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

    if job.version is not None and job.version != _version.__version__:
        return failed(Status.ERROR, version_error(job.version))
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
        write=not job.ship,
    )  # fmt: skip
    return Outcome(
        job.name,
        job.controller,
        Status(recorded.metrics["status"]),
        path=None if recorded.path is None else os.fspath(recorded.path),
        metrics=recorded.metrics,
        wall_time=recorded.result.wall_time,
        compile_time=recorded.result.compile_time,
        elapsed=time.perf_counter() - start,
        files=recorded.files,
    )


def version_error(client: str) -> str:
    """Why a worker does not make a job of a client of version ``client``: both versions, in one line."""
    mine = _version.__version__
    return f"this worker runs spacectl {mine}, the client {client}: install spacectl=={client} on the workers"


def land(job: Job, outcome: Outcome) -> Outcome:
    """In the client: a shipped job's run (``outcome.files``) written into its store, as the worker would have
    written it (:func:`~spacectl.store.runs.write_run_files`, atomic); the outcome with its ``path`` and
    without its files. Any other outcome as it is. Never raises for a run that cannot be written."""
    if outcome.files is None:
        return outcome
    bare = dataclasses.replace(outcome, files=None)
    try:
        path = write_run_files(job.root, outcome.files, force=job.force)
    except RunExists as exc:
        path, why = os.fspath(exc.path), exists_error(exc.path)
        return dataclasses.replace(bare, status=Status.EXISTS, error=why, path=path, metrics=None)
    except Exception as exc:
        return dataclasses.replace(bare, status=Status.ERROR, error=f"not stored: {exception_line(exc)}", metrics=None)
    return dataclasses.replace(bare, path=os.fspath(path))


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
