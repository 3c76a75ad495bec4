"""A sweep file expanded into its samples, every path and value checked against the scenario before any run.

Samples: the product of the grid axes (in file order, the last axis fastest), each with ``samples``
seeded draws; without draws, one sample per grid point. The draws of an axis come from a generator seeded
by ``(seed, crc32(path))``: the same sweep gives the same draws, another seed others, and adding or
reordering axes leaves an axis's draws unchanged. Every grid point shares the same draws (common random
numbers, so grid points differ by their grid values only).

Checks, all before anything runs, each problem located in the sweep file: the shape (pydantic) and the
number of samples against ``limits.samples`` (from the lengths, before a sample is built), the base
scenario and the controllers; each axis path against the scenario (schema and existing keys); then the
samples' scenarios are resolved as a run would resolve them (schema, robot, IK, controller settings: a few
milliseconds each). Up to :data:`FULL_CHECK` samples, every one; beyond, in time proportional to the
sweep's distinct structures rather than its samples (:func:`representatives`): the samples whose values
differ only in numbers share a structure, and each structure is resolved at its first sample and at the
samples that hold each axis's smallest and largest number, which covers every bound a field sets on its
own value (its type, its sign, its range) for every sample between; every sample holding a number that is
not finite is resolved too. A sample that fails only a check of the whole scenario elsewhere than there
(an unreachable goal inside the range, say) fails as its run, with the located message, and the others
run. The first 20 distinct problems are reported.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import os
import zlib
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..files.errors import Problem, SpacectlFileError, validate_model
from ..files.yamlio import Located, load_yaml
from ..scenario.load import ScenarioSource
from ..scenario.overrides import Override
from ..scenario.resolve import Scenario
from ..schema.scenario import ScenarioFile
from ..schema.sweep import SweepFile
from ..sim.loop import sample_count
from ..sim.metrics import INDICATORS
from ..store.provenance import scenario_digest
from ..store.sweep import sweep_fingerprint

__all__ = ["FULL_CHECK", "Sample", "Sweep", "load_sweep", "representatives"]

FULL_CHECK = 1000
"""Samples up to which every sample's scenario is resolved before any run (a few seconds at most)."""


