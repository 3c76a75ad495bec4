"""What the plant receives: the law's F_cmd through a computation delay, a first-order lag, a rate limit and
a saturation, in that order (the scenario's ``actuators:`` section), held over each sampling period.

At sample k, per DOF: u_k = F_cmd,k-k_d (0 before t = k_d delta: nothing computed has reached the output
yet); the lag tau dy/dt = u - y, discretised exactly on the held input: over [t_k, t_k+1] with u_k held,
y(t_k+1) = u_k + (y(t_k) - u_k) a, a = exp(-delta / tau), and the plant receives the lag's mean over the
period, u_k + (y(t_k) - u_k) (tau / delta)(1 - a), so that its impulse over the period is the lag's exactly
(tau = 0: u_k itself); then |F_k - F_k-1| <= rate delta and |F_k| <= f_max. The actuator starts at rest:
y(0) = 0 and F_-1 = 0. Both bounds hold on the F the plant receives (clipping to the saturation after the
rate limit keeps the increment, as F_k-1 is inside it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model.spatial import copy_into, jit
from .disturbances import evaluate

__all__ = ["ActuatorModel", "ActuatorState", "Actuators", "actuate", "no_actuators", "peak_at_rest"]


class Actuators(NamedTuple):
    """The loop's actuator settings for one controller (its period): ``active`` False for none."""

    active: bool
    f_max: np.ndarray  # (nv), inf for none
    step: np.ndarray  # rate * delta, inf for none
    lag_a: np.ndarray  # exp(-delta / tau), 0 where tau = 0
    lag_mean: np.ndarray  # (tau / delta)(1 - a), 0 where tau = 0
    delay: int  # whole periods


class ActuatorState(NamedTuple):
    """The last k_d + 1 commands (a ring), the lag's state y(t_k), the input applied last and now."""

    ring: np.ndarray
    y: np.ndarray
    applied: np.ndarray

    @classmethod
    def new(cls, actuators: Actuators, nv: int) -> ActuatorState:
        return cls(np.zeros((actuators.delay + 1, nv)), np.zeros(nv), np.zeros(nv))


def no_actuators(nv: int) -> Actuators:
    """The settings of a loop whose plant receives the law's F exactly (the pipeline skipped)."""
    inf = np.full(nv, math.inf)
    return Actuators(False, inf, inf.copy(), np.zeros(nv), np.zeros(nv), 0)


@dataclass(frozen=True)
class ActuatorModel:
    """A resolved ``actuators:`` section, per DOF (nv): saturation, rate limit, lag; the delay in s."""

    f_max: np.ndarray
    rate: np.ndarray
    tau: np.ndarray
    delay: float  # s, a whole number of every controller's periods

    def settings(self, period: float) -> Actuators:
        """The loop's settings at sampling period ``period``."""
        lagged = self.tau > 0.0
        tau = np.where(lagged, self.tau, 1.0)
        a = np.where(lagged, np.exp(-period / tau), 0.0)
        mean = np.where(lagged, tau / period * -np.expm1(-period / tau), 0.0)
        return Actuators(True, self.f_max.astype(float), self.rate * period, a, mean, round(self.delay / period))


@jit
def actuate(a: Actuators, s: ActuatorState, k: int, F: np.ndarray) -> np.ndarray:
    """The input the plant receives over [t_k, t_k+1] (``s.applied``, which this updates with the lag and
    the delay ring) when the law asks for F at sample k."""
    slots = a.delay + 1
    copy_into(s.ring[k % slots], F)
    u = s.ring[(k - a.delay) % slots]
    for i in range(F.shape[0]):
        ui = u[i] if k >= a.delay else 0.0
        x = ui
        if a.lag_mean[i] > 0.0:
            yi = s.y[i]
            x = ui + (yi - ui) * a.lag_mean[i]
            s.y[i] = ui + (yi - ui) * a.lag_a[i]
        previous = s.applied[i]
        x = min(max(x, previous - a.step[i]), previous + a.step[i])
        s.applied[i] = min(max(x, -a.f_max[i]), a.f_max[i])
    return s.applied


def peak_at_rest(
    kind: int, disturbance: tuple[np.ndarray, np.ndarray], q0: np.ndarray, nv: int, duration: float, step: float
) -> np.ndarray:
    """max_t |f_D,i(t, q0)| over t = 0, step, ..., duration, per DOF: the input that holds the robot at rest
    at q0 against the disturbance (H q'' + C + f_D = F with q'' = dq = 0, no gravity in orbit), which a
    saturation f_max,i must leave room for."""
    terms, noise = disturbance
    if terms.shape[0] == 0:
        return np.zeros(nv)
    times = np.arange(math.floor(duration / step + 1e-9) + 1) * step
    return _peak_at_rest(kind, terms, noise, np.asarray(q0, float), nv, times)


@jit
def _peak_at_rest(kind: int, terms: np.ndarray, noise: np.ndarray, q: np.ndarray, nv: int, times: np.ndarray):
    peak = np.zeros(nv)
    for t in times:
        f = evaluate(kind, terms, noise, t, q, nv)
        for i in range(nv):
            peak[i] = max(peak[i], abs(f[i]))
    return peak
