"""A planar robot's H and C for K samples at once: :func:`~spacectl.model.planar_dynamics.planar_terms_into`
(the CRBA and the RNEA in planar spatial algebra, Eqs. 6-23) in structure-of-arrays layout, the sample index
innermost, so that LLVM vectorises each statement across the samples.

Each sample's H and C are, bit for bit, what the scalar planar kernel gives for that sample: every statement
below is that kernel's, the same floating-point expression in the same order, with the loop over samples
added innermost. Nothing reorders them (no ``fastmath``), cos and sin are evaluated one sample at a time by
the scalar kernels' libm, and ``error_model="numpy"`` leaves each division the plain IEEE one
(:mod:`~spacectl.model.batch_dynamics` keeps the same rules for the 6-vector kernels). The samples share the
tree, joint types, axes and fixed placements of a :class:`~spacectl.model.batch_dynamics.BatchModel` and
differ in masses, CoMs and inertias (``stack``) and in their states.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .batch_dynamics import BatchModel, jit
from .tree import PLANAR_BASE_DOF, PRISMATIC

__all__ = ["PlanarBatchWork", "planar_batch_work", "planar_terms_batch"]


class PlanarBatchWork(NamedTuple):
    """The workspace of :func:`planar_terms_batch` for K samples (allocate once; each call overwrites it): the
    frames' 2 x 2 rotations P and their R_zz, origins o, axes z and CoMs r, the inertias about r_0 (m h, J),
    the subspaces (s_z; s_x, s_y), the composite inertias (M, h_x, h_y, J), the RNEA's velocities, bias
    accelerations and forces (n_z; f_x, f_y), cos and sin of one joint, and the results H (nv, nv, K), C (nv, K)."""

    P: np.ndarray
    Rzz: np.ndarray
    o: np.ndarray
    z: np.ndarray
    r: np.ndarray
    Ih: np.ndarray
    IO: np.ndarray
    S: np.ndarray
    Icm: np.ndarray
    Ich: np.ndarray
    IcO: np.ndarray
    V: np.ndarray
    A: np.ndarray
    f: np.ndarray
    cs: np.ndarray
    sn: np.ndarray
    H: np.ndarray
    C: np.ndarray


def planar_batch_work(nb: int, K: int) -> PlanarBatchWork:
    """A :class:`PlanarBatchWork` for a planar robot of nb bodies (nv = 2 + nb) and K samples."""
    nv = PLANAR_BASE_DOF + nb - 1
    z3 = (nb, 3, K)
    return PlanarBatchWork(
        np.zeros((nb, 2, 2, K)), np.zeros((nb, K)), np.zeros(z3), np.zeros(z3), np.zeros(z3), np.zeros(z3),
        np.zeros((nb, K)), np.zeros(z3), np.zeros((nb, K)), np.zeros((nb, 2, K)), np.zeros((nb, K)), np.zeros(z3),
        np.zeros(z3), np.zeros(z3), np.zeros(K), np.zeros(K), np.zeros((nv, nv, K)), np.zeros((nv, K)),
    )  # fmt: skip


@jit
def planar_terms_batch(bmodel: BatchModel, w: PlanarBatchWork, q: np.ndarray, v: np.ndarray, bias: bool) -> None:
    """H(q) into w.H and, if ``bias``, C(q, v) into w.C for every sample (q, v: (nv, K)) of a robot of
    ``plane_aligned`` models: planar_terms_into's statements, sample k of each in column k."""
    parent, R_fix, p_fix, joint_type, axis = bmodel.parent, bmodel.R_fix, bmodel.p_fix, bmodel.joint_type, bmodel.axis
    mass, com, inertia = bmodel.mass, bmodel.com, bmodel.inertia
    P, Rzz, o, z, r, Ih, IO, S = w.P, w.Rzz, w.o, w.z, w.r, w.Ih, w.IO, w.S
    Icm, Ich, IcO, V, A, f, cs, sn, H, C = w.Icm, w.Ich, w.IcO, w.V, w.A, w.f, w.cs, w.sn, w.H, w.C
    nb, K = parent.shape[0], q.shape[1]
    # frames: R_b = R_p R_fix Rz(theta), o_b = o_p + R_p p_fix (+ theta z_b, prismatic)
    for k in range(K):
        cs[k], sn[k] = math.cos(q[2, k]), math.sin(q[2, k])
    for k in range(K):
        P[0, 0, 0, k], P[0, 0, 1, k], P[0, 1, 0, k], P[0, 1, 1, k], Rzz[0, k] = cs[k], -sn[k], sn[k], cs[k], 1.0
        o[0, 0, k], o[0, 1, k], o[0, 2, k] = q[0, k], q[1, k], 0.0
    for b in range(1, nb):
        p = parent[b]
        prismatic = joint_type[b] == PRISMATIC
        row = PLANAR_BASE_DOF + b - 1
        if not prismatic:
            for k in range(K):
                cs[k], sn[k] = math.cos(q[row, k]), math.sin(q[row, k])
        for i in range(2):
            for k in range(K):
                a0 = P[p, i, 0, k] * R_fix[b, 0, 0] + P[p, i, 1, k] * R_fix[b, 1, 0]
                a1 = P[p, i, 0, k] * R_fix[b, 0, 1] + P[p, i, 1, k] * R_fix[b, 1, 1]
                if prismatic:
                    P[b, i, 0, k], P[b, i, 1, k] = a0, a1
                else:
                    P[b, i, 0, k] = a0 * cs[k] + a1 * sn[k]
                    P[b, i, 1, k] = -a0 * sn[k] + a1 * cs[k]
                o[b, i, k] = o[p, i, k] + P[p, i, 0, k] * p_fix[b, 0] + P[p, i, 1, k] * p_fix[b, 1]
        for k in range(K):
            Rzz[b, k] = Rzz[p, k] * R_fix[b, 2, 2]
            o[b, 2, k] = o[p, 2, k] + Rzz[p, k] * p_fix[b, 2]
        if prismatic:
            ax, ay = axis[b, 0], axis[b, 1]
            for k in range(K):
                th = q[row, k]
                z[b, 0, k] = P[b, 0, 0, k] * ax + P[b, 0, 1, k] * ay
                z[b, 1, k] = P[b, 1, 0, k] * ax + P[b, 1, 1, k] * ay
                z[b, 2, k] = 0.0
                o[b, 0, k] = o[b, 0, k] + th * z[b, 0, k]
                o[b, 1, k] = o[b, 1, k] + th * z[b, 1, k]
        else:
            for k in range(K):
                z[b, 0, k], z[b, 1, k], z[b, 2, k] = 0.0, 0.0, Rzz[b, k]
    # CoMs r_b = o_b + R_b c_b, the inertias about r_0 and the subspaces
    for b in range(nb):
        revolute = b > 0 and joint_type[b] != PRISMATIC
        for k in range(K):
            r[b, 0, k] = o[b, 0, k] + (P[b, 0, 0, k] * com[b, 0, k] + P[b, 0, 1, k] * com[b, 1, k])
            r[b, 1, k] = o[b, 1, k] + (P[b, 1, 0, k] * com[b, 0, k] + P[b, 1, 1, k] * com[b, 1, k])
            r[b, 2, k] = o[b, 2, k] + Rzz[b, k] * com[b, 2, k]
            m = mass[b, k]
            cx, cy, cz = r[b, 0, k] - o[0, 0, k], r[b, 1, k] - o[0, 1, k], r[b, 2, k] - o[0, 2, k]
            Ih[b, 0, k], Ih[b, 1, k], Ih[b, 2, k] = m * cx, m * cy, m * cz
            Iw = Rzz[b, k] * inertia[b, 2, 2, k] * Rzz[b, k]
            IO[b, k] = Iw - m * cz * cz + m * (cx * cx + cy * cy + cz * cz)
            Icm[b, k], Ich[b, 0, k], Ich[b, 1, k], IcO[b, k] = m, Ih[b, 0, k], Ih[b, 1, k], IO[b, k]
            if revolute:
                S[b, 0, k] = z[b, 2, k]
                S[b, 1, k] = (o[b, 1, k] - o[0, 1, k]) * z[b, 2, k]
                S[b, 2, k] = -((o[b, 0, k] - o[0, 0, k]) * z[b, 2, k])
            elif b > 0:
                S[b, 0, k], S[b, 1, k], S[b, 2, k] = 0.0, z[b, 0, k], z[b, 1, k]
    _crba(parent, S, Icm, Ich, IcO, f[0], H)
    if bias:
        _rnea_bias(parent, mass, S, Ih, IO, V, A, f, v, C)


