"""spacectl: decoupling control of multi-arm free-flying space robots (Zhang et al.).

Public API: ``load_robot``, ``Robot``, ``load_scenario``, ``simulate`` (one run, in memory),
``run_scenarios`` (runs into a run store, as ``spacectl run`` makes them, for ``spacectl report`` and
``spacectl compare`` to read) and ``load_run`` (a stored run as data). They are imported on first use
(PEP 562), so that a command or a module that needs no kernels (reading, comparing and reporting stored
runs, ``spacectl --help``) does not import numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

if TYPE_CHECKING:
    from .formats.robots import load_robot
    from .model.robot import Kinematics, Robot
    from .run.execute import run_scenarios
    from .run.simulation import simulate
    from .scenario.load import load_scenario
    from .sim.result import Status
    from .store.runs import load_run

__all__ = [
    "Kinematics",
    "Robot",
    "Status",
    "__version__",
    "load_robot",
    "load_run",
    "load_scenario",
    "run_scenarios",
    "simulate",
]

_LAZY = {
    "Kinematics": "model.robot",
    "Robot": "model.robot",
    "load_robot": "formats.robots",
    "load_run": "store.runs",
    "load_scenario": "scenario.load",
    "run_scenarios": "run.execute",
    "Status": "sim.result",
    "simulate": "run.simulation",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
