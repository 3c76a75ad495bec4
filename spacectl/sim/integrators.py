"""Integration of the plant H q'' + C + f_D = F between control samples, F held (zero-order hold).

``rk4_step`` is the fixed-step classical Runge-Kutta used by the simulator, with the disturbance evaluated
at every stage; ``reference_solution`` integrates the same equations with scipy's adaptive DOP853, the
yardstick for convergence checks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.dynamics import base_wrench_into, forward_dynamics
from ..model.kinematics import configuration_rate_into, normalize_configuration
from ..model.spatial import jit
from ..model.tree import Data, ModelRef, make_data
from . import disturbances

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = [
    "reference_solution",
    "rk4_combine_into",
    "rk4_stage_state_into",
    "rk4_step",
    "rk4_step_into",
    "stage_input_into",
    "stage_output_into",
    "state_rate",
]


@jit
def state_rate(
    model: ModelRef, data: Data, terms: np.ndarray, noise: np.ndarray, t: float, q: np.ndarray, v: np.ndarray,
    F: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(q', v', [P, L]') with v' = H^-1 (F - f_D(t, q) - C) and the momentum rate of the base wrench."""
    nv = v.shape[0]
    dq, dv, dp, values = np.empty(q.shape[0]), np.empty(nv), np.empty(6), np.empty(terms.shape[0])
    disturbances.signals_into(terms, noise, t, values)
    state_rate_into(model, data, terms, values, q, v, F, dq, dv, dp)
    return dq, dv, dp


@jit
def state_rate_into(
    model: ModelRef, data: Data, terms: np.ndarray, values: np.ndarray, q: np.ndarray, v: np.ndarray, F: np.ndarray,
    dq: np.ndarray, dv: np.ndarray, dp: np.ndarray,
) -> None:  # fmt: skip
    """:func:`state_rate` writing into dq, dv and dp, the disturbance's signals at the stage's time given
    (``values``, :func:`spacectl.sim.disturbances.signals_into`); data.F_net receives F - f_D(t, q)."""
    stage_input_into(model, data, terms, values, q, v, F, dq)
    stage_output_into(model.kind, q, forward_dynamics(model, data, q, v, data.F_net), data.F_net, dv, dp)


@jit
def stage_input_into(
    model: ModelRef, data: Data, terms: np.ndarray, values: np.ndarray, q: np.ndarray, v: np.ndarray, F: np.ndarray,
    dq: np.ndarray,
) -> None:  # fmt: skip
    """What a stage computes before the plant's forward dynamics: data.F_net = F - f_D(t, q) (Eq. 42) and the
    configuration rate q' into dq."""
    kind, F_net = model.kind, data.F_net
    disturbances.apply_into(kind, terms, values, q, F_net, data.w_B, data.R_B, data.r_B)
    for i in range(F_net.shape[0]):
        F_net[i] = F[i] - F_net[i]
    configuration_rate_into(kind, q, v, dq)


@jit
def stage_output_into(kind: int, q: np.ndarray, ddq: np.ndarray, F_net: np.ndarray, dv: np.ndarray, dp: np.ndarray):
    """What a stage computes after the forward dynamics: v' = ddq into dv, the base wrench's momentum rate into dp."""
    for i in range(dv.shape[0]):
        dv[i] = ddq[i]
    base_wrench_into(kind, q, F_net, dp)


