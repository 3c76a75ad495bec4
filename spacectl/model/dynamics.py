"""Composite-rigid-body dynamics of a base with N serial arms: H q'' + C = F (paper Section 2.3, Eq. 4).

Every kernel is called as ``kernel(model, data, ...)`` with a :class:`~spacectl.model.tree.Model` (as its
:class:`~spacectl.model.tree.ModelRef`, ``robot.kernel_model``) and its :class:`~spacectl.model.tree.Data` (in the
manner of Pinocchio's ``crba(model, data, q)``), writes into data and returns data's result array (H, C
or ddq: overwritten by the next call). They are one loop over the bodies with ``parent[b]``, work in the
inertial frame on the full velocity [v_0, omega_0, dtheta] and then take the robot's own coordinates (for
a planar robot the rows and columns of v_x, v_y and omega_z: all its joint axes are normal to the plane,
so the planar motion is exact).
"""

from __future__ import annotations

import numpy as np

from .kinematics import base_twist, body_coms, frames, velocities
from .spatial import add, at, cross, dot, jit, matvec_at, put, scale, sub, z_axis
from .tree import PLANAR, Data, Model

__all__ = [
    "base_wrench_into",
    "bias_forces",
    "body_state",
    "forward_dynamics",
    "kinetic_energy",
    "mass_matrix",
    "mass_matrix_and_bias",
    "momentum",
]


@jit
def body_state(model: Model, data: Data, q: np.ndarray) -> None:
    """Fill data with the frames R, origins o, CoMs r and inertial-frame inertias I_w = R I R^T at q."""
    frames(model, data, q)
    body_coms(model, data)
    R, I, Iw = data.R, model.inertia, data.I_w
    for b in range(model.parent.shape[0]):
        for i in range(3):
            t0 = R[b, i, 0] * I[b, 0, 0] + R[b, i, 1] * I[b, 1, 0] + R[b, i, 2] * I[b, 2, 0]  # row i of R_b I_b
            t1 = R[b, i, 0] * I[b, 0, 1] + R[b, i, 1] * I[b, 1, 1] + R[b, i, 2] * I[b, 2, 1]
            t2 = R[b, i, 0] * I[b, 0, 2] + R[b, i, 1] * I[b, 1, 2] + R[b, i, 2] * I[b, 2, 2]
            for j in range(3):
                Iw[b, i, j] = t0 * R[b, j, 0] + t1 * R[b, j, 1] + t2 * R[b, j, 2]


@jit
def composite_inertia(model: Model, data: Data) -> np.ndarray:
    """H from the body state in data (Eqs. 6-9), built from each body's Jacobians J_Ti and J_Ri."""
    R, o, r, Iw, JT, H = data.R, data.o, data.r, data.I_w, data.J_T, data.H_full
    parent, nb = model.parent, model.parent.shape[0]
    nfull = 5 + nb
    H[:, :] = 0.0
    for a in range(3):  # H_omega, Eq. 8c, starts from I_0
        for c in range(3):
            H[3 + a, 3 + c] = Iw[0, a, c]
    r0 = (o[0, 0], o[0, 1], o[0, 2])
    M = model.mass[0]
    mr0S = (0.0, 0.0, 0.0)  # M r_0S = sum_i m_i r_0i (Eqs. 8b, 9a)
    for i in range(1, nb):
        m = model.mass[i]
        ri = at(r, i)
        r0i = sub(ri, r0)  # Eq. 9b
        M += m
        mr0S = add(mr0S, scale(m, r0i))
        rr = dot(r0i, r0i)
        for a in range(3):  # I_i + m r~0i^T r~0i, Eq. 8c
            for c in range(3):
                H[3 + a, 3 + c] += Iw[i, a, c] - m * r0i[a] * r0i[c]
            H[3 + a, 3 + a] += m * rr
        j = i  # JT[j] holds the column z_j x (r_i - P_j) of J_Ti (Eq. 9c), j over i's ancestors
        while j > 0:
            put(JT, j, cross(z_axis(R, j), sub(ri, at(o, j))))
            j = parent[j]
        j = i
        while j > 0:
            tj = at(JT, j)
            col = 5 + j
            Iz = matvec_at(Iw, i, z_axis(R, j))
            rt = cross(r0i, tj)
            for a in range(3):
                H[a, col] += m * tj[a]  # J_Tw, Eq. 8d
                H[3 + a, col] += Iz[a] + m * rt[a]  # H_wphi, Eq. 8e
            l = j
            while l > 0:  # H_M, Eq. 8f (lower triangle: l an ancestor of j, or j)
                H[col, 5 + l] += dot(z_axis(R, l), Iz) + m * (tj[0] * JT[l, 0] + tj[1] * JT[l, 1] + tj[2] * JT[l, 2])
                l = parent[l]
            j = parent[j]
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
    idx, Hsel = model.v_index, data.H
    n = idx.shape[0]
    for a in range(n):
        for c in range(n):
            Hsel[a, c] = H[idx[a], idx[c]]
    return Hsel


