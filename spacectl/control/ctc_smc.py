"""CTC-based sliding-mode control, Eqs. 29-35: s = e' + Lambda e, F = H (q''_d + Lambda e') + C + G sat(s, psi).

Lambda is given per DOF (a diagonal) or as a full symmetric positive-definite matrix. The law shows the
sliding variable s and whether each DOF is inside the boundary layer (:data:`SLIDING_SIGNALS`).
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from ..model.dynamics import mass_matrix_and_bias
from ..model.spatial import jit, matvec_n
from ..schema.units import per_dof, unit
from .base import (
    ControllerConfig,
    ControllerType,
    FieldError,
    NonNegativePerDof,
    NonNegativePerDofOrMatrix,
    law_parameters,
)
from .signals import Signal, gain_times, in_layer_into, row_into
from .switching import SAT, SGN, switch


class SlidingConfig(ControllerConfig):
    """The sliding surface (Eq. 29) and the switching term (Eqs. 32, 35) shared by both SMCs."""

    lambda_: NonNegativePerDofOrMatrix = Field(
        alias="lambda",
        description="Lambda of the sliding surface s = e' + Lambda e (Eq. 29): per DOF, each >= 0, or a symmetric"
        " positive-definite n x n matrix",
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


SLIDING_SIGNALS = (
    Signal("s", ("m/s", "rad/s"), "sliding variable s = e' + Lambda e (Eq. 29)"),
    Signal("in_layer", "1", "inside the boundary layer, |s_i| < psi_i (Eq. 35): 1, else 0"),
)
"""The signals of both SMCs, rows 0 and 1 of their ``signals``."""


@jit
def sliding_terms(params, e, de, ddq_d):
    """(q''_d + Lambda e', G sat(s, psi), s) of the sliding surface s = e' + Lambda e (Eqs. 29, 32, 35)."""
    lam = params.lambda_
    s = de + gain_times(lam, e)  # Eq. 29
    return ddq_d + gain_times(lam, de), params.gain * switch(s, params.boundary_layer, params.switching), s


@jit
def sliding_signals_into(signals, params, s):
    """Rows 0 and 1 of :data:`SLIDING_SIGNALS`: s and the boundary-layer flag, when signals are asked for."""
    if signals.shape[0] > 0:
        row_into(signals, 0, s)
        in_layer_into(signals, 1, s, params.boundary_layer)


@jit
def ctc_smc_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de, signals):
    u, robust, s = sliding_terms(params, e, de, ddq_d)
    H, C = mass_matrix_and_bias(model, data, q, dq)
    sliding_signals_into(signals, params, s)
    return matvec_n(H, u) + C + robust  # Eqs. 31-32


TYPE = ControllerType(
    "ctc_smc", CTCSMCConfig, ctc_smc_law, "CTC-based sliding-mode control (Eqs. 29-35)", signals=SLIDING_SIGNALS
)
