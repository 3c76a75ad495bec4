"""The paper's own formulation of H and C, kept as a test oracle for the CRBA and the RNEA of
:mod:`spacectl.model.dynamics`: H summed over each body's Jacobians (Eqs. 6-9, O(n d^2)) and C by the
3-vector Newton-Euler recursion of Eqs. 10-22 with q'' = 0. Revolute joints only (about any axis z_i).
"""

from __future__ import annotations

import numpy as np

from spacectl.model.dynamics import body_state
from spacectl.model.kinematics import base_twist, velocities
from spacectl.model.spatial import add, at, cross, dot, jit, matvec_at, put, scale, sub
from spacectl.model.tree import (
    BASE_DOF,
    PLANAR,
    PLANAR_BASE_DOF,
    PRISMATIC,
    Data,
    Model,
    ModelRef,
    make_data,
    model_ref,
)

__all__ = ["oracle_bias_forces", "oracle_mass_matrix"]


@jit
def composite_inertia(model: ModelRef, data: Data) -> np.ndarray:
    """H from the body state in data (Eqs. 6-9), built from each body's Jacobians J_Ti and J_Ri."""
    o, r, Iw, z = data.o, data.r, data.I_w, data.axis_w
    parent, nb = model.parent, model.parent.shape[0]
    nfull = BASE_DOF + nb - 1
    H = np.zeros((nfull, nfull))
    JT = np.zeros((nb, 3))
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
            put(JT, j, cross(at(z, j), sub(ri, at(o, j))))
            j = parent[j]
        j = i
        while j > 0:
            tj = at(JT, j)
            col = BASE_DOF + j - 1
            Iz = matvec_at(Iw, i, at(z, j))
            rt = cross(r0i, tj)
            for a in range(3):
                H[a, col] += m * tj[a]  # J_Tw, Eq. 8d
                H[3 + a, col] += Iz[a] + m * rt[a]  # H_wphi, Eq. 8e
            l = j
            while l > 0:  # H_M, Eq. 8f (lower triangle: l an ancestor of j, or j)
                H[col, BASE_DOF + l - 1] += dot(at(z, l), Iz) + m * dot(tj, at(JT, l))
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
    idx = model.v_index
    n = idx.shape[0]
    Hsel = np.empty((n, n))
    for a in range(n):
        for c in range(n):
            Hsel[a, c] = H[idx[a], idx[c]]
    return Hsel


@jit
def newton_euler(model: ModelRef, data: Data, v: np.ndarray) -> np.ndarray:
    """C from the body state in data: the Newton-Euler recursion of Eqs. 10-22 with q'' = 0.

    The inward moment balance is taken about joint i: n_i = n_Ri + sum_c (n_c + b_i x f_c) + a_i x f_i over
    the children c of body i, and the base collects those of its children, n_0 = n_R0 + sum_c (n_c + b_0 x f_c).
    (Eq. 19 as printed flips the sign of the b_i term and Eq. 21 omits b_0 x f_1.)
    """
    o, r, Iw, z, w = data.o, data.r, data.I_w, data.axis_w, data.omega
    parent, nb = model.parent, model.parent.shape[0]
    dw, dv, fR, nR = np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    f, n, bxf = np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    Cfull = np.zeros(BASE_DOF + nb - 1)
    velocities(model, data, v)
    nv0 = PLANAR_BASE_DOF if model.kind == PLANAR else BASE_DOF
    for i in range(1, nb):  # outward accelerations, Eqs. 12-13
        p = parent[i]
        zi = at(z, i)
        dth = v[nv0 + i - 1]
        bp = sub(at(o, i), at(r, p))
        ai = sub(at(r, i), at(o, i))
        wp, wi, dwp = at(w, p), at(w, i), at(dw, p)
        dwi = add(dwp, scale(dth, cross(wp, zi)))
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
        Cfull[BASE_DOF + i - 1] = dot(ni, at(z, i))
        put(f, i, fi)
        put(n, i, ni)
        p = parent[i]
        if p > 0:  # the base's children are summed below (Eqs. 20-21)
            put(f, p, add(at(f, p), fi))
            put(n, p, add(at(n, p), ni))
            put(bxf, p, add(at(bxf, p), cross(sub(at(o, i), at(r, p)), fi)))
    _, w0 = base_twist(model.kind, v)
    n0 = cross(w0, matvec_at(Iw, 0, w0))  # Eq. 15 with omega_0' = 0; f_R0 = 0 (Eq. 14)
    f0 = (0.0, 0.0, 0.0)
    o0 = at(o, 0)
    for c in range(1, nb):
        if parent[c] == 0:
            fc = at(f, c)
            f0 = add(f0, fc)  # Eq. 20
            n0 = add(n0, add(at(n, c), cross(sub(at(o, c), o0), fc)))  # Eq. 21
    for a in range(3):
        Cfull[a] = f0[a]
        Cfull[3 + a] = n0[a]
    idx = model.v_index
    C = np.empty(idx.shape[0])
    for c in range(idx.shape[0]):
        C[c] = Cfull[idx[c]]
    return C


def _state(model: Model, q: np.ndarray) -> tuple[ModelRef, Data]:
    if np.any(model.joint_type[1:] == PRISMATIC):
        raise ValueError("the oracle takes revolute joints only")
    ref = model_ref(model)
    data = make_data(model, ref)
    body_state(ref, data, np.ascontiguousarray(q, dtype=float))
    return ref, data


def oracle_mass_matrix(model: Model, q: np.ndarray) -> np.ndarray:
    """H(q) by Eqs. 6-9."""
    return composite_inertia(*_state(model, q))


def oracle_bias_forces(model: Model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, v) by Eqs. 10-22."""
    return newton_euler(*_state(model, q), np.ascontiguousarray(v, dtype=float))
