"""Computed-torque control, Eq. 25: F = H q''_d + C + K_P e + K_D e'.

Force-level gains (parameters.md): the paper's K_P, K_D only make sense added to H q''_d + C; read as
acceleration gains (F = H (q''_d + K_D e' + K_P e) + C) they would put the poles near -5e5 1/s.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..dynamics import mass_matrix_and_bias
from ..kinematics import configuration_error
from ..robot import Robot
from ..spatial import jit
from .base import Controller, ControllerConfig, ControllerType, PerDof, per_dof

LAW_ID = 0


class CTCConfig(ControllerConfig):
    type: Literal["ctc"] = "ctc"
    kp: PerDof
    kd: PerDof


@jit
def ctc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data):
    n = dq.shape[0]
    kp, kd = params[0:n], params[n : 2 * n]
    e = configuration_error(model.kind, q_d, q)
    de = dq_d - dq
    H, C = mass_matrix_and_bias(model, data, q, dq)
    return H @ ddq_d + C + kp * e + kd * de


def build(name: str, config: CTCConfig, robot: Robot) -> Controller:
    n = robot.nv
    params = np.concatenate([per_dof(config.kp, n, "kp"), per_dof(config.kd, n, "kd")])
    return Controller(name, "ctc", config.period, LAW_ID, params, 0, ctc_law, config.model_dump())


TYPE = ControllerType("ctc", CTCConfig, build, "computed-torque control (Eq. 25), force-level K_P, K_D")