@dataclass(frozen=True, slots=True)  # slots: 100,000 of them held by a sweep's parent
class Sample:
    """One point of the sweep: its id (a run-store folder name) and the value of every axis."""

    id: str
    values: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A checked, expanded sweep."""

    path: Path
    spec: SweepFile
    scenario_path: Path
    controllers: tuple[str, ...]
    dropped: tuple[str, ...]  # the scenario's other controllers, removed from every sample
    samples: tuple[Sample, ...]
    file_sha256: str
    scenario_sha256: str
    robot_sha256: str | None
    positions: dict[tuple[Hashable, ...], tuple[int, int]]  # sweep-file positions of axes and values
    document: dict | None = None  # the base scenario resolved as checked (robot inline): what the runs run
    robot_file: Path | None = None  # the robot file the document's robot was read from (None: inline)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def timeseries_every(self) -> int | None:
        """What the store keeps of each run's time series (None: nothing)."""
        return (self.spec.timeseries_every or 1) if self.spec.store == "full" else None

    def overrides(self, sample: Sample) -> list[Override]:
        """The sample's axis values as overrides placed in the sweep file, then the controllers left out."""
        origin, base_dir = self._origin
        out = []
        for path, value in sample.values.items():
            if path in self.spec.grid:
                where = self.positions[("grid", path, _value_key(value))]
            else:
                where = self.positions[("draws", path)]
            out.append(Override(path, value, origin, *where, base_dir=base_dir))
        where = self.positions[("controllers",)]
        out.extend(Override(f"controllers.{c}", None, origin, *where) for c in self.dropped)
        return out

    @functools.cached_property
    def _origin(self) -> tuple[str, Path]:
        """The sweep file's name and folder, one of each shared by every sample's overrides (a sweep's plan
        holds them all)."""
        return str(self.path), self.path.parent

    @property
    def sample_ids(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.samples)

    @property
    def runs(self) -> int:
        """The runs the sweep makes: each sample with each controller."""
        return len(self.samples) * len(self.controllers)

    def store_bytes(self, scenario: Scenario) -> int:
        """About the bytes the sweep's store holds once every run is made, from one sample's ``scenario``: the
        base scenario and provenance once, each sample in the manifest, each run's row of the dataset (8 bytes
        a value: every indicator per DOF and the scalars, uncompressed) and, with ``store: full``, each run's
        folder (its scenario document, metrics at about 180 bytes a DOF, provenance at about 1.4 kB) and its
        time series at 8 bytes a value (uncompressed: Parquet holds about 2/3 of it), for each sample's
        ``simulation.duration`` and controller ``period`` where the sample sets them."""
        robot, duration = scenario.robot, scenario.spec.simulation.duration
        document = len(scenario.document_yaml.encode())
        row = 8 * ((len(INDICATORS) + 1) * robot.nv + 16)
        axes = len(self.spec.grid) + len(self.spec.draws)
        fixed = document + 2000 + len(self.samples) * (40 + 40 * axes + row * len(self.controllers))
        if self.timeseries_every is None:
            return fixed
        row = 8 * (2 * robot.nq + 5 * robot.nv + 1)  # the recorded floats of one sampling instant
        total = 0
        for sample in self.samples:
            t = sample.values.get("simulation.duration", duration)
            for name in self.controllers:
                period = sample.values.get(f"controllers.{name}.period", scenario.controllers[name].period)
                total += -(-sample_count(t, period) // self.timeseries_every) * row
        folders = (document + 180 * robot.nv + 1400) * len(self.controllers) * len(self.samples)
        return fixed + folders + total

    def describe(self) -> dict[str, Any]:
        """What the sweep store's manifest records of this sweep (:func:`spacectl.store.sweep.manifest`)."""
        spec = self.spec
        return {
            "name": self.name,
            "description": spec.description,
            "fingerprint": self.fingerprint(),
            "sweep_file": str(self.path.resolve()),
            "sweep_sha256": self.file_sha256,
            "scenario": str(self.scenario_path.resolve()),
            "scenario_sha256": self.scenario_sha256,
            "robot_sha256": self.robot_sha256,
            "controllers": list(self.controllers),
            "store": spec.store,
            "timeseries_every": self.timeseries_every,
            "grid": spec.grid,
            "draws": {path: dist.model_dump(exclude_none=True) for path, dist in spec.draws.items()},
            "seed": spec.seed,
            "samples_per_point": spec.samples,
            "samples": [{"id": s.id, "values": s.values} for s in self.samples],
        }

    def fingerprint(self) -> str:
        """sha256 of what the sweep will run: the sweep file, the base scenario and robot, the samples."""
        samples = [{"id": s.id, "values": s.values} for s in self.samples]
        return sweep_fingerprint(self.file_sha256, self.scenario_sha256, self.robot_sha256, self.controllers, samples)


def load_sweep(path: str | os.PathLike[str]) -> tuple[Sweep, ScenarioSource]:
    """Load, expand and check a sweep file; raises :class:`SpacectlFileError` with every problem found."""
    path = Path(path)
    located = load_yaml(path)
    spec = validate_model(SweepFile, located, path)
    positions = _positions(located, spec)

    def problem(loc: tuple[Hashable, ...], message: str) -> Problem:
        line, column = located.position(loc, key=len(loc) == 2 and loc[0] in ("grid", "draws"))
        return Problem(str(path), line, column, ".".join(map(str, loc)), message)

    scenario_path = Path(os.path.normpath(path.parent / spec.scenario))
    if not scenario_path.is_file():
        raise SpacectlFileError([problem(("scenario",), f"scenario file not found (looked for {scenario_path})")])
    source = ScenarioSource(scenario_path)
    base = source.document()
    controllers, dropped = _controllers(spec, base, problem)
    _check_axes(spec, base, source, controllers, problem)
    sweep = Sweep(
        path=path,
        spec=spec,
        scenario_path=scenario_path,
        controllers=controllers,
        dropped=tuple(dropped),
        samples=tuple(_expand(spec)),
        file_sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
        scenario_sha256=scenario_digest(base),
        robot_sha256=scenario_digest(base["robot"]),  # the robot inline in the resolved document
        positions=positions,
        document=base,
        robot_file=source.merged().robot_path(),
    )
    _check_samples(sweep, source)
    return sweep, source


def _positions(located: Located, spec: SweepFile) -> dict[tuple[Hashable, ...], tuple[int, int]]:
    """Where each axis (its key), each grid value and the controllers list are written in the sweep file."""
    out: dict[tuple[Hashable, ...], tuple[int, int]] = {("controllers",): located.position(("controllers",))}
    for path, values in spec.grid.items():
        out[("grid", path)] = located.position(("grid", path), key=True)
        for i, value in enumerate(values):  # a value given twice: at its first place
            out.setdefault(("grid", path, _value_key(value)), located.position(("grid", path, i)))
    for path in spec.draws:
        out[("draws", path)] = located.position(("draws", path), key=True)
    return out


def _controllers(spec: SweepFile, base: dict, problem) -> tuple[tuple[str, ...], list[str]]:
    """The controllers to run and the scenario's others (removed from every sample)."""
    have = list(base.get("controllers", {}))
    if spec.controllers is None:
        return tuple(have), []
    unknown = [problem(("controllers", i), f"the scenario has no controller {c!r} (it has: {', '.join(have)})")
               for i, c in enumerate(spec.controllers) if c not in have]  # fmt: skip
    if unknown:
        raise SpacectlFileError(unknown)
    return tuple(spec.controllers), [c for c in have if c not in spec.controllers]


def _check_axes(spec: SweepFile, base: dict, source: ScenarioSource, controllers: Sequence[str], problem) -> None:
    """Each axis path names a field of the scenario, and not one of a controller the sweep leaves out (unless
    one of the sweep's controllers copies that field from it with ``from:``)."""
    from ..scenario.overrides import resolve_path

    problems = []
    for section, paths in (("grid", spec.grid), ("draws", spec.draws)):
        for path in paths:
            try:
                loc = resolve_path(base, path, ScenarioFile)
            except ValueError as exc:
                problems.append(problem((section, path), str(exc)))
                continue
            if loc[0] != "controllers" or len(loc) < 2 or loc[1] in controllers:
                continue
            if not source.copies(str(loc[1]), str(loc[2]) if len(loc) > 2 else None) & set(controllers):
                message = f"controller {loc[1]!r} is not among the sweep's controllers, nor copied by one of them"
                problems.append(problem((section, path), message))
    if problems:
        raise SpacectlFileError(problems)


def _expand(spec: SweepFile) -> list[Sample]:
    draws = {
        path: dist.draw(np.random.default_rng([spec.seed, zlib.crc32(path.encode())]), spec.samples or 0)
        for path, dist in spec.draws.items()
    }
    points = list(itertools.product(*spec.grid.values())) if spec.grid else [()]
    n = spec.samples if spec.draws else 1
    width = max(4, len(str(len(points) * n - 1)))
    samples = []
    for point in points:
        for k in range(n):
            values = {**dict(zip(spec.grid, point, strict=True)), **{p: v[k] for p, v in draws.items()}}
            samples.append(Sample(f"s{len(samples):0{width}d}", values))
    return samples


def _check_samples(sweep: Sweep, source: ScenarioSource) -> None:
    """Every sample's scenario resolved (up to :data:`FULL_CHECK` samples), or its structures'
    (:func:`representatives`); raises the first 20 distinct problems."""
    checked = sweep.samples if len(sweep.samples) <= FULL_CHECK else representatives(sweep.samples)
    problems: dict[tuple[str, int, str], Problem] = {}
    alike: dict[tuple[str, int, str], int] = {}
    for sample in checked:
        try:
            source.load(sweep.overrides(sample))
        except SpacectlFileError as exc:
            for p in exc.problems:
                key = (p.path, p.line, p.field)  # one line per axis and field, not one per sample
                if key not in problems:
                    p.message += f" (sample {sample.id})" if len(sweep.samples) > 1 else ""
                    problems[key] = p
                alike[key] = alike.get(key, 0) + 1
        if len(problems) >= 20:
            break
    for key, p in problems.items():
        if alike[key] > 1 and checked is sweep.samples:  # a count among representatives would understate it
            p.message += f"; {alike[key] - 1} more samples alike"
    if problems:
        raise SpacectlFileError(list(problems.values()))


def representatives(samples: Sequence[Sample]) -> list[Sample]:
    """The samples that stand for all, in order: per structure (each value's kind: a number by its type,
    anything else by itself), its first sample and the samples with each numeric axis's smallest and
    largest value; and every sample with a float that is not finite. A bound on a field's own value
    (``> 0``, ``<= 1``, finite) that holds at an axis's extremes holds for every value between."""
    if not samples:
        return []
    columns = [[s.values[path] for s in samples] for path in samples[0].values]
    groups: dict[tuple[str, ...], list[int]] = {}
    for i, structure in enumerate(zip(*([_kind(v) for v in column] for column in columns), strict=True)):
        groups.setdefault(structure, []).append(i)
    chosen: set[int] = set()
    for structure, members in groups.items():
        chosen.add(members[0])
        for column, kind in zip(columns, structure, strict=True):
            if kind == "float":
                bad = [i for i in members if not math.isfinite(column[i])]
                chosen.update(bad)
                members = [i for i in members if math.isfinite(column[i])] if bad else members
            if kind in ("int", "float") and members:
                chosen.update((min(members, key=column.__getitem__), max(members, key=column.__getitem__)))
    return [samples[i] for i in sorted(chosen)]


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _kind(value: Any) -> str:
    """What a sample's value is for its structure: a number's type, or the value itself."""
    return type(value).__name__ if _is_number(value) else _value_key(value)


def _value_key(value: Any) -> str:
    """A value as a key (values may be lists or mappings, numbers not finite: those are the checks' to refuse)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
