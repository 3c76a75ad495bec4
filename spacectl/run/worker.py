"""One sweep run on a worker (a thread, a pool process or a Dask worker): load, simulate, store, return metrics.

The worker writes the run directory itself and returns only an :class:`Outcome` (status and metrics), so
nothing bigger than a metrics record crosses between processes or machines. A Dask worker on another
machine needs the scenario files and the output directory at the same paths (a shared file system).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from ..files.errors import SpacectlFileError, exception_line
from ..model import jitcache as _jitcache  # noqa: F401  (numba's cache location, before any kernel module)
from ..scenario.load import ScenarioSource
from ..scenario.overrides import Override
from .record import record_run

__all__ = ["ERROR", "Job", "Outcome", "run_job"]

ERROR = "error"  # a run that could not be made or stored (ok and diverged: spacectl.sim.loop)


@dataclass(frozen=True)
class Job:
    """One (sample, controller) run of a sweep, with everything a worker needs to make and store it."""

    root: str  # the sweep's directory
    scenario: str  # the base scenario file
    fingerprint: str  # the sweep's (a worker's cache key, and the provenance record)
    sweep: str  # the sweep's name
    sample: str
    values: dict[str, Any]
    controller: str
    overrides: tuple[Override, ...]
    timeseries_every: int | None
    command: tuple[str, ...]


@dataclass(frozen=True)
class Outcome:
    """What became of a job: the stored run's metrics (``metrics.json``), or the error that stopped it."""

    sample: str
    controller: str
    status: str
    metrics: dict[str, Any] | None = None
    wall_time: float = 0.0  # the simulation alone
    compile_time: float = 0.0
    elapsed: float = 0.0  # the whole job on the worker: load, simulate, store
    error: str | None = None


_SOURCES: dict[tuple[str, str], ScenarioSource] = {}  # per worker process: each chain read once per sweep


def run_job(job: Job) -> Outcome:
    """Make and store one run; never raises for a run that fails (the outcome says why)."""
    start = time.perf_counter()
    try:
        key = (job.scenario, job.fingerprint)
        if key not in _SOURCES:
            _SOURCES[key] = ScenarioSource(job.scenario)
        scenario = _SOURCES[key].load(job.overrides)
        sweep = {"name": job.sweep, "sample": job.sample, "values": job.values, "fingerprint": job.fingerprint}
        recorded = record_run(
            scenario, job.controller, job.root, job.sample, command=job.command,
            timeseries_every=job.timeseries_every, extra={"sweep": sweep},
        )  # fmt: skip
        metrics, result = recorded.metrics, recorded.result
    except SpacectlFileError as exc:
        return Outcome(job.sample, job.controller, ERROR, error=str(exc).splitlines()[0] if exc.problems else "invalid")
    except Exception as exc:
        return Outcome(job.sample, job.controller, ERROR, error=exception_line(exc))
    return Outcome(
        job.sample,
        job.controller,
        metrics["status"],
        metrics=metrics,
        wall_time=result.wall_time,
        compile_time=result.compile_time,
        elapsed=time.perf_counter() - start,
    )
