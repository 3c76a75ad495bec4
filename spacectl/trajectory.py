"""Reference trajectories: fifth-order polynomials, rest to rest, in joint space (Section 4, Fig. 8).

The goals come from task-space grasp targets through inverse kinematics with the base held (station
keeping, :mod:`spacectl.scenario`), or are given as joint angles. The base reference stays at its initial pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import PLANAR
from .spatial import jit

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
    q_d[3:7] = q_start[3:7]
    nv = q_start.shape[0] - 1
    dq_d = np.zeros(nv)
    ddq_d = np.zeros(nv)
    dq_d[0:3] = ds * delta[0:3]
    ddq_d[0:3] = dds * delta[0:3]
    dq_d[6:] = ds * delta[7:]
    ddq_d[6:] = dds * delta[7:]
    return q_d, dq_d, ddq_d


@dataclass(frozen=True)
class QuinticReference:
    """Rest-to-rest quintic from q_start to q_goal over ``duration`` seconds, held after."""

    q_start: np.ndarray
    q_goal: np.ndarray
    duration: float

    def sample(self, kind: int, t: float):
        return quintic_sample(kind, self.q_start, self.q_goal, self.duration, t)
