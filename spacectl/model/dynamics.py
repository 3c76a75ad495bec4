"""Composite-rigid-body dynamics of a base with N serial arms: H q'' + C = F (paper Section 2.3, Eq. 4).

Every kernel is called as ``kernel(model, data, ...)`` with a :class:`~spacectl.model.tree.Model` as its
:class:`~spacectl.model.tree.ModelRef` (``robot.kernel_model``) and its :class:`~spacectl.model.tree.Data`
(in the manner of Pinocchio's ``crba(model, data, q)``), writes into data and returns data's result array
(H, C or ddq: overwritten by the next call). H is the composite-rigid-body algorithm (:func:`crba`) and C the
recursive Newton-Euler algorithm with zero acceleration (:func:`rnea_bias`), both in spatial (6-vector)
algebra as Featherstone writes them, one loop over the bodies with ``parent[b]``. They work with inertial
axes about the base CoM r_0 (no coordinate transform between bodies, and the base's own coordinates
[v_0, omega_0] are its spatial velocity there), on the full velocity [v_0, omega_0, dtheta], and then take
the robot's own coordinates (for a planar robot the rows and columns of v_x, v_y and omega_z: all its joint
axes are normal to the plane and its prismatic axes in it, so the planar motion is exact).

Spatial vectors are (angular; linear): a motion (omega; v_O), v_O the velocity of the body point at r_0, and
a force (n; f), n the moment about r_0. A body's spatial inertia is (m, h = m c, I_O), c its CoM from r_0 and
I_O = I_c + m (|c|^2 1 - c c^T) its rotational inertia about r_0; it maps (omega; v) to
(I_O omega + h x v; m v - h x omega).
"""

from __future__ import annotations

import numpy as np

from .kinematics import base_twist, body_coms, frames, velocities
from .planar_dynamics import planar_terms
from .spatial import add, at, cross, dot, inlined, jit, matvec_at, put, scale, sub
from .tree import BASE_DOF, NOT_POSITIVE_DEFINITE, PLANAR, PLANAR_BASE_DOF, PRISMATIC, Data, ModelRef, full_column

__all__ = [
    "accelerations_into",
    "base_wrench_into",
    "bias_forces",
    "body_state",
    "cholesky_solve_into",
    "crba",
    "forward_dynamics",
    "kinetic_energy",
    "mass_matrix",
    "mass_matrix_and_bias",
    "momentum",
    "rnea_bias",
]


@jit
def body_state(model: ModelRef, data: Data, q: np.ndarray) -> None:
    """Fill data with the frames R, origins o, joint axes z, CoMs r, inertial-frame inertias I_w = R I R^T,
    the bodies' spatial inertias (I_h, I_O) and the joints' motion subspaces S at q: S_i = (z_i; (P_i - r_0)
    x z_i) for a revolute joint, (0; z_i) for a prismatic one."""
    frames(model, data, q)
    body_coms(model, data)
    R, I, Iw, o, r, z, Ih, IO, S = (
        data.R,
        model.inertia,
        data.I_w,
        data.o,
        data.r,
        data.axis_w,
        data.I_h,
        data.I_O,
        data.S,
    )
    mass, joint_type = model.mass, model.joint_type
    r0 = at(o, 0)
    for b in range(model.parent.shape[0]):
        for i in range(3):
            t0 = R[b, i, 0] * I[b, 0, 0] + R[b, i, 1] * I[b, 1, 0] + R[b, i, 2] * I[b, 2, 0]  # row i of R_b I_b
            t1 = R[b, i, 0] * I[b, 0, 1] + R[b, i, 1] * I[b, 1, 1] + R[b, i, 2] * I[b, 2, 1]
            t2 = R[b, i, 0] * I[b, 0, 2] + R[b, i, 1] * I[b, 1, 2] + R[b, i, 2] * I[b, 2, 2]
            for j in range(3):
                Iw[b, i, j] = t0 * R[b, j, 0] + t1 * R[b, j, 1] + t2 * R[b, j, 2]
        m = mass[b]
        c = sub(at(r, b), r0)
        put(Ih, b, scale(m, c))
        cc = dot(c, c)
        for i in range(3):
            for j in range(3):
                IO[b, i, j] = Iw[b, i, j] - m * c[i] * c[j]
            IO[b, i, i] += m * cc
        if b > 0:
            zb = at(z, b)
            if joint_type[b] == PRISMATIC:
                w, u = (0.0, 0.0, 0.0), zb
            else:
                w, u = zb, cross(sub(at(o, b), r0), zb)
            for i in range(3):
                S[b, i] = w[i]
                S[b, 3 + i] = u[i]