@jit
def _crba(parent, S, Icm, Ich, IcO, F_i, H) -> None:
    """H by the CRBA on (n_z; f_x, f_y), planar_terms_into's, per sample."""
    nb, nv, K = parent.shape[0], H.shape[0], H.shape[2]
    for i in range(nb - 1, 0, -1):  # inward: Ic_parent += Ic_i
        p = parent[i]
        for k in range(K):
            Icm[p, k] += Icm[i, k]
            Ich[p, 0, k] += Ich[i, 0, k]
            Ich[p, 1, k] += Ich[i, 1, k]
            IcO[p, k] += IcO[i, k]
    for a in range(nv):  # two joints on different branches: zero
        for c in range(nv):
            for k in range(K):
                H[a, c, k] = 0.0
    for i in range(1, nb):
        ci = PLANAR_BASE_DOF + i - 1
        for k in range(K):  # F = Ic_i S_i, kept in F_i
            w, ux, uy = S[i, 0, k], S[i, 1, k], S[i, 2, k]
            m, hx, hy = Icm[i, k], Ich[i, 0, k], Ich[i, 1, k]
            n = IcO[i, k] * w + (hx * uy - hy * ux)
            fx = m * ux - hy * w
            fy = m * uy + hx * w
            F_i[0, k], F_i[1, k], F_i[2, k] = n, fx, fy
            H[ci, ci, k] = w * n + (ux * fx + uy * fy)
        j = parent[i]
        while j > 0:
            cj = PLANAR_BASE_DOF + j - 1
            for k in range(K):
                H[ci, cj, k] = H[cj, ci, k] = S[j, 0, k] * F_i[0, k] + (S[j, 1, k] * F_i[1, k] + S[j, 2, k] * F_i[2, k])
            j = parent[j]
        for k in range(K):
            H[0, ci, k] = H[ci, 0, k] = F_i[1, k]
            H[1, ci, k] = H[ci, 1, k] = F_i[2, k]
            H[2, ci, k] = H[ci, 2, k] = F_i[0, k]
    for k in range(K):  # the base's block [[M, 0, -h_y], [0, M, h_x], [-h_y, h_x, J_0]]
        H[0, 0, k] = H[1, 1, k] = Icm[0, k]
        H[0, 2, k] = H[2, 0, k] = -Ich[0, 1, k]
        H[1, 2, k] = H[2, 1, k] = Ich[0, 0, k]
        H[2, 2, k] = IcO[0, k]


