"""A third-party controller package for spacectl: a model-free joint-space PD law, F = K_P e + K_D e'.

It registers through the entry-point group ``spacectl.controllers`` (see pyproject.toml beside this file);
its law is plain Python, which spacectl runs in the same sampled-data loop as its built-in laws. ``SAMPLES``
records the instants at which the law was called, so a test can check the sampling.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from spacectl.controllers import Controller, ControllerConfig, ControllerType
from spacectl.controllers.base import PerDof, per_dof

SAMPLES: list[float] = []


class PDConfig(ControllerConfig):
    type: Literal["pd"] = "pd"
    kp: PerDof
    kd: PerDof


def pd_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data):
    SAMPLES.append(t)
    n = dq.shape[0]
    return params[:n] * (q_d[-n:] - q[-n:]) + params[n:] * (dq_d - dq)


def build(name: str, config: PDConfig, robot) -> Controller:
    params = np.concatenate([per_dof(config.kp, robot.nv, "kp"), per_dof(config.kd, robot.nv, "kd")])
    return Controller(name, "pd", config.period, -1, params, 0, pd_law, config.model_dump())


TYPE = ControllerType("pd", PDConfig, build, "joint-space PD, no model (a plugin example)")
