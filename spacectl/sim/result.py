"""What a closed-loop run gives: :class:`RunResult`, and :class:`Status`, what became of any run.

Apart from the loop (:mod:`spacectl.sim.loop`) so that reading, comparing and reporting stored runs needs
neither numba nor the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

__all__ = ["RunResult", "Status"]


class Status(str, Enum):
    """What became of a run: the one set of statuses the loop, ``metrics.json``, the stores, the sweep
    summary, the Python API and the CLI all say (each a plain string, as it is written in the files)."""

    OK = "ok"  # simulated to the end with the tracking error below max_error (the loop)
    DIVERGED = "diverged"  # the tracking error passed max_error: stored, without indicators (the loop)
    ERROR = "error"  # could not be made or stored: nothing of it is stored, the outcome says why
    EXISTS = "exists"  # already in the store, and not forced: left as it was
    NOT_RUN = "not run"  # an interrupt came before it started
    ABANDONED = "abandoned"  # an interrupt stopped it while it ran: nothing of it is stored
    MISSING = "missing"  # a sweep's run not made yet (the sweep summary)
    CORRUPT = "corrupt"  # a broken run directory (spacectl.store.runs.BrokenRun; the sweep summary)

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @property
    def stored(self) -> bool:
        """Whether a run of this status was made and is in the store (ok or diverged)."""
        return self in (Status.OK, Status.DIVERGED)


@dataclass(frozen=True)
class RunResult:
    """One closed-loop run: sampled time series (one row per sampling instant), status and bookkeeping."""

    scenario: str
    controller: str
    dof_names: tuple[str, ...]
    period: float
    substeps: int
    status: Status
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
