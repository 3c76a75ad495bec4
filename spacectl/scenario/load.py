"""Loading a scenario: its ``extends:`` chain merged and checked with its robot file
(:mod:`spacectl.scenario.chain`), then resolved against the robot (:func:`spacectl.scenario.resolve`) into a
runnable :class:`~spacectl.scenario.resolve.Scenario`, every problem located as ``file:line:column: field:
message`` in the file that supplied the offending value, all of them at once. Loading never writes anything.

A gain given relative to the inertia (``kp: {per_inertia: 400}``) is resolved here, against the nominal
model at the initial state, and the resolved document holds its numbers: what ``spacectl show`` prints, a
run stores and its provenance hashes, so that a run folder re-runs exactly without the form.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Hashable
from pathlib import Path

from ..files.errors import Problem, SpacectlFileError
from ..files.yamlio import dump_yaml
from ..formats.robot_yaml import robot_description
from ..model.robot import Robot
from .chain import MAX_EXTENDS, Merged, Overrides, ScenarioChain, sorted_problems
from .resolve import Scenario, controller_problems, resolve

__all__ = ["MAX_EXTENDS", "ScenarioSource", "dump_yaml", "load_scenario", "resolved_document"]

Loc = tuple[Hashable, ...]


def resolved_document(path: str | os.PathLike[str], overrides: Overrides = None) -> dict:
    """The scenario with every extends (then ``overrides``) applied, self-contained: no ``extends``, the robot
    inline, each ``{per_inertia: k}`` gain as its numbers (as a run stores it).

    It depends only on the files' content, never on where they are. Its shape and its robot are checked as
    :func:`load_scenario` checks them; only a document with a gain relative to the inertia is resolved
    against its robot (to compute H(q0)), the others are not.
    """
    source = ScenarioSource(path)
    document = source.document(overrides)
    return source.load(overrides).document if inertia_relative(document) else document


def inertia_relative(document: dict) -> bool:
    """Whether a scenario document gives a controller setting as ``{per_inertia: k}``."""
    controllers = document.get("controllers")
    return isinstance(controllers, dict) and any(
        isinstance(value, dict) and "per_inertia" in value
        for settings in controllers.values()
        if isinstance(settings, dict)
        for value in settings.values()
    )


def load_scenario(path: str | os.PathLike[str], overrides: Overrides = None) -> Scenario:
    """Load a scenario file, apply its extends chain, then ``overrides`` (``{"controllers.tde_smc.period":
    0.002}``, see :mod:`spacectl.scenario.overrides`), load its robot and resolve it against the robot.

    Raises :class:`~spacectl.files.errors.SpacectlFileError` with every problem found.
    """
    return ScenarioSource(path).load(overrides)


class ScenarioSource(ScenarioChain):
    """A scenario file's extends chain, read and merged once; :meth:`load` it with any overrides."""

    def load(self, overrides: Overrides = None) -> Scenario:
        """The resolved scenario with ``overrides`` applied; raises :class:`SpacectlFileError` with every
        problem: of the shape, of the robot, and those against the robot even beside the others."""
        merged = self.merged(overrides)
        spec, robot_spec, problems = self.checked(merged)
        scenario = None
        if spec is not None and robot_spec is not None:
            scenario, more = resolve(spec, Robot(robot_description(robot_spec)), robot_spec)
            problems += [_resolve_problem(merged, loc, msg) for loc, msg in more]
        elif spec is not None and spec.controllers is not None:  # an invalid robot: the settings still checked
            problems += [_resolve_problem(merged, loc, msg) for loc, msg in controller_problems(spec)]
        if problems or scenario is None:
            raise SpacectlFileError(sorted_problems(merged, problems))
        robot_file = merged.robot_path()
        return dataclasses.replace(
            scenario,
            source=self.path,
            documents=tuple(d.path for d in merged.docs),
            document=_actuators_by_dof(_with_gains(self.resolved(merged), scenario), scenario),
            robot_file=None if robot_file is None else Path(os.path.abspath(robot_file)),
        )


def _with_gains(document: dict, scenario: Scenario) -> dict:
    """The resolved document with each gain given ``{per_inertia: k}`` as the numbers its controller runs (the
    controllers' settings copied: the merged document they came from is kept for the next load)."""
    if not any(c.per_inertia for c in scenario.controllers.values()):
        return document
    controllers = {name: dict(settings) for name, settings in document["controllers"].items()}
    for name, controller in scenario.controllers.items():
        controllers[name].update({key: controller.config[key] for key in controller.per_inertia})
    return {**document, "controllers": controllers}


def _actuators_by_dof(document: dict, scenario: Scenario) -> dict:
    """The resolved document with an arm's key in an ``actuators:`` mapping written as its joints' DOF names
    (a DOF's own entry kept over its arm's), so that what reads the stored document (the indicators' F_max)
    needs no robot to find a DOF's bound."""
    section, robot = document.get("actuators"), scenario.robot
    arms = [a for a in robot.arm_names if a not in robot.dof_names]
    if not isinstance(section, dict) or not any(isinstance(v, dict) and set(v) & set(arms) for v in section.values()):
        return document
    fields = {}
    for key, value in section.items():
        if isinstance(value, dict):
            found = {robot.dof_names[i]: x for a, x in value.items() if a in arms for i in range(*_span(robot, a))}
            found.update({d: x for d, x in value.items() if d not in arms})
            value = {d: found[d] for d in robot.dof_names if d in found}
        fields[key] = value
    return {**document, "actuators": fields}


def _span(robot, arm: str) -> tuple[int, int]:
    dofs = robot.arm_dofs(arm)
    return dofs.start, dofs.stop


def _resolve_problem(merged: Merged, loc: Loc, message: str) -> Problem:
    """A problem from :func:`~spacectl.scenario.resolve`; a key's own problems point at the key."""
    on_key = message == "unknown field" or message.startswith("invalid key:")
    return merged.problem(loc, message, key=on_key)
