"""A compiled kernel bound to a control law: the closed loop (:mod:`spacectl.sim.loop`) and the law-cost
drivers (:mod:`spacectl.sim.lawcost`) each take the law as
their first argument and are made once per law and process as a small generated module
(:func:`~spacectl.model.jitcache.generated_module`) that imports both by name, so that numba inlines the law
and caches the pair on disk, under a name that carries a digest of the law's sources (an edited plugin is
recompiled)."""

from __future__ import annotations

import functools
import hashlib
import inspect
import os
import re
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from numba.extending import is_jitted

from ..control.signals import WITHOUT_SIGNALS_SOURCE, without_signals
from ..model.jitcache import PACKAGE, generated_module, import_path, kernel_files, source_digest

__all__ = ["bound", "law_digest", "law_module"]


def law_digest(law) -> str:
    """A digest of the sources a compiled law's machine code comes from: its module and the modules its
    compiled functions take names from (:func:`~spacectl.model.jitcache.kernel_files`); "spacectl" for a
    built-in law, whose sources already key the cache folder."""
    module = sys.modules.get(law.py_func.__module__)
    path = getattr(module, "__file__", None)
    if path is None or not os.path.isfile(path):
        return hashlib.sha256(law.py_func.__code__.co_code).hexdigest()[:12]
    path = Path(path).resolve()
    if path.is_relative_to(PACKAGE):
        return "spacectl"
    return source_digest(kernel_files([path]))[:12]


def law_module(law: Callable, kernel: Callable, template: str, prefix: str, signals: bool = True) -> ModuleType | None:
    """The module generated from ``template`` for a compiled ``law`` importable by its name (formatted with
    its ``module``, ``name``, the ``digest`` of its sources, the ``params`` of ``kernel`` after the law, and
    ``imported``, ``adapter``: the name the law is imported as and, for a law of no ``signals``, the adapter
    that makes it ``law``), which numba caches on disk; None for a law that is not (a closure, plain Python)
    or when the cache folder cannot be written (then compiled in each process)."""
    where = import_path(law) if is_jitted(law) else None
    if where is None:
        return None
    module, name = where
    params = ", ".join(list(inspect.signature(kernel.py_func).parameters)[1:])
    digest = law_digest(law)
    imported, adapter = ("law", "") if signals else ("_law", WITHOUT_SIGNALS_SOURCE.format(name="law", law="_law"))
    source = template.format(module=module, name=name, params=params, digest=digest, imported=imported, adapter=adapter)
    stem = re.sub(r"\W", "_", f"{prefix}_{module}_{name}_{digest}{'' if signals else '_nosig'}")
    try:
        return generated_module(stem, source)
    except OSError:
        return None


_BOUND: dict[tuple[Callable, Callable, bool], Callable] = {}
_BOUND_LOCK = threading.Lock()  # runs on threads share the loops


def bound(kernel: Callable, law: Callable, signals: bool, template: str, prefix: str) -> Callable:
    """``kernel`` bound to ``law`` (``kernel(law, ...)`` without its first argument), made once per law and
    process: ``run`` of the generated module (:func:`law_module`) for a compiled law importable by its name;
    another compiled law (a closure, say), or any when the cache folder cannot be written, ``kernel``
    compiled in each process; a plain-Python law ``kernel``'s source, uncompiled. ``signals``: whether the
    law takes the ``signals`` argument (its type declares signals), else it is called through an adapter
    that drops it."""
    with _BOUND_LOCK:
        loop = _BOUND.get((kernel, law, signals))
        if loop is None:
            called = law if signals else without_signals(law)
            loop = functools.partial(kernel if is_jitted(law) else kernel.py_func, called)
            module = law_module(law, kernel, template, prefix, signals)
            if module is not None:
                loop = module.run
            _BOUND[(kernel, law, signals)] = loop
        return loop
