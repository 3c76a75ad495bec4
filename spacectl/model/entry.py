"""Compiled entry points for calls from Python: ``entry_for(kernel)(data, args)`` is ``kernel(data.model,
data, *args)``; ``entry_for(kernel, result=False)`` drops the result (a kernel that writes it into the Data,
which Python then reads in place: boxing a returned array costs a third of H for 9 DOF).

The kernels take ``(model, data, ...)`` as the closed loop calls them from compiled code. From Python, the
entry takes the Data alone (it carries its :class:`~spacectl.model.tree.ModelRef`), and
:class:`spacectl.model.robot.Robot` calls the overload it resolved once, not numba's per-call type dispatch,
which costs more than H for 9 DOF. Each entry is made once per kernel and process, and cached on disk under the
kernel's name.
"""

from __future__ import annotations

import threading
import types
from collections.abc import Callable

from numba import njit

from . import jitcache as _jitcache  # noqa: F401  (numba's cache folder set before any entry is compiled or loaded)

__all__ = ["entry_for"]

kernel: Callable | None = None
"""The kernel :func:`_entry` calls: each copy that :func:`entry_for` makes binds its own."""


def _entry(data, args):
    return kernel(data.model, data, *args)


def _entry_void(data, args) -> None:
    kernel(data.model, data, *args)


_ENTRIES: dict[tuple[Callable, bool], Callable] = {}
_LOCK = threading.Lock()


def entry_for(kern: Callable, result: bool = True) -> Callable:
    """The compiled ``(data, args) -> kern(data.model, data, *args)`` for a kernel of the package (None
    returned if not ``result``)."""
    with _LOCK:
        entry = _ENTRIES.get((kern, result))
        if entry is None:
            template = _entry if result else _entry_void
            fn = types.FunctionType(template.__code__, {**template.__globals__, "kernel": kern}, template.__name__)
            name = f"{kern.py_func.__module__}_{kern.py_func.__name__}".replace(".", "_")
            fn.__qualname__ = f"{template.__name__}__{name}"
            entry = _ENTRIES[(kern, result)] = njit(cache=True, nogil=True)(fn)
        return entry