@jit
def _rnea_bias(parent, mass, S, Ih, IO, V, A, f, v, C) -> None:
    """C by the RNEA with zero acceleration on (omega_z; v_x, v_y) and (n_z; f_x, f_y), planar_terms_into's,
    per sample."""
    nb, K = parent.shape[0], v.shape[1]
    for b in range(nb):
        p = parent[b]
        row = PLANAR_BASE_DOF + b - 1
        for k in range(K):
            if b == 0:  # a_0 = -omega_0 e_z x v_0
                w, ux, uy, dw, dux, duy = v[2, k], v[0, k], v[1, k], 0.0, v[2, k] * v[1, k], -(v[2, k] * v[0, k])
            else:
                dth = v[row, k]
                sw, sx, sy = dth * S[b, 0, k], dth * S[b, 1, k], dth * S[b, 2, k]
                w, ux, uy = V[p, 0, k] + sw, V[p, 1, k] + sx, V[p, 2, k] + sy
                dw = A[p, 0, k]
                dux = A[p, 1, k] + (uy * sw - w * sy)  # V_i x S_i dtheta
                duy = A[p, 2, k] + (w * sx - ux * sw)
            V[b, 0, k], V[b, 1, k], V[b, 2, k], A[b, 0, k], A[b, 1, k], A[b, 2, k] = w, ux, uy, dw, dux, duy
        for k in range(K):
            w, ux, uy, dw, dux, duy = V[b, 0, k], V[b, 1, k], V[b, 2, k], A[b, 0, k], A[b, 1, k], A[b, 2, k]
            m, hx, hy, J = mass[b, k], Ih[b, 0, k], Ih[b, 1, k], IO[b, k]
            na = J * dw + (hx * duy - hy * dux)  # I_i A_i
            fax = m * dux - hy * dw
            fay = m * duy + hx * dw
            fvx = m * ux - hy * w  # I_i V_i (its n_z is not needed)
            fvy = m * uy + hx * w
            f[b, 0, k] = na + (ux * fvy - uy * fvx)  # + V_i x* I_i V_i
            f[b, 1, k] = fax - w * fvy
            f[b, 2, k] = fay + w * fvx
    for i in range(nb - 1, 0, -1):  # inward: C_i = S_i^T f_i, f_p += f_i
        p = parent[i]
        ci = PLANAR_BASE_DOF + i - 1
        for k in range(K):
            C[ci, k] = S[i, 0, k] * f[i, 0, k] + (S[i, 1, k] * f[i, 1, k] + S[i, 2, k] * f[i, 2, k])
            f[p, 0, k] += f[i, 0, k]
            f[p, 1, k] += f[i, 1, k]
            f[p, 2, k] += f[i, 2, k]
    for k in range(K):
        C[0, k], C[1, k], C[2, k] = f[0, 1, k], f[0, 2, k], f[0, 0, k]
