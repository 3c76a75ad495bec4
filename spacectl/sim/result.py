"""What a closed-loop run gives: :class:`RunResult` and its status, ``OK`` or ``DIVERGED``.

Apart from the loop (:mod:`spacectl.sim.loop`) so that reading, comparing and reporting stored runs needs
neither numba nor the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DIVERGED", "OK", "RunResult"]

OK = "ok"
DIVERGED = "diverged"


@dataclass(frozen=True)
class RunResult:
    """One closed-loop run: sampled time series (one row per sampling instant), status and bookkeeping."""

    scenario: str
    controller: str
    dof_names: tuple[str, ...]
    period: float
    substeps: int
    status: str
    diverged_at: float | None
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    F: np.ndarray
    e: np.ndarray
    momentum_residual: np.ndarray
    wall_time: float  # the simulation itself
    compile_time: float = 0.0  # compiling or loading the loop from numba's cache, before it
    reason: str | None = None  # why a diverged run stopped, when the loop knows more than the time

    @property
    def de(self) -> np.ndarray:
        return self.dq_d - self.dq
