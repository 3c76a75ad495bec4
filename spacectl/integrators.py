"""Integration of the plant H q'' + C + f_D = F between control samples, F held (zero-order hold).

``rk4_step`` is the fixed-step classical Runge-Kutta used by the simulator, with the disturbance evaluated
at every stage; ``reference_solution`` integrates the same equations with scipy's adaptive DOP853, the
yardstick for convergence checks.
"""

from __future__ import annotations

import numpy as np

from . import disturbances
from .dynamics import base_wrench, forward_dynamics_ws, workspace
from .kinematics import configuration_rate, normalize_configuration
from .spatial import jit

__all__ = ["reference_solution", "rk4_step", "state_rate"]


@jit
def state_rate(kind, arms, body, terms, noise, t, q, v, F, ws):
    """(q', v', [P, L]') with v' = H^-1 (F - f_D(t, q) - C) and the momentum rate of the base wrench;
    ws is the plant's :func:`~spacectl.dynamics.workspace`."""
    F_net = F - disturbances.evaluate(kind, terms, noise, t, q, v.shape[0])
    return (
        configuration_rate(kind, q, v),
        forward_dynamics_ws(kind, arms, body, q, v, F_net, ws),
        base_wrench(kind, q, F_net),
    )


@jit
def rk4_step(kind, arms, body, terms, noise, t, dt, q, v, F, ws):
    """One classical RK4 step of length dt from (q, v) at time t with the input F held.

    Returns (q, v) at t + dt and the momentum impulse of the external base wrench over the step, taken with
    the same stage weights, so that the momentum balance can be checked to the integrator's accuracy.
    """
    k1q, k1v, k1p = state_rate(kind, arms, body, terms, noise, t, q, v, F, ws)
    h = 0.5 * dt
    k2q, k2v, k2p = state_rate(kind, arms, body, terms, noise, t + h, q + h * k1q, v + h * k1v, F, ws)
    k3q, k3v, k3p = state_rate(kind, arms, body, terms, noise, t + h, q + h * k2q, v + h * k2v, F, ws)
    k4q, k4v, k4p = state_rate(kind, arms, body, terms, noise, t + dt, q + dt * k3q, v + dt * k3v, F, ws)
    s = dt / 6.0
    qn = q + s * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
    vn = v + s * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    normalize_configuration(kind, qn)
    return qn, vn, s * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)


def reference_solution(
    robot,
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

    kind, arms, body = robot._args
    if terms is None:
        terms, noise = disturbances.no_disturbance()
    nq = q0.shape[0]
    ws = workspace(kind, body)

    def rhs(t, x):
        Ft = np.asarray(F(t) if callable(F) else F, dtype=float)
        qd, vd, _ = state_rate(kind, arms, body, terms, noise, t, x[:nq].copy(), x[nq:].copy(), Ft, ws)
        return np.concatenate([qd, vd])

    sol = solve_ivp(rhs, t_span, np.concatenate([q0, v0]), method="DOP853", rtol=rtol, atol=rtol * 1e-3)
    x = sol.y[:, -1]
    q = x[:nq].copy()
    normalize_configuration(kind, q)
    return q, x[nq:].copy()
