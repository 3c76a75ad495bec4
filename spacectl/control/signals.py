"""What a law may show of its insides: named signals beside F, and gains that are matrices.

A controller type declares its signals (:class:`Signal`: a name, per DOF or one number, a unit); its law then
takes one more argument, ``signals``, an array of ``len(declared)`` rows of n values (n the DOFs), and writes
row i, the i-th declared signal, at every call (a scalar signal in column 0). The loop records the rows at
every sampling instant as the columns ``sig.<name>.<dof>`` (``sig.<name>`` for a scalar). A law may be
given an array of no rows (what a benchmark of the law alone passes): it then writes nothing and should
skip computing what only its signals need. A law that declares no signals keeps the 13-argument law.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba.extending import overload

from ..files.names import SIGNAL_NAME
from ..model.spatial import jit, matvec_n

__all__ = ["SIGNAL_NAME", "Signal", "gain_times", "in_layer_into", "record_into", "row_into", "without_signals"]


@dataclass(frozen=True)
class Signal:
    """A signal a law writes: its ``name``, whether it has one value per DOF or one in all (``per_dof``), its
    unit (one symbol, or for a per-DOF signal (on a length DOF, on a rotation) as :func:`~spacectl.schema.
    units.per_dof` states a field's) and a one-line description (the report's panel title)."""

    name: str
    unit: str | tuple[str, str]
    description: str = ""
    per_dof: bool = True

    def __post_init__(self) -> None:
        if not SIGNAL_NAME.fullmatch(self.name):
            raise ValueError(f"signal name {self.name!r}: a letter, then letters, digits or _")
        if isinstance(self.unit, tuple) and not self.per_dof:
            raise ValueError(f"signal {self.name!r}: a scalar signal has one unit")

    @property
    def units(self) -> str | dict[str, str]:
        """The unit as the stored series' metadata says it: a symbol, or ``{linear, rotational}``."""
        if isinstance(self.unit, str):
            return self.unit
        return {"linear": self.unit[0], "rotational": self.unit[1]}


def gain_times(K: np.ndarray, x: np.ndarray) -> np.ndarray:
    """K x for a gain K given per DOF (a vector: element by element) or as a matrix (compiled: its overload)."""
    return K * x if K.ndim == 1 else K @ x


@overload(gain_times, jit_options={"cache": True, "nogil": True})
def _gain_times(K, x):
    if K.ndim == 1:
        return lambda K, x: K * x  # the per-DOF path, exactly as before matrices
    return lambda K, x: matvec_n(K, x)


@jit
def row_into(signals: np.ndarray, i: int, values: np.ndarray) -> None:
    """signals[i, :] = values, element by element (see :func:`~spacectl.model.spatial.copy_into`)."""
    for j in range(values.shape[0]):
        signals[i, j] = values[j]


@jit
def in_layer_into(signals: np.ndarray, i: int, s: np.ndarray, psi: np.ndarray) -> None:
    """signals[i, j] = 1 where |s_j| < psi_j (inside the boundary layer of Eq. 35), else 0."""
    for j in range(s.shape[0]):
        signals[i, j] = 1.0 if abs(s[j]) < psi[j] else 0.0


@jit
def record_into(series: np.ndarray, k: int, signals: np.ndarray) -> None:
    """series[k] = signals: the loop's record of sample k (nothing for a law of no signals)."""
    for i in range(signals.shape[0]):
        for j in range(signals.shape[1]):
            series[k, i, j] = signals[i, j]


WITHOUT_SIGNALS_SOURCE = """
@njit(inline="always", nogil=True)
def {name}(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de, signals):
    return {law}(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de)
"""
"""The adapter that gives a law of no signals the loop's call (``signals`` dropped), in a generated module."""


def without_signals(law):
    """``law`` (13 arguments, no signals) as the loop calls every law, with ``signals`` last, dropped: compiled
    (inlined into the loop) for a compiled law, plain Python for a plain-Python one."""
    from numba.extending import is_jitted

    if not is_jitted(law):
        return lambda *args: law(*args[:-1])
    namespace: dict = {"njit": __import__("numba").njit, "_law": law}
    exec(WITHOUT_SIGNALS_SOURCE.format(name="adapted", law="_law"), namespace)  # a closure numba cannot cache
    return namespace["adapted"]
