"""Composite-rigid-body dynamics of a base with N serial arms: H q'' + C = F (paper Section 2.3, Eq. 4).

The kernels take the packed arrays of :mod:`spacectl.model` (kind, arms, body) and work in the inertial
frame on the full velocity [v_0, omega_0, dtheta]; for a planar robot the rows and columns of v_x, v_y and
omega_z are then taken (all its joint axes are normal to the plane, so the planar motion is exact).
Each public kernel allocates its scratch arrays; the ``*_ws`` forms reuse a :func:`workspace` (in the
manner of Pinocchio's Data), which is what the simulator's inner loop calls.
"""

from __future__ import annotations

import numpy as np

from .kinematics import base_twist, body_coms_into, frames_into, full_index, n_base_v, velocities, velocities_into
from .model import INERTIA, MASS
from .spatial import add, cross, dot, jit, matvec, row_times_flat, scale, sub

__all__ = [
    "base_wrench_into",
    "bias_forces",
    "forward_dynamics",
    "forward_dynamics_ws",
    "kinetic_energy",
    "mass_matrix",
    "mass_matrix_and_bias",
    "momentum",
    "workspace",
]


Workspace = tuple  # of numpy arrays, see workspace()
FOR_H, FOR_C, FOR_SOLVE = 1, 2, 4
FOR_ALL = FOR_H | FOR_C | FOR_SOLVE


@jit
def workspace(kind: int, body: np.ndarray, parts: int = FOR_ALL) -> Workspace:
    """Scratch arrays for one robot: (R, o, r, I_w, w, vc, dw, dv, f_R, n_R, J_T, H_full, C_full, idx, H, C, L, x).

    ``parts`` (FOR_H | FOR_C | FOR_SOLVE) says which algorithms will use it; the arrays the others need are
    left empty, so that a one-off call allocates no more than it uses.
    """
    nb = body.shape[0]
    nfull = 5 + nb
    idx = full_index(kind, nb - 1)
    n = idx.shape[0]
    h, c, x = parts & FOR_H != 0, parts & FOR_C != 0, parts & FOR_SOLVE != 0
    e1, e2, e3 = np.empty(0), np.empty((0, 0)), np.empty((0, 3))  # one empty array shared by each unused slot
    return (
        np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3, 3)),
        np.empty((nb, 3)) if c else e3, np.empty((nb, 3)) if c else e3, np.empty((nb, 3)) if c else e3,
        np.empty((nb, 3)) if c else e3, np.empty((nb, 3)) if c else e3, np.empty((nb, 3)) if c else e3,
        np.empty((nb, 3)) if h else e3, np.empty((nfull, nfull)) if h else e2, np.empty(nfull) if c else e1, idx,
        np.empty((n, n)) if h else e2, np.empty(n) if c else e1, np.empty((n, n)) if x else e2,
        np.empty(n) if x else e1,
    )  # fmt: skip


@jit
def world_inertias_into(body: np.ndarray, R: np.ndarray, Iw: np.ndarray) -> None:
    """I_b in the inertial frame for every body: R_b I_b R_b^T."""
    for b in range(body.shape[0]):
        for i in range(3):
            t0, t1, t2 = row_times_flat(R[b], i, body[b], INERTIA)  # row i of R_b I_b
            for j in range(3):
                Iw[b, i, j] = t0 * R[b, j, 0] + t1 * R[b, j, 1] + t2 * R[b, j, 2]


@jit
def body_state_ws(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, ws) -> None:
    """Fill ws with the frames R, origins o, CoMs r and inertial-frame inertias I_w of every body at q."""
    R, o, r, Iw = ws[0], ws[1], ws[2], ws[3]
    frames_into(kind, arms, body, q, R, o)
    body_coms_into(body, R, o, r)
    world_inertias_into(body, R, Iw)


