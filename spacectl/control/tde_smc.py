"""TDE-based sliding-mode control, Eqs. 36-40 and 44: F = Hbar (q''_d + Lambda e') + N_hat + G sat(s, psi).

N_hat = F(t - delta) - Hbar q''(t - delta) (Eqs. 37b, 38). The delayed acceleration is estimated from the
measurements as (dq_k - dq_{k-1}) / delta, the mean acceleration over the last period, during which
F_{k-1} was held: the form used by practical time-delay controllers, and the one consistent with a
zero-order hold (it needs no differentiation of a noisy signal twice). At the first sample there is no
history and N_hat = 0. Eq. 39 writes H where Eq. 44 writes Hbar; Hbar is used. The law shows s, the
boundary-layer flag (as the CTC-SMC) and N_hat.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from pydantic import Field

from ..model.spatial import copy_into, jit
from ..schema.units import per_dof
from .base import ControllerType, PositivePerDofOrInertia
from .ctc_smc import SLIDING_SIGNALS, SlidingConfig, sliding_signals_into, sliding_terms
from .signals import Signal, row_into


class TDESMCConfig(SlidingConfig):
    type: Literal["tde_smc"] = "tde_smc"
    h_bar: PositivePerDofOrInertia = Field(
        description="constant diagonal Hbar of Eq. 36, each > 0; {per_inertia: k}: Hbar_ii = k H_ii(q0)",
        json_schema_extra=per_dof("kg", "kg m^2", per_inertia="1"),
    )


class TDEMemory(NamedTuple):
    """F_{k-1}, dq_{k-1} and whether they exist yet (has_history[0])."""

    F_prev: np.ndarray
    dq_prev: np.ndarray
    has_history: np.ndarray

    @classmethod
    def zeros(cls, n: int) -> TDEMemory:
        return cls(np.zeros(n), np.zeros(n), np.zeros(1, dtype=np.bool_))


TDE_SIGNALS = (
    *SLIDING_SIGNALS,
    Signal("N_hat", ("N", "N m"), "TDE estimate N_hat = F(t - delta) - Hbar q''(t - delta) (Eq. 38)"),
)


@jit
def tde_smc_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de, signals):
    u, robust, s = sliding_terms(params, e, de, ddq_d)
    h_bar = params.h_bar
    N_hat = np.zeros(dq.shape[0])
    if memory.has_history[0]:
        N_hat = memory.F_prev - h_bar * (dq - memory.dq_prev) / delta  # Eq. 38
    F = h_bar * u + N_hat + robust  # Eqs. 40, 44
    sliding_signals_into(signals, params, s)
    if signals.shape[0] > 0:
        row_into(signals, 2, N_hat)
    copy_into(memory.F_prev, F)
    copy_into(memory.dq_prev, dq)
    memory.has_history[0] = True
    return F


TYPE = ControllerType(
    "tde_smc",
    TDESMCConfig,
    tde_smc_law,
    "TDE-based sliding-mode control (Eqs. 36-40, 44)",
    TDEMemory.zeros,
    TDE_SIGNALS,
)