@jit
def newton_euler(model: Model, data: Data, v: np.ndarray) -> np.ndarray:
    """C from the body state in data: the Newton-Euler recursion of Eqs. 10-22 with q'' = 0.

    The inward moment balance is taken about joint i: n_i = n_Ri + sum_c (n_c + b_i x f_c) + a_i x f_i over
    the children c of body i, and the base collects those of its children, n_0 = n_R0 + sum_c (n_c + b_0 x f_c).
    (Eq. 19 as printed flips the sign of the b_i term and Eq. 21 omits b_0 x f_1; both checked here against
    the Christoffel form of H and against Pinocchio.)
    """
    R, o, r, Iw = data.R, data.o, data.r, data.I_w
    w, dw, dv, fR, nR = data.omega, data.domega, data.dv_c, data.f_R, data.n_R
    f, n, bxf, Cfull = data.f, data.n, data.bxf, data.C_full
    parent, nb = model.parent, model.parent.shape[0]
    velocities(model, data, v)
    nv0 = 3 if model.kind == PLANAR else 6
    zero = (0.0, 0.0, 0.0)
    put(dw, 0, zero)
    put(dv, 0, zero)
    for i in range(nb):
        put(f, i, zero)
        put(n, i, zero)
        put(bxf, i, zero)
    for i in range(1, nb):  # outward accelerations, Eqs. 12-13
        p = parent[i]
        z = z_axis(R, i)
        dth = v[nv0 + i - 1]
        bp = sub(at(o, i), at(r, p))
        ai = sub(at(r, i), at(o, i))
        wp, wi, dwp = at(w, p), at(w, i), at(dw, p)
        dwi = add(dwp, scale(dth, cross(wp, z)))
        put(dw, i, dwi)
        acc = add(at(dv, p), cross(dwp, bp))
        acc = add(acc, cross(wp, cross(wp, bp)))
        acc = add(acc, cross(dwi, ai))
        dvi = add(acc, cross(wi, cross(wi, ai)))
        put(dv, i, dvi)
        put(fR, i, scale(model.mass[i], dvi))  # Eq. 16
        put(nR, i, add(matvec_at(Iw, i, dwi), cross(wi, matvec_at(Iw, i, wi))))  # Eq. 17
    for i in range(nb - 1, 0, -1):  # inward forces, Eqs. 18-19, 22
        fi = add(at(fR, i), at(f, i))
        ai = sub(at(r, i), at(o, i))
        ni = add(add(at(nR, i), at(n, i)), add(cross(ai, fi), at(bxf, i)))
        Cfull[5 + i] = dot(ni, z_axis(R, i))
        put(f, i, fi)
        put(n, i, ni)
        p = parent[i]
        if p > 0:  # the base's children are summed below, in body order (Eqs. 20-21)
            put(f, p, add(at(f, p), fi))
            put(n, p, add(at(n, p), ni))
            put(bxf, p, add(at(bxf, p), cross(sub(at(o, i), at(r, p)), fi)))
    _, w0 = base_twist(model.kind, v)
    n0 = cross(w0, matvec_at(Iw, 0, w0))  # Eq. 15 with omega_0' = 0; f_R0 = 0 (Eq. 14)
    f0 = zero
    o0 = at(o, 0)
    for c in range(1, nb):
        if parent[c] == 0:
            fc = at(f, c)
            f0 = add(f0, fc)  # Eq. 20
            n0 = add(n0, add(at(n, c), cross(sub(at(o, c), o0), fc)))  # Eq. 21
    for a in range(3):
        Cfull[a] = f0[a]
        Cfull[3 + a] = n0[a]
    for c in range(model.v_index.shape[0]):
        data.C[c] = Cfull[model.v_index[c]]
    return data.C


@jit
def mass_matrix(model: Model, data: Data, q: np.ndarray) -> np.ndarray:
    """The inertia matrix H(q) of Eqs. 6-9 (data.H)."""
    body_state(model, data, q)
    return composite_inertia(model, data)


@jit
def bias_forces(model: Model, data: Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, v) = f_NE(q'' = 0), Eqs. 10-23 (data.C)."""
    body_state(model, data, q)
    return newton_euler(model, data, v)


@jit
def mass_matrix_and_bias(model: Model, data: Data, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, C) at (q, v) from one pass of the kinematics: what a model-based controller needs each sample."""
    body_state(model, data, q)
    return composite_inertia(model, data), newton_euler(model, data, v)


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
def forward_dynamics(model: Model, data: Data, q: np.ndarray, v: np.ndarray, F: np.ndarray) -> np.ndarray:
    """q'' = H^-1 (F - C), Eq. 4 solved for the acceleration (F already net of any f_D, Eq. 28): data.ddq."""
    body_state(model, data, q)
    H = composite_inertia(model, data)
    C = newton_euler(model, data, v)
    for i in range(C.shape[0]):
        C[i] = F[i] - C[i]
    return cholesky_solve_into(H, C, data.L, data.ddq)


@jit
def momentum(model: Model, data: Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """[P, L]: linear momentum and angular momentum about the inertial origin, summed over the bodies."""
    body_state(model, data, q)
    velocities(model, data, v)
    out = np.zeros(6)
    for b in range(model.parent.shape[0]):
        p = scale(model.mass[b], at(data.v_c, b))
        L = add(matvec_at(data.I_w, b, at(data.omega, b)), cross(at(data.r, b), p))
        for a in range(3):
            out[a] += p[a]
            out[3 + a] += L[a]
    return out


@jit
def kinetic_energy(model: Model, data: Data, q: np.ndarray, v: np.ndarray) -> float:
    """T of Eq. 1, summed over the bodies from their velocities (Eqs. 2-3)."""
    body_state(model, data, q)
    velocities(model, data, v)
    T = 0.0
    w, vc, Iw = data.omega, data.v_c, data.I_w
    for b in range(model.parent.shape[0]):
        vb, wb = at(vc, b), at(w, b)
        T += 0.5 * (model.mass[b] * dot(vb, vb) + dot(wb, matvec_at(Iw, b, wb)))
    return T


@jit
def base_wrench_into(kind: int, q: np.ndarray, F: np.ndarray, out: np.ndarray) -> None:
    """The rate of [P, L] caused by the base part of a generalised force F, [f, r_0 x f + n], into out.

    Joint torques are internal to the robot and change no momentum.
    """
    if kind == PLANAR:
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
