"""Disturbance forces f_D(t, q) entering as H q'' + C + f_D = F (Eq. 28); Eq. 42 is a sum of sines.

A disturbance is a table of terms, one row per (DOF, signal): ``A sin(omega t + phase)``, a constant ``A``,
a step ``A`` from ``t0`` on, or seeded white noise ``A n_k`` held over ``dt`` (band-limited to 1/(2 dt), so
that it is a deterministic function of time and the integrator may evaluate it at any stage). Terms on the
base DOFs may be given in the base frame: their force and moment are then rotated by R_0 into the inertial
frame, as Eq. 42's f_DBx, f_DBy and tau_DBz are.
"""

from __future__ import annotations

import math

import numpy as np

from .kinematics import base_pose, n_base_v
from .model import PLANAR
from .spatial import jit

__all__ = ["CONSTANT", "NOISE", "SINE", "STEP", "TERM_COLS", "evaluate", "no_disturbance"]

CONSTANT, SINE, STEP, NOISE = 0, 1, 2, 3
INERTIAL, BASE = 0, 1

# columns of a term row; SAME_AS is 1 + the index of an earlier row with the same signal, 0 for none
DOF, FRAME, KIND, AMP, OMEGA, PHASE, T0, NOISE_START, NOISE_LEN, NOISE_DT, SAME_AS = range(11)
TERM_COLS = 11
_SIGNAL = [KIND, AMP, OMEGA, PHASE, T0, NOISE_START, NOISE_LEN, NOISE_DT]


def no_disturbance() -> tuple[np.ndarray, np.ndarray]:
    """The empty term table and noise buffer."""
    return np.zeros((0, TERM_COLS)), np.zeros(0)


def link_shared_signals(terms: np.ndarray) -> np.ndarray:
    """Set SAME_AS so that a signal applied to several DOFs (Eq. 42's sines) is evaluated once."""
    out = terms.copy()
    first: dict[tuple[float, ...], int] = {}
    for i, row in enumerate(out):
        key = tuple(row[_SIGNAL])
        out[i, SAME_AS] = first.get(key, -1) + 1
        first.setdefault(key, i)
    return out


@jit
def _signal(row: np.ndarray, noise: np.ndarray, t: float) -> float:
    kind = int(row[KIND])
    if kind == SINE:
        return row[AMP] * math.sin(row[OMEGA] * t + row[PHASE])
    if kind == CONSTANT:
        return row[AMP]
    if kind == STEP:
        return row[AMP] if t >= row[T0] else 0.0
    k = min(int(t / row[NOISE_DT]), int(row[NOISE_LEN]) - 1)
    return row[AMP] * noise[int(row[NOISE_START]) + max(k, 0)]


@jit
def evaluate(kind: int, terms: np.ndarray, noise: np.ndarray, t: float, q: np.ndarray, nv: int) -> np.ndarray:
    """f_D(t, q) as a generalised force of length nv."""
    f = np.empty(nv)
    evaluate_into(kind, terms, noise, t, q, f)
    return f


@jit
def evaluate_into(kind: int, terms: np.ndarray, noise: np.ndarray, t: float, q: np.ndarray, f: np.ndarray) -> None:
    """:func:`evaluate` writing f_D(t, q) into f."""
    f[:] = 0.0
    if terms.shape[0] == 0:
        return
    nb = n_base_v(kind)
    # base-frame wrench [force, moment] on the base, rotated below
    wb = np.zeros(6)
    any_base = False
    values = np.empty(terms.shape[0])
    for i in range(terms.shape[0]):
        row = terms[i]
        dof = int(row[DOF])
        same = int(row[SAME_AS]) - 1
        value = values[same] if 0 <= same < i else _signal(row, noise, t)
        values[i] = value
        if int(row[FRAME]) == BASE and dof < nb:
            if kind == PLANAR:
                wb[dof if dof < 2 else 5] += value
            else:
                wb[dof] += value
            any_base = True
        else:
            f[dof] += value
    if any_base:
        R0 = np.empty((3, 3))
        r0 = np.empty(3)
        base_pose(kind, q, R0, r0)
        for a in range(3):
            fa = R0[a, 0] * wb[0] + R0[a, 1] * wb[1] + R0[a, 2] * wb[2]
            na = R0[a, 0] * wb[3] + R0[a, 1] * wb[4] + R0[a, 2] * wb[5]
            if kind == PLANAR:
                if a < 2:
                    f[a] += fa
                else:
                    f[2] += na
            else:
                f[a] += fa
                f[3 + a] += na
