"""A third-party controller package for spacectl: a model-free joint-space PD law, F = K_P e + K_D e'.

It registers through the entry-point group ``spacectl.controllers`` (see pyproject.toml beside this file)
two types with the same config: ``pd``, a plain-Python law, which spacectl runs in the same sampled-data
loop as its built-in laws (``SAMPLES`` records the instants at which it was called, so a test can check
the sampling), and ``pd_jit``, the same law compiled with numba, which spacectl compiles into its loop once
per process and caches on disk; and ``pd_sig``, the compiled law showing its insides: it declares a signal
(``P_TERM``, the proportional term K_P e, per DOF, in N or N m) and so takes the ``signals`` argument, row 0
of which it writes (when it has rows: a benchmark of the law alone passes none), recorded by spacectl as the
time series' ``sig.p_term.<dof>`` columns.
"""

from __future__ import annotations

from typing import Literal

from numba import njit

from spacectl.control import ControllerConfig, ControllerType
from spacectl.control.base import PerDof
from spacectl.control.signals import Signal

SAMPLES: list[float] = []


class PDConfig(ControllerConfig):
    type: Literal["pd", "pd_jit", "pd_sig"] = "pd"
    kp: PerDof
    kd: PerDof


def pd_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
    SAMPLES.append(t)
    return params.kp * e + params.kd * de


@njit(cache=True)
def pd_jit_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
    return params.kp * e + params.kd * de


P_TERM = Signal("p_term", ("N", "N m"), "the proportional term K_P e")


@njit(cache=True)
def pd_sig_law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de, signals):
    p = params.kp * e
    if signals.shape[0] > 0:  # row i: the i-th declared signal
        for j in range(p.shape[0]):
            signals[0, j] = p[j]
    return p + params.kd * de


TYPE = ControllerType("pd", PDConfig, pd_law, "joint-space PD, no model (a plugin example)")
JIT_TYPE = ControllerType("pd_jit", PDConfig, pd_jit_law, "joint-space PD compiled with numba (a plugin example)")
SIG_TYPE = ControllerType(
    "pd_sig", PDConfig, pd_sig_law, "joint-space PD showing its proportional term (a plugin example)", signals=(P_TERM,)
)
