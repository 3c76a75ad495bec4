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

from ..model.kinematics import base_pose, n_base_v
from ..model.spatial import inlined, jit
from ..model.tree import PLANAR

__all__ = ["CONSTANT", "NOISE", "SINE", "STEP", "TERM_COLS", "apply_into", "evaluate", "no_disturbance", "signals_into"]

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


@inlined
def _signal(terms: np.ndarray, i: int, noise: np.ndarray, t: float) -> float:
    """The signal of term row i at time t (the table indexed in place: a row view per term costs more than
    its sine)."""
    kind, amp = int(terms[i, KIND]), terms[i, AMP]
    if kind == SINE:
        return amp * math.sin(terms[i, OMEGA] * t + terms[i, PHASE])
    if kind == CONSTANT:
        return amp
    if kind == STEP:
        return amp if t >= terms[i, T0] else 0.0
    k = min(int(t / terms[i, NOISE_DT]), int(terms[i, NOISE_LEN]) - 1)
    return amp * noise[int(terms[i, NOISE_START]) + max(k, 0)]


@jit
def evaluate(kind: int, terms: np.ndarray, noise: np.ndarray, t: float, q: np.ndarray, nv: int) -> np.ndarray:
    """f_D(t, q) as a generalised force of length nv."""
    f, values = np.empty(nv), np.empty(terms.shape[0])
    signals_into(terms, noise, t, values)
    apply_into(kind, terms, values, q, f, np.empty(6), np.empty((3, 3)), np.empty(3))
    return f


@inlined
def signals_into(terms: np.ndarray, noise: np.ndarray, t: float, values: np.ndarray) -> None:
    """Each term's signal at time t into values (a signal shared by several rows evaluated once): the
    part of f_D that depends on t alone, so that RK4's two mid-step stages evaluate it once."""
    for i in range(terms.shape[0]):
        same = int(terms[i, SAME_AS]) - 1
        values[i] = values[same] if 0 <= same < i else _signal(terms, i, noise, t)


@inlined
def apply_into(
    kind: int, terms: np.ndarray, values: np.ndarray, q: np.ndarray, f: np.ndarray, wb: np.ndarray,
    R0: np.ndarray, r0: np.ndarray,
) -> None:  # fmt: skip
    """f_D(t, q) into f from the signals of :func:`signals_into`, base-frame terms rotated by R_0(q);
    wb (6), R0 (3 x 3) and r0 (3) are scratch."""
    for i in range(f.shape[0]):
        f[i] = 0.0
    if terms.shape[0] == 0:
        return
    nb = n_base_v(kind)
    for i in range(6):  # base-frame wrench [force, moment] on the base, rotated below
        wb[i] = 0.0
    any_base = False
    for i in range(terms.shape[0]):
        dof = int(terms[i, DOF])
        value = values[i]
        if int(terms[i, FRAME]) == BASE and dof < nb:
            if kind == PLANAR:
                wb[dof if dof < 2 else 5] += value
            else:
                wb[dof] += value
            any_base = True
        else:
            f[dof] += value
    if any_base:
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
