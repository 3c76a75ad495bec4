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

import ctypes
import dataclasses
import os
import time
from collections.abc import Callable, Sequence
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
from .record import Recorded, measure_run, measured, record_run, store_run

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress
    from ..sim.result import RunResult
    from .interrupts import StopRequest

__all__ = [
    "Job",
    "Outcome",
    "ScenarioRecipe",
    "Watcher",
    "exists_error",
    "land",
    "make_remote_run",
    "make_remote_runs",
    "make_run",
    "make_runs",
    "version_error",
]


@dataclass(frozen=True, eq=False, slots=True)  # slots: a sweep's parent holds one per sample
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


@dataclass(frozen=True, eq=False, slots=True)  # slots: a sweep's parent holds one per run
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


@dataclass(frozen=True, slots=True)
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
    if job.version is not None and job.version != _version.__version__:
        return Outcome(
            job.name, job.controller, Status.ERROR, elapsed=time.perf_counter() - start,
            error=version_error(job.version),
        )  # fmt: skip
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
    if not job.keep:  # a sweep's run of its dataset alone: the parent writes its row
        found, result = measure_run(scenario, job.controller, job.name, progress=tracker, stop=stop)
        return _measured(job, found, result, start)
    recorded = record_run(
        scenario, job.controller, job.root, job.name, command=job.command, force=job.force,
        timeseries_every=job.timeseries_every, extra=job.provenance, progress=tracker, stop=stop,
        write=not job.ship,
    )  # fmt: skip
    return _stored(job, recorded, start)


def _measured(job: Job, found: dict[str, Any], result: RunResult, start: float) -> Outcome:
    """The outcome of a job whose run is measured, not stored (``found``: its metrics.json document)."""
    return Outcome(
        job.name, job.controller, Status(found["status"]), metrics=found, wall_time=result.wall_time,
        compile_time=result.compile_time, elapsed=time.perf_counter() - start,
    )  # fmt: skip


def _stored(job: Job, recorded: Recorded, start: float) -> Outcome:
    """The outcome of a job whose run is stored (``start``: when the job began on the worker)."""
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


def make_runs(jobs: Sequence[Job], stop: StopRequest | None = None, watcher: Watcher | None = None) -> list[Outcome]:
    """Make and store several runs, one outcome per job in order, as :func:`make_run` would make each: the
    runs that can share one compiled loop (:func:`~spacectl.sim.batch_loop.batch_key`: the same law, period,
    duration and structure; a compiled law) in lockstep (:func:`~spacectl.run.simulation.simulate_batch`, bit
    for bit the single loop's results), as many at once as :func:`~spacectl.sim.batch_loop.runs_in_memory`
    allows, each other alone. A job whose scenario cannot be loaded fails alone;
    abandoned while they run, the runs of the batch in progress are all abandoned (none of them stored)."""
    if stop is not None and stop.no_new_runs():
        return [Outcome(job.name, job.controller, Status.NOT_RUN) for job in jobs]
    if any(job.version is not None and job.version != _version.__version__ for job in jobs):
        return [make_run(job, stop, watcher) for job in jobs]  # each fails with both versions said
    from ..sim.batch_loop import batch_key, batchable, runs_in_memory
    from .simulation import loop_inputs

    start = time.perf_counter()
    outcomes: dict[int, Outcome] = {}
    groups: dict[Any, list[tuple[int, Scenario]]] = {}
    largest: dict[Any, int] = {}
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
            key = batch_key(inputs)
            groups.setdefault(key, []).append((i, scenario))
            largest[key] = min(largest.get(key, len(jobs)), runs_in_memory(inputs, job.keep))
    for key, group in groups.items():
        for part in (group[j : j + largest[key]] for j in range(0, len(group), largest[key])):
            if len(part) == 1:
                alone.append(part[0][0])
                continue
            outcomes.update(_make_batch([(jobs[i], scenario) for i, scenario in part], [i for i, _ in part], stop))
            give_back_freed_memory()
    for i in alone:
        outcomes[i] = make_run(jobs[i], stop, watcher)
    return [outcomes[i] for i in range(len(jobs))]


def give_back_freed_memory() -> None:
    """Return to the system the heap a batch has freed (glibc's ``malloc_trim(0)``; nothing where there is no
    glibc). glibc keeps freed memory in its arenas: a worker making batch after batch of 32 TDE-SMC runs grew
    from 203 to 363 MB of proportional memory over 20 batches, and stayed at 203 MB with this after each."""
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.malloc_trim(0)
    except (OSError, AttributeError):
        return


def _make_batch(batch: list[tuple[Job, Scenario]], where: list[int], stop: StopRequest | None) -> dict[int, Outcome]:
    """The runs of ``batch`` simulated in lockstep, then each stored as :func:`make_run` stores it; by index."""
    from ..store.provenance import utc_now
    from .simulation import simulate_batch

    start, started = time.perf_counter(), utc_now()
    try:
        runs = [(s, job.controller) for job, s in batch]
        kept = any(job.keep for job, _s in batch)  # else t, e and F alone: the indicators' series
        results = simulate_batch(runs, stop=None if stop is None else stop.abandon, states=kept)
    except Exception as exc:
        return {i: _failed(job, exc, start) for i, (job, _s) in zip(where, batch, strict=True)}
    outcomes = {}
    for i, (job, scenario), result in zip(where, batch, results, strict=True):
        try:
            if not job.keep:  # a sweep's run of its dataset alone: the parent writes its row
                outcomes[i] = _measured(job, measured(scenario, job.controller, job.name, result), result, start)
                continue
            recorded = store_run(
                scenario, job.controller, result, job.root, job.name, started=started, command=job.command,
                force=job.force, timeseries_every=job.timeseries_every, extra=job.provenance, write=not job.ship,
            )  # fmt: skip
            outcomes[i] = _stored(job, recorded, start)
        except Exception as exc:
            outcomes[i] = _failed(job, exc, start)
    return outcomes


class _RemoteStop:
    """The stop request of a pool worker or a Dask task: never before a run (the parent submits no more), the
    job in progress abandoned when the parent asks (:func:`spacectl.run.executors.abandon_requested`)."""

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
