"""The sampled-data closed loop: a controller sampling at its period delta, a zero-order hold, an RK4 plant.

At each sampling instant t_k = k delta the controller reads the measured (q, dq), the reference and its
memory and returns F_k; the plant (the true model, not the controllers' nominal one) is integrated over
[t_k, t_k + delta] by ``substeps`` RK4 steps with F_k held and the disturbance f_D(t, q) evaluated at every
stage. The run stops, with status ``diverged`` and the time, as soon as the state is not finite or the
tracking error leaves the scenario's bound. The whole loop is one compiled function for the built-in
controllers; a third-party law runs the same loop source, compiled with its law or as plain Python.
"""

from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass

import numpy as np
from numba import njit
from numba.extending import is_jitted

from .controllers.base import Controller
from .controllers.laws import builtin_law
from .dynamics import momentum, workspace
from .integrators import rk4_step
from .kinematics import configuration_error
from .robot import Robot
from .spatial import jit
from .trajectory import QuinticReference, quintic_sample

__all__ = ["DIVERGED", "OK", "RunResult", "closed_loop"]

OK = "ok"
DIVERGED = "diverged"


@jit
def _all_finite(x: np.ndarray) -> bool:
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@jit
def _run(
    law_id, params, memory, period, substeps, n_samples, nominal_kind, nominal_arms, nominal_body,
    arms, body, terms, noise, q_start, q_goal, duration, latency, q0, v0, max_error,
):  # fmt: skip
    """The loop. Returns (samples recorded, diverged_at or -1, t, q, dq, q_d, dq_d, F, e, momentum residual).

    The controller receives the reference ``latency`` seconds late, q_d(t - latency) (the reference at 0
    before t = latency); e and the recorded q_d, dq_d stay against q_d(t) (Eq. 43).
    """
    kind = nominal_kind
    nq, nv = q0.shape[0], v0.shape[0]
    T = np.empty(n_samples)
    Q = np.empty((n_samples, nq))
    V = np.empty((n_samples, nv))
    QD = np.empty((n_samples, nq))
    DQD = np.empty((n_samples, nv))
    FF = np.empty((n_samples, nv))
    E = np.empty((n_samples, nv))
    q, v = q0.copy(), v0.copy()
    impulse = np.zeros(6)
    M0 = momentum(kind, arms, body, q, v)
    h = period / substeps
    ws = workspace(kind, body)
    diverged_at = -1.0
    count = 0
    for k in range(n_samples):
        t = k * period
        q_d, dq_d, ddq_d = quintic_sample(kind, q_start, q_goal, duration, t)
        e = configuration_error(kind, q_d, q)
        if not (_all_finite(q) and _all_finite(v)) or np.max(np.abs(e)) > max_error:
            diverged_at = t
            break
        r_d, dr_d, ddr_d = q_d, dq_d, ddq_d  # what the controller receives
        if latency > 0.0:
            r_d, dr_d, ddr_d = quintic_sample(kind, q_start, q_goal, duration, t - latency)
        F = builtin_law(law_id, params, memory, t, q, v, r_d, dr_d, ddr_d, kind, nominal_arms, nominal_body)
        T[k], Q[k], V[k], QD[k], DQD[k], FF[k], E[k] = t, q, v, q_d, dq_d, F, e
        count = k + 1
        if not _all_finite(F):
            diverged_at = t
            break
        if k == n_samples - 1:
            break
        for j in range(substeps):
            q, v, dp = rk4_step(kind, arms, body, terms, noise, t + j * h, h, q, v, F, ws)
            impulse += dp
    residual = momentum(kind, arms, body, q, v) - M0 - impulse
    return count, diverged_at, T, Q, V, QD, DQD, FF, E, residual


def _loop_for(law) -> object:
    """The loop source bound to a third-party law: compiled with it when it is a numba function."""
    source = _run.py_func
    rebound = types.FunctionType(source.__code__, {**source.__globals__, "builtin_law": law}, "_run_custom")
    return njit(rebound) if is_jitted(law) else rebound


@dataclass(frozen=True)
class RunResult:
    """One closed-loop run: sampled time series (one row per sampling instant), status and bookkeeping."""

    scenario: str
    controller: str
    dof_names: tuple[str, ...]
    period: float
    substeps: int
    status: str
    diverged_at: float | None
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    F: np.ndarray
    e: np.ndarray
    momentum_residual: np.ndarray
    wall_time: float  # the simulation itself
    compile_time: float = 0.0  # compiling or loading the loop from numba's cache, before it

    @property
    def de(self) -> np.ndarray:
        return self.dq_d - self.dq


def closed_loop(
    *,
    scenario: str,
    controller: Controller,
    nominal: Robot,
    plant: Robot,
    reference: QuinticReference,
    disturbance: tuple[np.ndarray, np.ndarray],
    q0: np.ndarray,
    dq0: np.ndarray,
    duration: float,
    substeps: int,
    max_error: float,
    reference_latency: float = 0.0,
) -> RunResult:
    """Simulate ``controller`` on ``plant`` for ``duration`` seconds (samples at 0, delta, ..., duration).

    ``reference_latency`` (s) delays the reference the controller receives, not the one e is measured against.
    """
    if nominal.model.kind != plant.model.kind or nominal.nv != plant.nv:
        raise ValueError("the plant and the nominal model must have the same structure")
    n_samples = math.floor(duration / controller.period + 1e-9) + 1  # t_k = k delta <= duration
    loop = _run if controller.law_id >= 0 else _loop_for(controller.law)
    terms, noise = disturbance

    def run(samples: int):
        return loop(
            controller.law_id, controller.params, controller.new_memory(), controller.period, int(substeps),
            samples, nominal.model.kind, nominal.model.arms, nominal.model.body, plant.model.arms,
            plant.model.body, terms, noise, reference.q_start, reference.q_goal, reference.duration,
            float(reference_latency), np.asarray(q0, dtype=float), np.asarray(dq0, dtype=float), float(max_error),
        )  # fmt: skip

    start = time.perf_counter()
    if is_jitted(loop):
        run(1)  # one sample: compiles, or loads from the cache, the loop for these argument types
    compiled = time.perf_counter()
    count, diverged_at, *series, residual = run(n_samples)
    wall = time.perf_counter() - compiled
    t, q, dq, q_d, dq_d, F, e = (np.ascontiguousarray(a[:count]) for a in series)
    diverged = diverged_at >= 0.0
    return RunResult(
        scenario=scenario,
        controller=controller.name,
        dof_names=nominal.dof_names,
        period=controller.period,
        substeps=int(substeps),
        status=DIVERGED if diverged else OK,
        diverged_at=float(diverged_at) if diverged else None,
        t=t,
        q=q,
        dq=dq,
        q_d=q_d,
        dq_d=dq_d,
        F=F,
        e=e,
        momentum_residual=residual,
        wall_time=wall,
        compile_time=compiled - start,
    )
