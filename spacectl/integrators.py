"""Integration of the plant H q'' + C + f_D = F between control samples, F held (zero-order hold).

``rk4_step`` is the fixed-step classical Runge-Kutta used by the simulator, with the disturbance evaluated
at every stage; ``reference_solution`` integrates the same equations with scipy's adaptive DOP853, the
yardstick for convergence checks.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from . import disturbances
from .dynamics import forward_dynamics
from .kinematics import configuration_rate, normalize_configuration
from .spatial import jit

__all__ = ["reference_solution", "rk4_step", "state_rate"]


@jit
def state_rate(kind, arms, body, terms, noise, t, q, v, F):
    """(q', v') with v' = H^-1 (F - f_D(t, q) - C)."""
    fD = disturbances.evaluate(kind, terms, noise, t, q, v.shape[0])
    return configuration_rate(kind, q, v), forward_dynamics(kind, arms, body, q, v, F - fD)


@jit
def rk4_step(kind, arms, body, terms, noise, t, dt, q, v, F):
    """One classical RK4 step of length dt from (q, v) at time t with the input F held."""
    k1q, k1v = state_rate(kind, arms, body, terms, noise, t, q, v, F)
    h = 0.5 * dt
    k2q, k2v = state_rate(kind, arms, body, terms, noise, t + h, q + h * k1q, v + h * k1v, F)
    k3q, k3v = state_rate(kind, arms, body, terms, noise, t + h, q + h * k2q, v + h * k2v, F)
    k4q, k4v = state_rate(kind, arms, body, terms, noise, t + dt, q + dt * k3q, v + dt * k3v, F)
    s = dt / 6.0
    qn = q + s * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
    vn = v + s * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    normalize_configuration(kind, qn)
    return qn, vn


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
    kind, arms, body = robot._args
    if terms is None:
        terms, noise = disturbances.no_disturbance()
    nq = q0.shape[0]

    def rhs(t, x):
        Ft = np.asarray(F(t) if callable(F) else F, dtype=float)
        qd, vd = state_rate(kind, arms, body, terms, noise, t, x[:nq].copy(), x[nq:].copy(), Ft)
        return np.concatenate([qd, vd])

    sol = solve_ivp(rhs, t_span, np.concatenate([q0, v0]), method="DOP853", rtol=rtol, atol=rtol * 1e-3)
    x = sol.y[:, -1]
    q = x[:nq].copy()
    normalize_configuration(kind, q)
    return q, x[nq:].copy()