@jit
def _inertia_times(m: float, h, I_O, b: int, w, u):
    """The spatial inertia (m, h, I_O[b]) times the motion (w; u), as the force (n; f)."""
    n = add(matvec_at(I_O, b, w), cross(h, u))
    f = sub(scale(m, u), cross(h, w))
    return n, f


@jit
def _subspace(S: np.ndarray, b: int):
    """S_b (row b of data.S) as (angular, linear) 3-tuples."""
    return (S[b, 0], S[b, 1], S[b, 2]), (S[b, 3], S[b, 4], S[b, 5])


@jit
def _select_vector(model: ModelRef, full: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The robot's own entries of a full-velocity vector, into out."""
    idx = model.v_index
    for a in range(idx.shape[0]):
        out[a] = full[idx[a]]
    return out


@jit
def _select_matrix(model: ModelRef, full: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The robot's own rows and columns of a full-velocity matrix, into out."""
    idx = model.v_index
    n = idx.shape[0]
    for a in range(n):
        for c in range(n):
            out[a, c] = full[idx[a], idx[c]]
    return out


@jit
def crba(model: ModelRef, data: Data) -> np.ndarray:
    """H of Eqs. 6-9 from the body state in data: the composite-rigid-body algorithm (Featherstone, Rigid Body
    Dynamics Algorithms, Table 6.2) with inertial axes about r_0, where no transform is needed between bodies.

    The composite inertias Ic_i = I_i + sum over i's children of Ic_c are accumulated inward over parent[];
    then for each joint i, F = Ic_i S_i gives H_ii = S_i^T F, H_ij = S_j^T F for every ancestor joint j of
    i, and the base's coupling S_0^T F = (f; n) (the base's own block is Ic_0 itself: H_B of Eq. 7, M the
    total mass, and H_omega of Eq. 8c the composite rotational inertia about r_0). The entries of two joints
    on different branches are never written: zero since :func:`~spacectl.model.tree.make_data`.
    """
    parent, nb = model.parent, model.parent.shape[0]
    Icm, Ich, IcO, H, S, Ih, IO = data.Ic_m, data.Ic_h, data.Ic_O, data.H_full, data.S, data.I_h, data.I_O
    for b in range(nb):
        Icm[b] = model.mass[b]
        for i in range(3):
            Ich[b, i] = Ih[b, i]
            for j in range(3):
                IcO[b, i, j] = IO[b, i, j]
    for i in range(nb - 1, 0, -1):  # inward: Ic_parent += Ic_i
        p = parent[i]
        Icm[p] += Icm[i]
        for a in range(3):
            Ich[p, a] += Ich[i, a]
            for c in range(3):
                IcO[p, a, c] += IcO[i, a, c]
    for i in range(1, nb):
        w, u = _subspace(S, i)
        n, f = _inertia_times(Icm[i], at(Ich, i), IcO, i, w, u)  # F = Ic_i S_i
        ci = full_column(i)
        H[ci, ci] = dot(w, n) + dot(u, f)
        j = parent[i]
        while j > 0:
            wj, uj = _subspace(S, j)
            cj = full_column(j)
            H[ci, cj] = H[cj, ci] = dot(wj, n) + dot(uj, f)
            j = parent[j]
        for a in range(3):  # S_0^T F: the base's velocity [v_0, omega_0] is its spatial velocity (omega_0; v_0)
            H[a, ci] = H[ci, a] = f[a]
            H[3 + a, ci] = H[ci, 3 + a] = n[a]
    M, h = Icm[0], at(Ich, 0)
    for a in range(3):  # Ic_0 in the base's coordinates: [[M 1, -h~], [h~, I_O]]
        for c in range(3):
            H[a, c] = 0.0
            H[3 + a, 3 + c] = IcO[0, a, c]
        H[a, a] = M
    H[0, 4], H[0, 5], H[1, 5] = h[2], -h[1], h[0]
    H[1, 3], H[2, 3], H[2, 4] = -h[2], h[1], -h[0]
    H[0, 3] = H[1, 4] = H[2, 5] = 0.0
    for a in range(3):
        for c in range(3):
            H[3 + c, a] = H[a, 3 + c]
    return _select_matrix(model, H, data.H)


@jit
def rnea_bias(model: ModelRef, data: Data, v: np.ndarray) -> np.ndarray:
    """C(q, v) of Eqs. 10-23 from the body state in data: the recursive Newton-Euler algorithm (Featherstone,
    Rigid Body Dynamics Algorithms, Table 5.1) with every acceleration coordinate zero, inertial axes about r_0.

    Outward: V_i = V_p + S_i dtheta_i, A_i = A_p + V_i x S_i dtheta_i, f_i = I_i A_i + V_i x* I_i V_i, the base
    starting from V_0 = (omega_0; v_0) and A_0 = (0; -omega_0 x v_0) (the spatial acceleration of v_0' = 0
    about the moving point r_0). Inward: f_p += f_i, C_i = S_i^T f_i, and the base's C_B = (f_0; n_0): the
    force and the moment about r_0 of Eqs. 20-21.
    """
    parent, nb = model.parent, model.parent.shape[0]
    V, A, fs, Cfull, S, Ih, IO, mass = data.V, data.A, data.f, data.C_full, data.S, data.I_h, data.I_O, model.mass
    nv0 = PLANAR_BASE_DOF if model.kind == PLANAR else BASE_DOF
    v0, w0 = base_twist(model.kind, v)
    zero = (0.0, 0.0, 0.0)
    a0 = scale(-1.0, cross(w0, v0))
    for b in range(nb):
        if b == 0:
            w, u, dw, du = w0, v0, zero, a0
        else:
            p = parent[b]
            sw, su = _subspace(S, b)
            dth = v[nv0 + b - 1]
            sw, su = scale(dth, sw), scale(dth, su)
            w = add((V[p, 0], V[p, 1], V[p, 2]), sw)
            u = add((V[p, 3], V[p, 4], V[p, 5]), su)
            dw = add((A[p, 0], A[p, 1], A[p, 2]), cross(w, sw))  # V_i x (S_i dtheta): (w x sw; w x su + u x sw)
            du = add((A[p, 3], A[p, 4], A[p, 5]), add(cross(w, su), cross(u, sw)))
        h = at(Ih, b)
        m = mass[b]
        na, fa = _inertia_times(m, h, IO, b, dw, du)  # I_i A_i
        nv, fv = _inertia_times(m, h, IO, b, w, u)  # I_i V_i
        n = add(na, add(cross(w, nv), cross(u, fv)))  # + V_i x* I_i V_i: (w x n + u x f; w x f)
        f = add(fa, cross(w, fv))
        for a in range(3):
            V[b, a], V[b, 3 + a], A[b, a], A[b, 3 + a] = w[a], u[a], dw[a], du[a]
            fs[b, a], fs[b, 3 + a] = n[a], f[a]
    for i in range(nb - 1, 0, -1):  # inward
        p = parent[i]
        sw, su = _subspace(S, i)
        Cfull[full_column(i)] = dot(sw, (fs[i, 0], fs[i, 1], fs[i, 2])) + dot(su, (fs[i, 3], fs[i, 4], fs[i, 5]))
        for a in range(6):
            fs[p, a] += fs[i, a]
    for a in range(3):
        Cfull[a] = fs[0, 3 + a]
        Cfull[3 + a] = fs[0, a]
    return _select_vector(model, Cfull, data.C)


@jit
def mass_matrix(model: ModelRef, data: Data, q: np.ndarray) -> np.ndarray:
    """The inertia matrix H(q) of Eqs. 6-9 by the CRBA (data.H); a planar robot's in planar algebra
    where its frames keep the plane (:mod:`.planar_dynamics`: the same numbers)."""
    if model.plane_aligned:
        planar_terms(model, data, q, q, False)
        return data.H
    body_state(model, data, q)
    return crba(model, data)


@jit
def bias_forces(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, v) = f_NE(q'' = 0), Eqs. 10-23, by the RNEA (data.C); a planar robot's in planar algebra."""
    if model.plane_aligned:
        planar_terms(model, data, q, v, True)
        return data.C
    body_state(model, data, q)
    return rnea_bias(model, data, v)


@jit
def mass_matrix_and_bias(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, C) at (q, v) from one pass of the kinematics: what a model-based controller needs each sample; a
    planar robot's in planar algebra (:mod:`.planar_dynamics`, the same numbers)."""
    if model.plane_aligned:
        planar_terms(model, data, q, v, True)
        return data.H, data.C
    body_state(model, data, q)
    return crba(model, data), rnea_bias(model, data, v)


@inlined
def cholesky_solve_into(A: np.ndarray, b: np.ndarray, L: np.ndarray, x: np.ndarray) -> bool:
    """x = A^-1 b for a symmetric positive-definite A, the Cholesky factor L and the solution x in given
    arrays. False, and x NaN, if A is not positive definite (a pivot not positive); True otherwise."""
    n = b.shape[0]
    for j in range(n):  # A = L L^T, column by column (only the lower triangle of A is read)
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            for i in range(n):
                x[i] = np.nan
            return False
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
    return True


@jit
def forward_dynamics(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray, F: np.ndarray) -> np.ndarray:
    """q'' = H^-1 (F - C), Eq. 4 solved for the acceleration (F already net of any f_D, Eq. 28): data.ddq.

    If H is not positive definite, ddq is NaN and data.status[0] is set to NOT_POSITIVE_DEFINITE (it stays
    set until the caller clears it). A planar robot whose frames keep the plane in planar algebra
    (:mod:`.planar_dynamics`: the same numbers)."""
    if model.plane_aligned:
        planar_terms(model, data, q, v, True)
        H, C = data.H, data.C
    else:
        body_state(model, data, q)
        H, C = crba(model, data), rnea_bias(model, data, v)
    return accelerations_into(H, C, F, data.L, data.ddq, data.status)


@inlined
def accelerations_into(
    H: np.ndarray, C: np.ndarray, F: np.ndarray, L: np.ndarray, ddq: np.ndarray, status: np.ndarray
) -> np.ndarray:
    """ddq = H^-1 (F - C), C overwritten by F - C and L by H's Cholesky factor; status[0] set to
    NOT_POSITIVE_DEFINITE (ddq NaN) if H has none."""
    for i in range(C.shape[0]):
        C[i] = F[i] - C[i]
    if not cholesky_solve_into(H, C, L, ddq):
        status[0] = NOT_POSITIVE_DEFINITE
    return ddq


@jit
def momentum(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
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
def kinetic_energy(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray) -> float:
    """T of Eq. 1, summed over the bodies from their velocities (Eqs. 2-3)."""
    body_state(model, data, q)
    velocities(model, data, v)
    T = 0.0
    w, vc, Iw = data.omega, data.v_c, data.I_w
    for b in range(model.parent.shape[0]):
        vb, wb = at(vc, b), at(w, b)
        T += 0.5 * (model.mass[b] * dot(vb, vb) + dot(wb, matvec_at(Iw, b, wb)))
    return T


@inlined
def base_wrench_into(kind: int, q: np.ndarray, F: np.ndarray, out: np.ndarray, row: int) -> None:
    """The rate of [P, L] caused by the base part of a generalised force F, [f, r_0 x f + n], into row ``row``
    of the matrix out.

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
        out[row, a] = f[a]
        out[row, 3 + a] = m[a]
