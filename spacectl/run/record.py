"""One run made and kept: simulate a controller of a resolved scenario, then store the run with the
provenance that says what produced it. ``spacectl run`` and the sweep workers both make runs this way."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..sim.metrics import indicator_settings, metrics
from ..store.provenance import process_facts, provenance, utc_now
from ..store.runs import import_writer, read_metrics, write_run
from .simulation import simulate

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress, RunResult

__all__ = ["Recorded", "prepare_recording", "record_run", "store_run"]


@dataclass(frozen=True)
class Recorded:
    """A stored run: its directory, its metrics as stored, and the simulation's result."""

    path: Path
    metrics: dict[str, Any]
    result: RunResult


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
) -> Recorded:
    """Simulate ``controller`` of ``scenario`` and store it as ``root/name/controller`` (``extra``: more
    provenance). Raises what the simulation (:class:`~spacectl.sim.loop.Interrupted`) and the store
    (:class:`~spacectl.store.runs.RunExists`) raise."""
    started = utc_now()
    result = simulate(scenario, controller, progress=progress, stop=stop)
    return store_run(
        scenario, controller, result, root, name, started=started, command=command, force=force,
        timeseries_every=timeseries_every, extra=extra,
    )  # fmt: skip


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
) -> Recorded:
    """A simulated run (``result``, of ``scenario``'s ``controller``, begun at ``started``)
    measured and stored as ``root/name/controller`` with its provenance: what :func:`record_run` does after
    the simulation, and a batch of runs (:func:`~spacectl.run.simulation.simulate_batch`) for each of its runs.
    Raises :class:`~spacectl.store.runs.RunExists`."""
    prov = provenance(
        scenario.document,
        wall_time=result.wall_time,
        compile_time=result.compile_time,
        started_at=started,
        command=command,
        robot_file=scenario.robot_file,
    )
    prov.update(extra or {})
    document = scenario.document if scenario.document is not None else scenario.spec.model_dump()
    found = metrics(result, indicator_settings(document))
    path = write_run(
        root, name, controller, result, scenario.document, prov, force=force,
        timeseries_every=timeseries_every, document_yaml=scenario.document_yaml, found=found,
    )  # fmt: skip
    return Recorded(path, read_metrics(path), result)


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
