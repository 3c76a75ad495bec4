"""Integration of the plant H q'' + C + f_D = F between control samples, F held (zero-order hold).

``rk4_step`` is the fixed-step classical Runge-Kutta used by the simulator, with the disturbance evaluated
at every stage; ``reference_solution`` integrates the same equations with scipy's adaptive DOP853, the
yardstick for convergence checks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.dynamics import accelerations_into, base_wrench_into, forward_dynamics
from ..model.kinematics import configuration_rate_into, normalize_configuration
from ..model.planar_dynamics import planar_terms_into
from ..model.spatial import inlined, jit
from ..model.tree import Data, ModelRef, make_data
from . import disturbances

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = [
    "planar_rk4_step_into",
    "reference_solution",
    "rk4_step",
    "rk4_step_into",
    "state_rate",
]


@jit
def state_rate(
    model: ModelRef, data: Data, terms: np.ndarray, noise: np.ndarray, t: float, q: np.ndarray, v: np.ndarray,
    F: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(q', v', [P, L]') with v' = H^-1 (F - f_D(t, q) - C) and the momentum rate of the base wrench."""
    nv = v.shape[0]
    dq, dv, dp, values = np.empty((1, q.shape[0])), np.empty((1, nv)), np.empty((1, 6)), np.empty(terms.shape[0])
    disturbances.signals_into(terms, noise, t, values)
    _stage_input(model.kind, terms, values, q, v, F, data.F_net, data.w_B, data.R_B, data.r_B, dq, 0)
    _stage_output(model.kind, q, forward_dynamics(model, data, q, v, data.F_net), data.F_net, dv, dp, 0)
    return dq[0], dv[0], dp[0]


@inlined
def _stage_input(kind: int, terms, values, q, v, F, F_net, w_B, R_B, r_B, kq, s: int) -> None:
    """What stage s computes before the plant's forward dynamics: F_net = F - f_D(t, q) (Eq. 42) and the
    configuration rate q' into row s of kq (w_B, R_B, r_B scratch)."""
    disturbances.apply_into(kind, terms, values, q, F_net, w_B, R_B, r_B)
    for i in range(F_net.shape[0]):
        F_net[i] = F[i] - F_net[i]
    configuration_rate_into(kind, q, v, kq, s)


@inlined
def _stage_output(kind: int, q, ddq, F_net, kv: np.ndarray, kp: np.ndarray, s: int) -> None:
    """What stage s computes after the forward dynamics: v' = ddq into row s of kv, the base wrench's momentum
    rate into row s of kp."""
    for i in range(ddq.shape[0]):
        kv[s, i] = ddq[i]
    base_wrench_into(kind, q, F_net, kp, s)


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
    added to ``impulse``; the stages in data's scratch, ``values`` (one per disturbance term) too. A planar
    robot whose frames keep the plane (``model.plane_aligned``): :func:`planar_rk4_step_into`."""
    if model.plane_aligned:
        planar_rk4_step_into(model, data, terms, noise, values, t, dt, q, v, F, impulse)
        return
    kind, kq, kv, kp, qs, vs, F_net = model.kind, data.k_q, data.k_v, data.k_p, data.q_s, data.v_s, data.F_net
    w_B, R_B, r_B = data.w_B, data.R_B, data.r_B
    disturbances.signals_into(terms, noise, t, values)
    for s in range(4):  # stages 2 and 3 at t + dt/2 from k1 and k2, stage 4 at t + dt from k3
        qx, vx = q, v
        if s > 0:
            c = _stage_state(kq, kv, qs, vs, s, dt, q, v)
            qx, vx = qs, vs
            if s != 2:  # stage 3 is at stage 2's time: the same signals
                disturbances.signals_into(terms, noise, t + c, values)
        _stage_input(kind, terms, values, qx, vx, F, F_net, w_B, R_B, r_B, kq, s)
        _stage_output(kind, qx, forward_dynamics(model, data, qx, vx, F_net), F_net, kv, kp, s)
    _combine(kind, kq, kv, kp, dt, q, v, impulse)


@jit
def planar_rk4_step_into(
    model: ModelRef, data: Data, terms: np.ndarray, noise: np.ndarray, values: np.ndarray, t: float, dt: float,
    q: np.ndarray, v: np.ndarray, F: np.ndarray, impulse: np.ndarray,
) -> None:  # fmt: skip
    """:func:`rk4_step_into` of a planar robot whose frames keep the plane: its forward dynamics in planar
    algebra (:func:`~spacectl.model.planar_dynamics.planar_terms_into`), the same numbers as the 6-vector
    kernels' step in two thirds of its time. Each array of model and data is read once for the four stages,
    and rows are passed by index, not as views: in compiled code each array read from a structure, passed
    to a function or sliced takes and drops a reference count (tens of ns)."""
    m, d = model, data
    kind, parent, R_fix, p_fix, joint_type, axis, mass, com, inertia = (
        m.kind, m.parent, m.R_fix, m.p_fix, m.joint_type, m.axis, m.mass, m.com, m.inertia,
    )  # fmt: skip
    R, o, r, z, Ih, IO, S, Icm, Ich, IcO, V, A, f, H, C = (
        d.R, d.o, d.r, d.axis_w, d.I_h, d.I_O, d.S, d.Ic_m, d.Ic_h, d.Ic_O, d.V, d.A, d.f, d.H, d.C,
    )  # fmt: skip
    kq, kv, kp, qs, vs, F_net, w_B, R_B, r_B = d.k_q, d.k_v, d.k_p, d.q_s, d.v_s, d.F_net, d.w_B, d.R_B, d.r_B
    L, ddq, status = d.L, d.ddq, d.status
    disturbances.signals_into(terms, noise, t, values)
    for s in range(4):  # as rk4_step_into's
        qx, vx = q, v
        if s > 0:
            c = _stage_state(kq, kv, qs, vs, s, dt, q, v)
            qx, vx = qs, vs
            if s != 2:
                disturbances.signals_into(terms, noise, t + c, values)
        _stage_input(kind, terms, values, qx, vx, F, F_net, w_B, R_B, r_B, kq, s)
        planar_terms_into(
            parent, R_fix, p_fix, joint_type, axis, mass, com, inertia, R, o, r, z, Ih, IO, S, Icm, Ich, IcO, V, A, f,
            H, C, qx, vx, True,
        )  # fmt: skip
        _stage_output(kind, qx, accelerations_into(H, C, F_net, L, ddq, status), F_net, kv, kp, s)
    _combine(kind, kq, kv, kp, dt, q, v, impulse)


@inlined
def _stage_state(kq, kv, qs, vs, s: int, dt: float, q, v) -> float:
    """Stage s's state (s = 1, 2, 3) into qs, vs from stage s - 1's rates; returns its time offset c (dt/2 for
    stages 2 and 3, dt for stage 4)."""
    c = 0.5 * dt if s < 3 else dt
    for i in range(q.shape[0]):
        qs[i] = q[i] + c * kq[s - 1, i]
    for i in range(v.shape[0]):
        vs[i] = v[i] + c * kv[s - 1, i]
    return c


@inlined
def _combine(kind: int, kq, kv, kp, dt: float, q, v, impulse) -> None:
    """The RK4 combination of the four stage rates: (q, v) advanced by dt (the quaternion normalised), the
    step's momentum impulse added to ``impulse``."""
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
