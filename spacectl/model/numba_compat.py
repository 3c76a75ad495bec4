"""The one numba internal spacectl uses, kept here: calling a compiled overload without numba's dispatch.

numba's public call (``dispatcher(*args)``) types every argument at every call to choose the overload;
for a Data, which numba types in Python, that costs more than H for 9 DOF (``bench/bench_dynamics.py``).
:func:`resolved` returns the overload's own entry point (``dispatcher.overloads[sig].entry_point``, a
numba internal) for arguments of fixed types, and the dispatcher itself, which is as right and slower,
when the internal is not there. ``tests/test_numba_compat.py`` fails, naming numba's version, the day it
goes, and checks what spacectl relies on in the experimental StructRef API (:mod:`spacectl.model.tree`).
"""

from __future__ import annotations

from collections.abc import Callable

import numba

__all__ = ["resolved"]


def resolved(dispatcher: Callable, *args) -> Callable:
    """A callable equal to ``dispatcher`` for arguments of the types of ``args``, which must have been
    compiled (or loaded) for them: the overload's entry point when numba exposes it, else ``dispatcher``."""
    overloads = getattr(dispatcher, "overloads", {})
    overload = overloads.get(tuple(numba.typeof(a) for a in args))
    return getattr(overload, "entry_point", None) or dispatcher
