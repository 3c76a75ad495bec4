"""Collect the runs a report is about: read them from the store (never re-simulate), group them by
scenario (name and scenario hash), and tell which groups are the shipped paper cases or the shipped
diagnostics.

A run is the paper's Case X only when the ``scenario_sha256`` of its provenance equals the digest of the
resolved shipped ``scenarios/paper/case_x.yaml`` (:func:`spacectl.store.provenance.scenario_digest` of
:func:`spacectl.scenario.load.resolved_document`), computed afresh for every report from the files the package
carries (:mod:`spacectl.files.shipped`), so an installed spacectl recognises them as a checkout does; a run
that carries a shipped name with another hash is its own scenario, with a warning.

A broken run (:class:`spacectl.store.runs.BrokenRun`, or one stored without its time series, which a report
needs) is never left out silently: :func:`collect` raises :class:`BrokenRunsError` naming every one, or,
with ``skip_broken``, reports the others and says in the report which runs it skipped and why.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from ...files.errors import SpacectlFileError
from ...files.shipped import scenarios_root
from ...sim.result import Status
from ...store.runs import (
    TIMESERIES_FILE,
    BrokenRun,
    CorruptRunError,
    NotARunError,
    StoredRun,
    StoreScan,
    run_dirs,
    scan_runs,
)
from ..compare import scenario_key

if TYPE_CHECKING:
    import pandas as pd

    from ...model.robot import Robot

__all__ = [
    "MAX_RUNS",
    "SCENARIOS_DIR",
    "BrokenRunsError",
    "Collection",
    "ReportError",
    "ScenarioGroup",
    "Shipped",
    "TooManyRunsError",
    "collect",
    "shipped_digests",
]

SCENARIOS_DIR = scenarios_root()
"""The shipped scenarios the package carries (``spacectl/_data/scenarios``, the checkout's ``scenarios/``)."""
PAPER_DIR, DIAGNOSTICS_DIR = "paper", "diagnostics"
MAX_RUNS = 200
"""The most runs a report draws unless told otherwise (``--max-runs``): every run has its curves, its settings
and its provenance, about 0.7 s and 0.1 MB of HTML a run with two runs a scenario (100 such runs: 70 s CPU,
12 MB); a larger set of runs is a sweep's, whose report summarises any number."""


class ReportError(Exception):
    """A report cannot be made from these runs; the message is one line naming the file."""


class TooManyRunsError(ReportError):
    """More runs than a report draws (``max_runs``); the message says what to do instead."""


class BrokenRunsError(ReportError, CorruptRunError):
    """Runs that cannot be reported, ``broken``, each named with the reason (``str()``: one line each)."""


@dataclass(frozen=True)
class Shipped:
    """The digests of one folder of shipped scenarios, by file stem; ``missing`` says why there are none."""

    directory: Path
    digests: dict[str, str]
    missing: str | None = None
    names: dict[str, str] = field(default_factory=dict)  # stem -> scenario name

    def stem_of(self, digest: str) -> str | None:
        return next((stem for stem, d in self.digests.items() if d == digest), None)


def _shown(directory: Path) -> str:
    """A shipped folder as the report names it: ``scenarios/<folder>`` when it is the package's."""
    try:
        return (Path("scenarios") / Path(directory).relative_to(SCENARIOS_DIR)).as_posix()
    except ValueError:
        return str(directory)


def shipped_digests(directory: Path) -> Shipped:
    """The scenario digest of every ``*.yaml`` in ``directory`` (a shipped file that does not load is skipped
    and named in ``missing``)."""
    if not directory.is_dir():
        return Shipped(directory, {}, f"{_shown(directory)}: not found")
    from ...scenario.load import resolved_document
    from ...store.provenance import scenario_digest

    digests, names, broken = {}, {}, []
    for path in sorted(directory.glob("*.yaml")):
        try:
            document = resolved_document(path)
            digests[path.stem], names[path.stem] = scenario_digest(document), str(document.get("name"))
        except (SpacectlFileError, OSError) as exc:
            broken.append(f"{path.name} ({' '.join(str(exc).split())[:200]})")
    return Shipped(directory, digests, f"could not be read: {'; '.join(broken)}" if broken else None, names)


@dataclass
class ScenarioGroup:
    """The runs of one scenario (same name, same hash), sorted by controller."""

    name: str
    digest: str
    runs: list[StoredRun]
    paper_case: str | None = None  # the stem of the shipped paper file it is, e.g. "case_a"
    diagnostic: str | None = None  # the stem of the shipped diagnostic file it is
    warning: str | None = None
    anchor: str = ""  # an id for links and file names: the name, with the start of the hash if names repeat
    _series: dict[Path, pd.DataFrame] = field(default_factory=dict, repr=False)

    @cached_property
    def document(self) -> dict[str, Any]:
        return self.runs[0].scenario_document()

    @cached_property
    def dofs(self) -> list[str]:
        """The DOF names of the scenario's robot (from a run's metrics, or a time series' metadata)."""
        for run in self.runs:
            if run.metrics.get("rms_error"):
                return list(run.metrics["rms_error"])
        return list(self.timeseries(self.runs[0]).attrs["spacectl"]["dof_names"])

    @property
    def ok_runs(self) -> list[StoredRun]:
        return [r for r in self.runs if r.status == Status.OK]

    def timeseries(self, run: StoredRun) -> pd.DataFrame:
        """The run's time series (read once); a missing or unreadable file is a :class:`ReportError`."""
        if run.path not in self._series:
            path = run.path / TIMESERIES_FILE
            try:
                self._series[run.path] = run.timeseries()
            except (NotARunError, OSError) as exc:
                raise ReportError(f"{path}: cannot read the time series ({' '.join(str(exc).split())})") from None
            except Exception as exc:  # pyarrow raises its own error types for a damaged file
                raise ReportError(f"{path}: not a readable time series ({type(exc).__name__}: {exc})") from None
        return self._series[run.path]

    @cached_property
    def robot(self) -> Robot | str:
        """The robot of the stored scenario, or why it cannot be built (a message)."""
        from ...formats.robot_yaml import robot_description
        from ...formats.robots import load_robot_file
        from ...model.robot import Robot
        from ...schema.robot import RobotFile

        robot = self.document.get("robot")
        try:
            if isinstance(robot, dict):
                return Robot(robot_description(RobotFile.model_validate(robot)))
            return Robot(robot_description(load_robot_file(str(robot))))
        except (SpacectlFileError, OSError, ValueError) as exc:
            return f"robot {robot if isinstance(robot, str) else '(inline)'} cannot be loaded: {str(exc)[:200]}"


@dataclass(frozen=True)
class Collection:
    groups: list[ScenarioGroup]
    paper: Shipped
    diagnostics: Shipped
    broken: list[BrokenRun] = field(default_factory=list)  # skipped (skip_broken), each with its reason

    @property
    def warnings(self) -> list[str]:
        skipped = [f"Not reported, the run is broken: {b}" for b in self.broken]
        return [*skipped, *(g.warning for g in self.groups if g.warning)]

    def paper_group(self, stem: str) -> ScenarioGroup | None:
        return next((g for g in self.groups if g.paper_case == stem), None)

    def diagnostic_groups(self) -> list[ScenarioGroup]:
        return [g for g in self.groups if g.diagnostic is not None]


def _scenario_problem(run: StoredRun) -> BrokenRun | None:
    """Why the run's stored ``scenario.yaml``, which the report shows, cannot be read, located."""
    from ...store.runs import SCENARIO_FILE

    try:
        document = run.scenario_document()
    except SpacectlFileError as exc:
        first = exc.problems[0]
        return BrokenRun(run.path, SCENARIO_FILE, f"{first.field}: {first.message}", first.line, first.column)
    except OSError as exc:
        return BrokenRun(run.path, SCENARIO_FILE, f"cannot be read ({exc.strerror or exc})")
    return None if isinstance(document, dict) else BrokenRun(run.path, SCENARIO_FILE, "must be a mapping")


def _sweep_of(path: Path) -> Path | None:
    """The sweep store ``path`` is in or is (a folder with ``sweep.json`` at or above it), if any."""
    from ...store.sweep import is_sweep_store

    return next((p for p in (path, *path.resolve().parents) if is_sweep_store(p)), None)


def too_many_runs(paths: Sequence[Path], count: int, max_runs: int) -> str:
    """Why a report of ``count`` runs is refused: one line that says how to raise the limit and which report
    a large set of runs has instead (a sweep's: its spread, whatever the number of runs)."""
    sweeps = list(dict.fromkeys(s for s in map(_sweep_of, paths) if s is not None))
    where = ", ".join(map(str, paths))
    if sweeps:
        instead = f"these runs are the sweep's: spacectl report {sweeps[0]} -o FILE reports them (RMS spread)"
    else:
        instead = "a sweep's runs have a report of their own: spacectl report SWEEP_DIR -o FILE (RMS spread)"
    return (
        f"{where}: {count} runs, more than a report draws (--max-runs {max_runs}: figures and settings of every"
        f" run); {instead}, or raise --max-runs, or report fewer runs"
    )


_T = TypeVar("_T")


def _scan(path: Path, timeseries: bool) -> StoreScan:
    """The runs under ``path`` (see :func:`scan_runs`), or a :class:`ReportError`."""
    found = _at(path, partial(scan_runs, path, timeseries))
    if not found.runs and not found.broken:
        raise ReportError(f"{path}: no runs found")
    return found


def _at(path: Path, read: Callable[[], _T]) -> _T:
    """What ``read`` finds under ``path``; a missing or unreadable path is a :class:`ReportError`."""
    if not path.exists():
        raise ReportError(f"{path}: no such run or store")
    try:
        return read()
    except (NotARunError, OSError) as exc:
        raise ReportError(str(exc)) from None


def _read(paths: Sequence[Path], max_runs: int) -> tuple[list[StoredRun], list[BrokenRun]]:
    """The runs under ``paths``, each once, and the broken ones (a report also needs the time series);
    more than ``max_runs`` run directories is a :class:`TooManyRunsError`, before any file of a run is
    opened. Each run is then read once with its series, so its metrics and its series come from the same
    write."""
    counted = {run.resolve() for path in map(Path, paths) for run in _at(path, partial(run_dirs, path))}
    if len(counted) > max_runs:
        raise TooManyRunsError(too_many_runs(paths, len(counted), max_runs))
    seen: dict[Path, StoredRun] = {}
    broken: list[BrokenRun] = []
    for path in paths:
        found = _scan(Path(path), timeseries=True)
        broken += found.broken
        for stored in found.runs:
            if stored.series is None:  # a metrics-only run
                broken.append(BrokenRun(stored.path, TIMESERIES_FILE, "missing (a report needs the time series)"))
            elif (unreadable := _scenario_problem(stored)) is not None:
                broken.append(unreadable)
            else:
                seen.setdefault(stored.path.resolve(), stored)
    return list(seen.values()), broken


def _identify(group: ScenarioGroup, paper: Shipped, diagnostics: Shipped) -> None:
    group.paper_case = paper.stem_of(group.digest)
    group.diagnostic = diagnostics.stem_of(group.digest)
    for shipped, what, stem in ((paper, "paper", group.paper_case), (diagnostics, "diagnostic", group.diagnostic)):
        named = next((s for s, name in shipped.names.items() if name == group.name), None)
        if stem is None and named is not None:
            where = f"scenarios/{shipped.directory.name}/{named}.yaml"
            group.warning = (
                f"The runs of scenario {group.name!r} carry the name of a shipped {what} scenario but their resolved"
                f" scenario differs from {where} (hash {group.digest[:12]} instead of"
                f" {shipped.digests[named][:12]}): they are reported as their own scenario, not as the {what} case."
            )


def collect(
    paths: Sequence[str | os.PathLike[str]],
    scenarios_dir: Path | None = None,
    skip_broken: bool = False,
    max_runs: int = MAX_RUNS,
) -> Collection:
    """The runs under ``paths`` (stores or run directories), grouped by scenario, the shipped ones identified
    against the scenarios in ``scenarios_dir`` (default :data:`SCENARIOS_DIR`). Raises
    :class:`BrokenRunsError` for broken runs unless ``skip_broken`` (then the collection lists them), and
    :class:`TooManyRunsError` for more than ``max_runs`` runs."""
    runs, broken = _read([Path(p) for p in paths], max_runs)
    if broken and not skip_broken:
        raise BrokenRunsError(broken)
    if not runs:
        raise ReportError(f"{', '.join(map(str, paths))}: no run that can be reported")
    root = SCENARIOS_DIR if scenarios_dir is None else Path(scenarios_dir)
    paper, diagnostics = shipped_digests(root / PAPER_DIR), shipped_digests(root / DIAGNOSTICS_DIR)
    by_key: dict[tuple[str, str], list[StoredRun]] = {}
    for run in runs:
        by_key.setdefault(scenario_key(run), []).append(run)
    groups = []
    names = [name for name, _ in by_key]
    for (name, digest), members in sorted(by_key.items()):
        anchor = name if names.count(name) == 1 else f"{name}-{digest[:8]}"
        group = ScenarioGroup(name, digest, sorted(members, key=lambda r: (r.controller, str(r.path))), anchor=anchor)
        _identify(group, paper, diagnostics)
        groups.append(group)
    return Collection(groups, paper, diagnostics, broken)