@jit
def mass_matrix(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The inertia matrix H(q) of Eqs. 6-9, built from each body's Jacobians J_Ti and J_Ri."""
    ws = workspace(kind, body, FOR_H)
    body_state_ws(kind, arms, body, q, ws)
    return mass_matrix_ws(kind, arms, body, ws)


@jit
def mass_matrix_ws(kind: int, arms: np.ndarray, body: np.ndarray, ws: Workspace) -> np.ndarray:
    """H from a filled workspace (returned array is ws's H)."""
    R, o, r, Iw, JT, H, idx, Hsel = ws[0], ws[1], ws[2], ws[3], ws[10], ws[11], ws[13], ws[14]
    nb = body.shape[0]
    nfull = 5 + nb
    H[:, :] = 0.0
    for a in range(3):  # H_omega, Eq. 8c, starts from I_0
        for c in range(3):
            H[3 + a, 3 + c] = Iw[0, a, c]
    r0 = (o[0, 0], o[0, 1], o[0, 2])
    M = body[0, MASS]
    mr0S = (0.0, 0.0, 0.0)  # M r_0S = sum_i m_i r_0i (Eqs. 8b, 9a)
    # JT holds the columns z_j x (r_i - P_j) of J_Ti (Eq. 9c)
    for k in range(arms.shape[0]):
        first, count = arms[k, 0], arms[k, 1]
        for i in range(first, first + count):
            m = body[i, MASS]
            Ii = Iw[i]
            r0i = sub(r[i], r0)  # Eq. 9b
            M += m
            mr0S = add(mr0S, scale(m, r0i))
            rr = dot(r0i, r0i)
            for a in range(3):  # I_i + m r~0i^T r~0i, Eq. 8c
                for c in range(3):
                    H[3 + a, 3 + c] += Ii[a, c] - m * r0i[a] * r0i[c]
                H[3 + a, 3 + a] += m * rr
            for j in range(first, i + 1):
                z = (R[j, 0, 2], R[j, 1, 2], R[j, 2, 2])
                JT[j, 0], JT[j, 1], JT[j, 2] = cross(z, sub(r[i], o[j]))
            for j in range(first, i + 1):
                zj = (R[j, 0, 2], R[j, 1, 2], R[j, 2, 2])
                tj = (JT[j, 0], JT[j, 1], JT[j, 2])
                col = 5 + j
                Iz = matvec(Ii, zj)
                rt = cross(r0i, tj)
                for a in range(3):
                    H[a, col] += m * tj[a]  # J_Tw, Eq. 8d
                    H[3 + a, col] += Iz[a] + m * rt[a]  # H_wphi, Eq. 8e
                for l in range(first, j + 1):  # H_M, Eq. 8f (lower triangle)
                    zl = (R[l, 0, 2], R[l, 1, 2], R[l, 2, 2])
                    H[col, 5 + l] += dot(zl, Iz) + m * (tj[0] * JT[l, 0] + tj[1] * JT[l, 1] + tj[2] * JT[l, 2])
    for a in range(3):  # H_B, Eq. 7
        H[a, a] = M
    H[0, 4], H[0, 5], H[1, 5] = mr0S[2], -mr0S[1], mr0S[0]  # -M r~0S
    H[1, 3], H[2, 3], H[2, 4] = -mr0S[2], mr0S[1], -mr0S[0]
    for a in range(nfull):  # H is symmetric: the base rows were built above the diagonal, H_M below it
        for c in range(a + 1, nfull):
            if a < 6:
                H[c, a] = H[a, c]
            else:
                H[a, c] = H[c, a]
    n = idx.shape[0]
    for a in range(n):
        for c in range(n):
            Hsel[a, c] = H[idx[a], idx[c]]
    return Hsel


@jit
def mass_matrix_and_bias(
    kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(H, C) at (q, v) from one pass of the kinematics: what a model-based controller needs each sample."""
    ws = workspace(kind, body, FOR_H | FOR_C)
    body_state_ws(kind, arms, body, q, ws)
    return mass_matrix_ws(kind, arms, body, ws), bias_forces_ws(kind, arms, body, v, ws)


@jit
def bias_forces(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, v) = f_NE(q'' = 0), the Newton-Euler recursion of Eqs. 10-22.

    The inward moment balance is taken about joint i: n_i = n_Ri + n_{i+1} + a_i x f_i + b_i x f_{i+1},
    and the base collects the moments of the arm root forces, n_0 = n_R0 + sum_k (n_1 + b_0 x f_1).
    (Eq. 19 as printed flips the sign of the b_i term and Eq. 21 omits b_0 x f_1; both checked here against
    the Christoffel form of H and against Pinocchio.)
    """
    ws = workspace(kind, body, FOR_C)
    body_state_ws(kind, arms, body, q, ws)
    return bias_forces_ws(kind, arms, body, v, ws)


@jit
def bias_forces_ws(kind: int, arms: np.ndarray, body: np.ndarray, v: np.ndarray, ws: Workspace) -> np.ndarray:
    """C from a filled workspace (returned array is ws's C)."""
    R, o, r, Iw, w, vc, dw, dv, fR, nR = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8], ws[9]
    Cfull, idx, C = ws[12], ws[13], ws[15]
    velocities_into(kind, arms, R, o, r, v, w, vc)
    nv0 = n_base_v(kind)
    dw[0, :] = 0.0
    dv[0, :] = 0.0
    _, w0 = base_twist(kind, v)
    n0 = cross(w0, matvec(Iw[0], w0))  # Eq. 15 with omega_0' = 0; f_R0 = 0 (Eq. 14)
    f0 = (0.0, 0.0, 0.0)
    for k in range(arms.shape[0]):
        first, count = arms[k, 0], arms[k, 1]
        for i in range(first, first + count):  # outward accelerations, Eqs. 12-13
            p = 0 if i == first else i - 1
            z = (R[i, 0, 2], R[i, 1, 2], R[i, 2, 2])
            dth = v[nv0 + i - 1]
            bp = sub(o[i], r[p])
            ai = sub(r[i], o[i])
            dw[i] = add(dw[p], scale(dth, cross(w[p], z)))
            acc = add(dv[p], cross(dw[p], bp))
            acc = add(acc, cross(w[p], cross(w[p], bp)))
            acc = add(acc, cross(dw[i], ai))
            dv[i] = add(acc, cross(w[i], cross(w[i], ai)))
            Ii = Iw[i]
            fR[i] = scale(body[i, MASS], dv[i])  # Eq. 16
            nR[i] = add(matvec(Ii, dw[i]), cross(w[i], matvec(Ii, w[i])))  # Eq. 17
        f_next = (0.0, 0.0, 0.0)
        n_next = (0.0, 0.0, 0.0)
        for i in range(first + count - 1, first - 1, -1):  # inward forces, Eqs. 18-19, 22
            fi = add(fR[i], f_next)
            ai = sub(r[i], o[i])
            bi = sub(o[i + 1], r[i]) if i < first + count - 1 else (0.0, 0.0, 0.0)
            ni = add(add(nR[i], n_next), add(cross(ai, fi), cross(bi, f_next)))
            Cfull[5 + i] = ni[0] * R[i, 0, 2] + ni[1] * R[i, 1, 2] + ni[2] * R[i, 2, 2]
            f_next, n_next = fi, ni
        b0 = sub(o[first], o[0])
        f0 = add(f0, f_next)  # Eq. 20
        n0 = add(n0, add(n_next, cross(b0, f_next)))  # Eq. 21
    for a in range(3):
        Cfull[a] = f0[a]
        Cfull[3 + a] = n0[a]
    for c in range(idx.shape[0]):
        C[c] = Cfull[idx[c]]
    return C


@jit
def cholesky_solve_into(A: np.ndarray, b: np.ndarray, L: np.ndarray, x: np.ndarray) -> np.ndarray:
    """x = A^-1 b for a symmetric positive-definite A (NaN if it is not), the Cholesky factor L and the
    solution x in given arrays (x is returned)."""
    n = b.shape[0]
    for j in range(n):  # A = L L^T, column by column (only the lower triangle of A is read)
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            x[:] = np.nan
            return x
        d = np.sqrt(s)
        L[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s * inv
    for i in range(n):  # L y = b, then L^T x = y
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@jit
def forward_dynamics(
    kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray, F: np.ndarray
) -> np.ndarray:
    """q'' = H^-1 (F - C), Eq. 4 solved for the acceleration (F already net of any f_D, Eq. 28)."""
    return forward_dynamics_ws(kind, arms, body, q, v, F, workspace(kind, body))


@jit
def forward_dynamics_ws(
    kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray, F: np.ndarray, ws: Workspace
) -> np.ndarray:
    """:func:`forward_dynamics` on a reused workspace; returns a new array."""
    return accelerations_ws(kind, arms, body, q, v, F, ws).copy()


@jit
def accelerations_ws(
    kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray, F: np.ndarray, ws: Workspace
) -> np.ndarray:
    """:func:`forward_dynamics_ws` returning ws's solution array itself (overwritten by the next call)."""
    body_state_ws(kind, arms, body, q, ws)
    H = mass_matrix_ws(kind, arms, body, ws)
    C = bias_forces_ws(kind, arms, body, v, ws)
    rhs = ws[15]
    for i in range(rhs.shape[0]):
        rhs[i] = F[i] - C[i]
    return cholesky_solve_into(H, rhs, ws[16], ws[17])


@jit
def momentum(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """[P, L]: linear momentum and angular momentum about the inertial origin, summed over the bodies."""
    ws = workspace(kind, body, 0)
    body_state_ws(kind, arms, body, q, ws)
    R, r, Iw = ws[0], ws[2], ws[3]
    w, vc = velocities(kind, arms, R, ws[1], r, v)
    out = np.zeros(6)
    for b in range(body.shape[0]):
        m = body[b, MASS]
        p = scale(m, vc[b])
        L = add(matvec(Iw[b], w[b]), cross(r[b], p))
        for a in range(3):
            out[a] += p[a]
            out[3 + a] += L[a]
    return out


@jit
def kinetic_energy(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, v: np.ndarray) -> float:
    """T of Eq. 1, summed over the bodies from their velocities (Eqs. 2-3)."""
    ws = workspace(kind, body, 0)
    body_state_ws(kind, arms, body, q, ws)
    R, r, Iw = ws[0], ws[2], ws[3]
    w, vc = velocities(kind, arms, R, ws[1], r, v)
    T = 0.0
    for b in range(body.shape[0]):
        T += 0.5 * (body[b, MASS] * dot(vc[b], vc[b]) + dot(w[b], matvec(Iw[b], w[b])))
    return T


@jit
def base_wrench_into(kind: int, q: np.ndarray, F: np.ndarray, out: np.ndarray) -> None:
    """The rate of [P, L] caused by the base part of a generalised force F, [f, r_0 x f + n], into out.

    Joint torques are internal to the robot and change no momentum.
    """
    if kind == 0:
        f = (F[0], F[1], 0.0)
        n = (0.0, 0.0, F[2])
        r0 = (q[0], q[1], 0.0)
    else:
        f = (F[0], F[1], F[2])
        n = (F[3], F[4], F[5])
        r0 = (q[0], q[1], q[2])
    m = add(cross(r0, f), n)
    for a in range(3):
        out[a] = f[a]
        out[3 + a] = m[a]
