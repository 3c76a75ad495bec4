"""One run made and kept: simulate a controller of a resolved scenario, then store the run with the
provenance that says what produced it. ``spacectl run`` and the sweep workers both make runs this way
(:func:`record_run`; a batch of runs simulated together stores each with :func:`store_run`); a worker that
may not share the store's file system (Dask) makes the run's files and hands them back (``write=False``)
for the client to write with the same writer (:func:`spacectl.store.runs.write_run_files`); a sweep's run
that keeps no folder is only measured (:func:`measure_run`, :func:`measured`): the parent writes its row."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..sim.metrics import indicator_settings, metrics
from ..store.provenance import process_facts, provenance, utc_now
from ..store.runs import RunFiles, import_writer, metrics_document, read_metrics, run_files, write_run_files
from .simulation import simulate

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress, RunResult

__all__ = ["Recorded", "measure_run", "measured", "prepare_recording", "record_run", "store_run"]


@dataclass(frozen=True)
class Recorded:
    """A run kept: its directory (None: not written, ``files`` are), its metrics as stored, the simulation's
    result, and (not written) the files its directory is to hold."""

    path: Path | None
    metrics: dict[str, Any]
    result: RunResult
    files: RunFiles | None = None


def record_run(
    scenario: Scenario,
    controller: str,
    root: str | os.PathLike[str],
    name: str,
    *,
    command: tuple[str, ...] | list[str],
    force: bool = False,
    timeseries_every: int | None = 1,
    extra: dict[str, Any] | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    write: bool = True,
) -> Recorded:
    """Simulate ``controller`` of ``scenario`` and store it as ``root/name/controller`` (``extra``: more
    provenance); with ``write=False`` the run's files are made and returned, not written. Raises what the
    simulation (:class:`~spacectl.sim.loop.Interrupted`) and the store (:class:`~spacectl.store.runs.RunExists`)
    raise."""
    started = utc_now()
    result = simulate(scenario, controller, progress=progress, stop=stop)
    return store_run(
        scenario, controller, result, root, name, started=started, command=command, force=force,
        timeseries_every=timeseries_every, extra=extra, write=write,
    )  # fmt: skip


def _found(scenario: Scenario, result: RunResult) -> tuple[dict[str, Any], dict[str, Any]]:
    """The scenario's document and the run's indicators (Eq. 43 and the sliding-mode ones)."""
    document = scenario.document if scenario.document is not None else scenario.spec.model_dump()
    return document, metrics(result, indicator_settings(document))


def store_run(
    scenario: Scenario,
    controller: str,
    result: RunResult,
    root: str | os.PathLike[str],
    name: str,
    *,
    started: str,
    command: tuple[str, ...] | list[str],
    force: bool = False,
    timeseries_every: int | None = 1,
    extra: dict[str, Any] | None = None,
    write: bool = True,
) -> Recorded:
    """A simulated run (``result``, of ``scenario``'s ``controller``, begun at ``started``) measured and
    stored as ``root/name/controller`` with its provenance: what :func:`record_run` does after the
    simulation, and a batch of runs (:func:`~spacectl.run.simulation.simulate_batch`) for each of its runs;
    ``write=False``: the files made and returned, not written. Raises :class:`~spacectl.store.runs.RunExists`."""
    prov = provenance(
        scenario.document,
        wall_time=result.wall_time,
        compile_time=result.compile_time,
        started_at=started,
        command=command,
        robot_file=scenario.robot_file,
    )
    prov.update(extra or {})
    document, found = _found(scenario, result)
    made = run_files(
        name, controller, result, document, prov, timeseries_every=timeseries_every,
        document_yaml=scenario.document_yaml, found=found,
    )  # fmt: skip
    if not write:
        return Recorded(None, made.metrics, result, made)
    path = write_run_files(root, made, force=force)
    return Recorded(path, read_metrics(path), result)


def measure_run(
    scenario: Scenario,
    controller: str,
    name: str,
    *,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> tuple[dict[str, Any], RunResult]:
    """Simulate ``controller`` of ``scenario`` and measure it, storing nothing: its ``metrics.json`` document
    (named ``name``) and the result, for a sweep's dataset, which the parent writes."""
    result = simulate(scenario, controller, progress=progress, stop=stop)
    return measured(scenario, controller, name, result), result


def measured(scenario: Scenario, controller: str, name: str, result: RunResult) -> dict[str, Any]:
    """A simulated run's ``metrics.json`` document (named ``name``), nothing stored: :func:`measure_run`
    after the simulation, and a batch's for each of its runs."""
    _, found = _found(scenario, result)
    return metrics_document(name, controller, result, found)


def prepare_recording() -> threading.Thread:
    """Start a thread that does ahead what storing the first run needs besides its simulation: the provenance
    facts of the process (git, package metadata: :func:`~spacectl.store.provenance.process_facts`) and the import of
    the time-series writer (pyarrow, 30-60 ms). Worth it where a core is idle while the runs simulate
    (``spacectl run`` with fewer runs at once than cores); returns the thread, a daemon."""
    thread = threading.Thread(target=_prepare, name="spacectl-prepare-recording", daemon=True)
    thread.start()
    return thread


def _prepare() -> None:
    process_facts()
    import_writer()