@jit
def rk4_step(
    model: ModelRef, data: Data, terms: np.ndarray, noise: np.ndarray, t: float, dt: float, q: np.ndarray,
    v: np.ndarray, F: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """One classical RK4 step of length dt from (q, v) at time t with the input F held.

    Returns (q, v) at t + dt and the momentum impulse of the external base wrench over the step, taken with
    the same stage weights, so that the momentum balance can be checked to the integrator's accuracy.
    """
    qn, vn, impulse = q.copy(), v.copy(), np.zeros(6)
    rk4_step_into(model, data, terms, noise, np.empty(terms.shape[0]), t, dt, qn, vn, F, impulse)
    return qn, vn, impulse


@jit
def rk4_step_into(
    model: ModelRef, data: Data, terms: np.ndarray, noise: np.ndarray, values: np.ndarray, t: float, dt: float,
    q: np.ndarray, v: np.ndarray, F: np.ndarray, impulse: np.ndarray,
) -> None:  # fmt: skip
    """:func:`rk4_step` in place, allocating nothing: (q, v) advanced to t + dt, the step's momentum impulse
    added to ``impulse``; the stages in data's scratch, ``values`` (one per disturbance term) too."""
    kq, kv, kp = data.k_q, data.k_v, data.k_p  # the stage rates k1 .. k4
    disturbances.signals_into(terms, noise, t, values)
    state_rate_into(model, data, terms, values, q, v, F, kq[0], kv[0], kp[0])
    for s in range(1, 4):  # stages 2 and 3 at t + dt/2 from k1 and k2, stage 4 at t + dt from k3
        c = rk4_stage_state_into(data, s, dt, q, v)
        if s != 2:  # stage 3 is at stage 2's time: the same signals
            disturbances.signals_into(terms, noise, t + c, values)
        state_rate_into(model, data, terms, values, data.q_s, data.v_s, F, kq[s], kv[s], kp[s])
    rk4_combine_into(model.kind, data, dt, q, v, impulse)


@jit
def rk4_stage_state_into(data: Data, s: int, dt: float, q: np.ndarray, v: np.ndarray) -> float:
    """Stage s's state (s = 1, 2, 3) into data.q_s, data.v_s from stage s - 1's rates; returns its time offset c
    (dt/2 for stages 2 and 3, dt for stage 4)."""
    kq, kv, qs, vs = data.k_q, data.k_v, data.q_s, data.v_s
    c = 0.5 * dt if s < 3 else dt
    for i in range(q.shape[0]):
        qs[i] = q[i] + c * kq[s - 1, i]
    for i in range(v.shape[0]):
        vs[i] = v[i] + c * kv[s - 1, i]
    return c


@jit
def rk4_combine_into(kind: int, data: Data, dt: float, q: np.ndarray, v: np.ndarray, impulse: np.ndarray) -> None:
    """The RK4 combination of the four stage rates in data: (q, v) advanced by dt (the quaternion normalised),
    the step's momentum impulse added to ``impulse``."""
    kq, kv, kp = data.k_q, data.k_v, data.k_p
    w = dt / 6.0
    for i in range(q.shape[0]):
        q[i] = q[i] + w * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
    for i in range(v.shape[0]):
        v[i] = v[i] + w * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])
    for i in range(6):
        impulse[i] += w * (kp[0, i] + 2.0 * kp[1, i] + 2.0 * kp[2, i] + kp[3, i])
    normalize_configuration(kind, q)


def reference_solution(
    robot: Robot,
    q0: np.ndarray,
    v0: np.ndarray,
    F,
    t_span: tuple[float, float],
    *,
    terms=None,
    noise=None,
    rtol=1e-12,
):
    """(q, v) at t_span[1] by adaptive DOP853 from (q0, v0), F constant or a function F(t)."""
    from scipy.integrate import solve_ivp  # only here: keeps scipy out of the run path

    model = robot.kernel_model
    if terms is None:
        terms, noise = disturbances.no_disturbance()
    nq = q0.shape[0]
    data = make_data(robot.model, model)

    def rhs(t, x):
        Ft = np.asarray(F(t) if callable(F) else F, dtype=float)
        qd, vd, _ = state_rate(model, data, terms, noise, t, x[:nq].copy(), x[nq:].copy(), Ft)
        return np.concatenate([qd, vd])

    sol = solve_ivp(rhs, t_span, np.concatenate([q0, v0]), method="DOP853", rtol=rtol, atol=rtol * 1e-3)
    x = sol.y[:, -1]
    q = x[:nq].copy()
    normalize_configuration(robot.model.kind, q)
    return q, x[nq:].copy()
