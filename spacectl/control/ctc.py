"""Computed-torque control, Eq. 25: F = H q''_d + C + K_P e + K_D e'.

Force-level gains (parameters.md): the paper's K_P, K_D only make sense added to H q''_d + C; read as
acceleration gains (F = H (q''_d + K_D e' + K_P e) + C) they would put the poles near -5e5 1/s. So K_P e is
a force: K_P in N/m on a length DOF, N m/rad on a rotation, K_D in N s/m, N m s/rad. The law shows the
acceleration it commands of the nominal model, H^-1 (F - C) = q''_d + H^-1 (K_P e + K_D e').
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..model.dynamics import cholesky_solve_into, mass_matrix_and_bias
from ..model.spatial import jit, matvec_n
from ..schema.units import per_dof
from .base import ControllerConfig, ControllerType, PerDofOrInertia
from .signals import Signal, row_into


class CTCConfig(ControllerConfig):
    type: Literal["ctc"] = "ctc"
    kp: PerDofOrInertia = Field(
        description="K_P of Eq. 25, force-level: K_P e is a force; {per_inertia: k}: K_P,i = k H_ii(q0)",
        json_schema_extra=per_dof("N/m", "N m/rad", per_inertia="1/s^2"),
    )
    kd: PerDofOrInertia = Field(
        description="K_D of Eq. 25, force-level: K_D e' is a force; {per_inertia: k}: K_D,i = k H_ii(q0)",
        json_schema_extra=per_dof("N s/m", "N m s/rad", per_inertia="1/s"),
    )


CTC_SIGNALS = (Signal("ddq_cmd", ("m/s^2", "rad/s^2"), "commanded acceleration H^-1 (F - C) of the nominal model"),)


@jit
def ctc_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de, signals):
    H, C = mass_matrix_and_bias(model, data, q, dq)
    F = matvec_n(H, ddq_d) + C + params.kp * e + params.kd * de
    if signals.shape[0] > 0:  # q'' = H^-1 (F - C), into data's Cholesky factor
        ddq = np.empty(F.shape[0])
        cholesky_solve_into(H, F - C, data.L, ddq)
        row_into(signals, 0, ddq)
    return F


TYPE = ControllerType(
    "ctc", CTCConfig, ctc_law, "computed-torque control (Eq. 25), force-level K_P, K_D", signals=CTC_SIGNALS
)
