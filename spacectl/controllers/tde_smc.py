"""TDE-based sliding-mode control, Eqs. 36-40 and 44: F = Hbar (q''_d + Lambda e') + N_hat + G sat(s, psi).

N_hat = F(t - delta) - Hbar q''(t - delta) (Eqs. 37b, 38). The delayed acceleration is estimated from the
measurements as (dq_k - dq_{k-1}) / delta, the mean acceleration over the last period, during which
F_{k-1} was held: the form used by practical time-delay controllers, and the one consistent with a
zero-order hold (it needs no differentiation of a noisy signal twice). At the first sample there is no
history and N_hat = 0. Eq. 39 writes H where Eq. 44 writes Hbar; Hbar is used.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..robot import Robot
from ..spatial import jit
from .base import Controller, ControllerType, PerDof, per_dof
from .ctc_smc import SlidingConfig, sliding_terms

LAW_ID = 2


class TDESMCConfig(SlidingConfig):
    type: Literal["tde_smc"] = "tde_smc"
    h_bar: PerDof = Field(description="constant diagonal Hbar of Eq. 36 (kg, kg m^2)")


@jit
def tde_smc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data):
    """params = [Lambda, G, psi, mode, Hbar, delta]; memory = [F_{k-1}, dq_{k-1}, has_history]."""
    n = dq.shape[0]
    u, robust, _ = sliding_terms(n, params, model.kind, q, dq, q_d, dq_d, ddq_d)
    h_bar = params[3 * n + 1 : 4 * n + 1]
    delta = params[4 * n + 1]
    F_prev, dq_prev = memory[0:n], memory[n : 2 * n]
    N_hat = np.zeros(n)
    if memory[2 * n] > 0.0:
        N_hat = F_prev - h_bar * (dq - dq_prev) / delta  # Eq. 38
    F = h_bar * u + N_hat + robust  # Eqs. 40, 44
    memory[0:n] = F
    memory[n : 2 * n] = dq
    memory[2 * n] = 1.0
    return F


def build(name: str, config: TDESMCConfig, robot: Robot) -> Controller:
    n = robot.nv
    params = np.concatenate([*config.sliding_params(n), per_dof(config.h_bar, n, "h_bar"), np.array([config.period])])
    return Controller(
        name,
        "tde_smc",
        config.period,
        LAW_ID,
        params,
        2 * n + 1,
        tde_smc_law,
        config.model_dump(by_alias=True),
    )


TYPE = ControllerType("tde_smc", TDESMCConfig, build, "TDE-based sliding-mode control (Eqs. 36-40, 44)")
