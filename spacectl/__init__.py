"""spacectl: decoupling control of multi-arm free-flying space robots (Zhang et al.).

Public API: ``load_robot``, ``Robot``, ``load_scenario``, ``simulate``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import _jitcache  # noqa: F401  (before any kernel module)
from ._version import __version__
from .robot import Kinematics, Robot, load_robot
from .scenario_loader import load_scenario

if TYPE_CHECKING:
    from .scenario import Scenario
    from .simulate import RunResult

__all__ = ["Kinematics", "Robot", "__version__", "load_robot", "load_scenario", "simulate"]


def simulate(scenario: Scenario, controller_name: str) -> RunResult:
    """Run one of a scenario's controllers in closed loop on its true plant (``scenario.simulate``)."""
    return scenario.simulate(controller_name)
