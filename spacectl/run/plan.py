"""Planning runs: which (scenario, controller, place in a store) to make, and which are stored already.

A run is a resolved scenario, one of its controllers and a place in a store (``root/name/controller``,
:class:`~spacectl.run.worker.Job`); a :class:`Plan` is the runs asked for, in order, with the outcome of
those not to be made again. :func:`plan_runs` plans ``spacectl run`` and :func:`spacectl.run_scenarios`
(every controller of every scenario, or the ones asked for; a stored run is ``exists`` unless forced),
:func:`plan_sweep` a sweep (every sample and controller; the stored ones are left, so that a resumed
sweep makes exactly the missing runs). Both are executed by :mod:`spacectl.run.execute`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..files.errors import SpacectlFileError
from ..sim.result import Status
from ..store.runs import run_dir
from ..store.sweep import StoreState, read_manifest, store_state
from .worker import Job, Outcome, ScenarioRecipe, exists_error

if TYPE_CHECKING:
    from pathlib import Path

    from ..scenario.overrides import Override
    from ..scenario.resolve import Scenario
    from .expand import Sweep

__all__ = ["Plan", "PlanError", "load_scenarios", "plan_runs", "plan_sweep"]


class PlanError(ValueError):
    """Runs that cannot be planned as asked: a controller no scenario has, two scenarios of one name, a
    scenario with no resolved document to store."""


@dataclass
class Plan:
    """The runs asked for, in order; ``done``: by index into ``jobs``, the outcome of those not to make
    (already stored)."""

    jobs: list[Job]
    done: dict[int, Outcome] = field(default_factory=dict)

    @property
    def todo(self) -> list[Job]:
        """The jobs to make, in order."""
        return [job for i, job in enumerate(self.jobs) if i not in self.done]

    def outcomes(self, made: Sequence[Outcome]) -> list[Outcome]:
        """Every job's outcome in order: those done before, and ``made`` (of :attr:`todo`, in its order)."""
        rest = iter(made)
        return [self.done[i] if i in self.done else next(rest) for i in range(len(self.jobs))]


def load_scenarios(paths: Sequence[str | os.PathLike[str]], overrides: Sequence[Override] = ()) -> dict[str, Scenario]:
    """Every scenario file (each with ``overrides``) by path, each path once, in order; all problems of all
    files in one :class:`SpacectlFileError`."""
    from ..scenario.load import load_scenario

    loaded: dict[str, Scenario] = {}
    problems = []
    for path in map(os.fspath, paths):
        if path in loaded:
            continue
        try:
            loaded[path] = load_scenario(path, overrides)
        except SpacectlFileError as exc:
            problems.extend(exc.problems)
    if problems:
        raise SpacectlFileError(problems)
    return loaded


def plan_runs(
    scenarios: Sequence[Scenario],
    out: str | os.PathLike[str],
    controllers: Sequence[str] = (),
    *,
    force: bool = False,
    command: Sequence[str] = (),
) -> Plan:
    """Every controller of every scenario (or the ``controllers`` asked for, where a scenario has them),
    stored as ``out/scenario/controller``; a run already stored is ``exists`` (not made) unless ``force``."""
    scenarios = list({id(s): s for s in scenarios}.values())
    by_name: dict[str, Scenario] = {}
    for scenario in scenarios:
        if scenario.name in by_name:
            first = by_name[scenario.name].source
            raise PlanError(f"{first} and {scenario.source} both define the scenario {scenario.name!r}")
        if scenario.document is None:
            raise PlanError(f"scenario {scenario.name!r} has no resolved document to store (load it from its file)")
        by_name[scenario.name] = scenario
    known = {name for scenario in scenarios for name in scenario.controllers}
    unknown = [name for name in dict.fromkeys(controllers) if name not in known]
    if unknown:
        have = "; ".join(f"{s.name}: {', '.join(s.controllers)}" for s in scenarios)
        raise PlanError(f"unknown controller {', '.join(map(repr, unknown))} (scenarios have {have})")
    root, command = os.fspath(out), tuple(command)
    plan = Plan([])
    for scenario in scenarios:
        for controller in scenario.controllers:
            if controllers and controller not in controllers:
                continue
            job = Job(scenario, controller, root, scenario.name, force=force, command=command)
            target = run_dir(root, scenario.name, controller)
            if not force and os.path.lexists(target):
                plan.done[len(plan.jobs)] = Outcome(
                    job.name, controller, Status.EXISTS, path=str(target), error=exists_error(target)
                )
            plan.jobs.append(job)
    return plan


def plan_sweep(
    sweep: Sweep,
    root: Path,
    command: Sequence[str] = (),
    state: StoreState | None = None,
    keep: Callable[[str, str], bool] | None = None,
) -> Plan:
    """Every (sample, controller) of the sweep, a row of its dataset (the parent writes it from the
    outcome), and a run folder ``root/sample/controller`` with ``store: full`` or where ``keep(sample,
    controller)`` (``--keep``: with its time series); those with a sound run
    (``state``, read from the store when not given) are done (``exists``), so that the plan makes exactly
    the missing and the damaged runs (replaced: a sweep's jobs are forced, since the sweep owns its store).

    Each job carries the base scenario's document as the sweep checked it and the sample's overrides
    (:class:`~spacectl.run.worker.ScenarioRecipe`): no worker reads the scenario files again."""
    from ..files.yamlio import dump_yaml

    if sweep.document is None:
        raise PlanError(f"sweep {sweep.name!r} has no checked scenario document (load it with load_sweep)")
    if state is None:
        state = store_state(root, read_manifest(root))
    fingerprint = sweep.fingerprint()
    text = dump_yaml(sweep.document)
    robot_file = None if sweep.robot_file is None else os.path.abspath(sweep.robot_file)
    source, place, command = os.fspath(sweep.scenario_path), os.fspath(root), tuple(command)  # one each, shared
    plan = Plan([])
    for sample in sweep.samples:
        recipe = ScenarioRecipe(text, tuple(sweep.overrides(sample)), fingerprint, source, robot_file).inlined()
        # (a sample's robot file read here: a worker elsewhere opens no file)
        record = {
            "sweep": {"name": sweep.name, "sample": sample.id, "values": sample.values, "fingerprint": fingerprint}
        }
        for controller in sweep.controllers:
            kept = sweep.timeseries_every is not None or (keep is not None and keep(sample.id, controller))
            job = Job(
                recipe, controller, place, sample.id, force=True, timeseries_every=sweep.timeseries_every or 1,
                provenance=record, command=command, keep=kept,
            )  # fmt: skip
            if (sample.id, controller) in state.stored:
                path = os.path.join(place, sample.id, controller)
                plan.done[len(plan.jobs)] = Outcome(sample.id, controller, Status.EXISTS, path=path)
            plan.jobs.append(job)
    return plan
