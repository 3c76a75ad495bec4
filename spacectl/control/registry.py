"""The registry of controller types: the built-ins and those of installed packages.

A package adds a type by naming a :class:`~spacectl.control.base.ControllerType` in the entry-point
group ``spacectl.controllers``; scenarios then refer to it by its ``type`` name, never by a Python path.
"""

from __future__ import annotations

from functools import cache
from importlib.metadata import entry_points

from . import ctc, ctc_smc, tde_smc
from .base import ControllerType

__all__ = ["ENTRY_POINT_GROUP", "controller_types", "get_type"]

ENTRY_POINT_GROUP = "spacectl.controllers"
BUILTIN = (ctc.TYPE, ctc_smc.TYPE, tde_smc.TYPE)


@cache
def controller_types() -> dict[str, ControllerType]:
    """Every known controller type by name: built-ins first, then entry points (which may not shadow)."""
    types = {t.name: t for t in BUILTIN}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        entry = ep.load()
        if not isinstance(entry, ControllerType):
            raise TypeError(f"entry point {ep.name!r} ({ep.value}) is not a spacectl ControllerType")
        if entry.name in types:
            raise ValueError(f"entry point {ep.name!r} redefines controller type {entry.name!r}")
        types[entry.name] = entry
    return types


def get_type(name: str) -> ControllerType:
    types = controller_types()
    if name not in types:
        raise KeyError(f"unknown controller type {name!r} (known: {', '.join(sorted(types))})")
    return types[name]
