"""Compiled entry points for calls from Python: ``entry_for(kernel)(data, args)`` is ``kernel(data.model,
data, *args)``.

The kernels take ``(model, data, ...)`` as the closed loop calls them from compiled code. Called from
Python, numba would unbox the Model's ten arrays on every call, which costs more than H for 9 DOF; the
entry takes the Data alone (it carries its Model, :class:`spacectl.model.Data`), one pointer to unbox.
Each entry is made once per kernel and process, and cached on disk under the kernel's name.
"""

from __future__ import annotations

import threading
import types
from collections.abc import Callable

from numba import njit

__all__ = ["entry_for"]

kernel: Callable | None = None
"""The kernel :func:`_entry` calls: each copy that :func:`entry_for` makes binds its own."""


def _entry(data, args):
    return kernel(data.model, data, *args)


_ENTRIES: dict[Callable, Callable] = {}
_LOCK = threading.Lock()


def entry_for(kern: Callable) -> Callable:
    """The compiled ``(data, args) -> kern(data.model, data, *args)`` for a kernel of the package."""
    with _LOCK:
        entry = _ENTRIES.get(kern)
        if entry is None:
            fn = types.FunctionType(_entry.__code__, {**_entry.__globals__, "kernel": kern}, "_entry")
            fn.__qualname__ = f"_entry__{kern.py_func.__module__.replace('.', '_')}_{kern.py_func.__name__}"
            entry = _ENTRIES[kern] = njit(cache=True, nogil=True)(fn)
        return entry
