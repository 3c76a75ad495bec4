"""Reference trajectories: fifth-order polynomials, rest to rest, in joint space (Section 4, Fig. 8).

The goals come from task-space grasp targets through inverse kinematics with the base held (station
keeping, :mod:`spacectl.scenario.resolve`), or are given as joint angles. The base reference stays at its initial pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.spatial import jit
from ..model.tree import PLANAR

__all__ = ["QuinticReference", "quintic", "quintic_sample"]


@jit
def quintic(tau: float):
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first two derivatives in tau, tau clipped to [0, 1]."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    t3 = t2 * tau
    return (
        t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * tau + t2),
        60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2),
    )


@jit
def quintic_sample(kind: int, q_start: np.ndarray, q_goal: np.ndarray, duration: float, t: float):
    """(q_d, dq_d, ddq_d) at time t; q_d has the configuration's layout, the rates the velocity's.

    The base coordinates are interpolated too (a planar base may move), except a spatial base's
    quaternion, which is held at its start (station keeping).
    """
    s, ds, dds = quintic(t / duration)
    ds /= duration
    dds /= duration * duration
    delta = q_goal - q_start
    q_d = q_start + s * delta
    if kind == PLANAR:
        return q_d, ds * delta, dds * delta
    for i in range(3, 7):  # element by element, here and below: an array assignment compiles numba's
        q_d[i] = q_start[i]  # broadcasting and its error messages, seconds of a cold start
    nv = q_start.shape[0] - 1
    dq_d = np.zeros(nv)
    ddq_d = np.zeros(nv)
    for i in range(nv):
        if not 3 <= i < 6:  # the base's angular rates stay 0
            j = i if i < 3 else i + 1
            dq_d[i] = ds * delta[j]
            ddq_d[i] = dds * delta[j]
    return q_d, dq_d, ddq_d


@dataclass(frozen=True)
class QuinticReference:
    """Rest-to-rest quintic from q_start to q_goal over ``duration`` seconds, held after."""

    q_start: np.ndarray
    q_goal: np.ndarray
    duration: float

    def sample(self, kind: int, t: float):
        return quintic_sample(kind, self.q_start, self.q_goal, self.duration, t)
