"""spacectl: decoupling control of multi-arm free-flying space robots (Zhang et al.).

Public API: ``load_robot``, ``Robot``, ``load_scenario``, ``simulate``. They are imported on first use
(PEP 562), so that a command or a module that needs no kernels (reading, comparing and reporting stored runs,
``spacectl --help``) does not import numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

if TYPE_CHECKING:
    from .formats.robot_yaml import load_robot
    from .model.robot import Kinematics, Robot
    from .scenario.load import load_scenario
    from .scenario.resolve import Scenario
    from .sim.loop import RunResult

__all__ = ["Kinematics", "Robot", "__version__", "load_robot", "load_scenario", "simulate"]

_LAZY = {
    "Kinematics": "model.robot",
    "Robot": "model.robot",
    "load_robot": "formats.robot_yaml",
    "load_scenario": "scenario.load",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def simulate(scenario: Scenario, controller_name: str) -> RunResult:
    """Run one of a scenario's controllers in closed loop on its true plant (``scenario.simulate``)."""
    return scenario.simulate(controller_name)
