"""CTC-based sliding-mode control, Eqs. 29-35: s = e' + Lambda e, F = H (q''_d + Lambda e') + C + G sat(s, psi)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..dynamics import mass_matrix_and_bias
from ..kinematics import configuration_error
from ..robot import Robot
from ..spatial import jit
from .base import Controller, ControllerConfig, ControllerType, FieldError, PerDof, per_dof
from .switching import SAT, SGN, switch

LAW_ID = 1


class SlidingConfig(ControllerConfig):
    """The sliding surface (Eq. 29) and the switching term (Eqs. 32, 35) shared by both SMCs."""

    lambda_: PerDof = Field(alias="lambda", description="sliding surface Lambda (1/s)")
    gain: PerDof = Field(description="switching gain G (N, N m)")
    boundary_layer: PerDof = Field(default=0.05, description="boundary layer width psi")
    switching: Literal["sat", "sgn"] = "sat"

    def sliding_params(self, n: int) -> list[np.ndarray]:
        psi = per_dof(self.boundary_layer, n, "boundary_layer")
        if self.switching == "sat" and np.any(psi <= 0.0):
            raise FieldError("boundary_layer", "must be > 0 with switching: sat")
        mode = SAT if self.switching == "sat" else SGN
        return [per_dof(self.lambda_, n, "lambda"), per_dof(self.gain, n, "gain"), psi, np.array([mode])]


class CTCSMCConfig(SlidingConfig):
    type: Literal["ctc_smc"] = "ctc_smc"


@jit
def sliding_terms(n, params, kind, q, dq, q_d, dq_d, ddq_d):
    """(q''_d + Lambda e', G sat(s, psi), s) from params laid out as [Lambda, G, psi, mode]."""
    lam, G, psi, mode = params[0:n], params[n : 2 * n], params[2 * n : 3 * n], params[3 * n]
    e = configuration_error(kind, q_d, q)
    de = dq_d - dq
    s = de + lam * e  # Eq. 29
    return ddq_d + lam * de, G * switch(s, psi, mode), s


@jit
def ctc_smc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data):
    u, robust, _ = sliding_terms(dq.shape[0], params, model.kind, q, dq, q_d, dq_d, ddq_d)
    H, C = mass_matrix_and_bias(model, data, q, dq)
    return H @ u + C + robust  # Eqs. 31-32


def build(name: str, config: CTCSMCConfig, robot: Robot) -> Controller:
    params = np.concatenate(config.sliding_params(robot.nv))
    return Controller(name, "ctc_smc", config.period, LAW_ID, params, 0, ctc_smc_law, config.model_dump(by_alias=True))


TYPE = ControllerType("ctc_smc", CTCSMCConfig, build, "CTC-based sliding-mode control (Eqs. 29-35)")
