"""CTC-based sliding-mode control, Eqs. 29-35: s = e' + Lambda e, F = H (q''_d + Lambda e') + C + G sat(s, psi)."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from ..model.dynamics import mass_matrix_and_bias
from ..model.spatial import jit, matvec_n
from ..schema.units import per_dof, unit
from .base import ControllerConfig, ControllerType, FieldError, NonNegativePerDof, law_parameters
from .switching import SAT, SGN, switch


class SlidingConfig(ControllerConfig):
    """The sliding surface (Eq. 29) and the switching term (Eqs. 32, 35) shared by both SMCs."""

    lambda_: NonNegativePerDof = Field(
        alias="lambda",
        description="Lambda of the sliding surface s = e' + Lambda e (Eq. 29), each >= 0",
        json_schema_extra=unit("1/s"),
    )
    gain: NonNegativePerDof = Field(
        description="switching gain G (Eq. 32), each >= 0", json_schema_extra=per_dof("N", "N m")
    )
    boundary_layer: NonNegativePerDof = Field(
        default=0.05,
        description="boundary layer width psi of sat(s, psi) (Eq. 35), each >= 0; s is a velocity",
        json_schema_extra=per_dof("m/s", "rad/s"),
    )
    switching: Literal["sat", "sgn"] = "sat"

    codes: ClassVar[dict[str, dict[str, int]]] = {"switching": {"sat": SAT, "sgn": SGN}}

    def law_parameters(self, n: int) -> tuple:
        params = law_parameters(self, n)
        if self.switching == "sat" and np.any(params.boundary_layer <= 0.0):
            raise FieldError("boundary_layer", "must be > 0 with switching: sat")
        return params


class CTCSMCConfig(SlidingConfig):
    type: Literal["ctc_smc"] = "ctc_smc"


@jit
def sliding_terms(params, e, de, ddq_d):
    """(q''_d + Lambda e', G sat(s, psi), s) of the sliding surface s = e' + Lambda e (Eqs. 29, 32, 35)."""
    lam = params.lambda_
    s = de + lam * e  # Eq. 29
    return ddq_d + lam * de, params.gain * switch(s, params.boundary_layer, params.switching), s


@jit
def ctc_smc_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
    u, robust, _ = sliding_terms(params, e, de, ddq_d)
    H, C = mass_matrix_and_bias(model, data, q, dq)
    return matvec_n(H, u) + C + robust  # Eqs. 31-32


TYPE = ControllerType("ctc_smc", CTCSMCConfig, ctc_smc_law, "CTC-based sliding-mode control (Eqs. 29-35)")
