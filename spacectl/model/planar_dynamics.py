"""A planar robot's H and C in planar spatial algebra: the CRBA and the RNEA of :mod:`.dynamics` on the three
components a planar motion has (Featherstone, Rigid Body Dynamics Algorithms, Section 2.16), for the robots
whose frames keep the plane exactly.

A planar robot moves in the x-y plane: its base has (v_x, v_y, omega_z), every revolute axis is normal to the
plane and every prismatic axis in it. Its motions are (omega_z; v_x, v_y) and the forces its coordinates see
(n_z; f_x, f_y): of the 6-vector algebra of :mod:`.dynamics` only these three rows reach H and C. Here a
body's spatial inertia about r_0 is (m, h_x, h_y, J), J = I_O,zz, and a joint's motion subspace (s_z; s_x,
s_y): a sixth of the CRBA's products and a tenth of the RNEA's, and 2 x 2 rotations in the frames.

The kernel takes the robots whose every frame keeps the plane's axes (``model.plane_aligned``,
:func:`~spacectl.model.tree.plane_aligned`): each fixed rotation about z only, each revolute axis +z in its
own frame (as the paper's robot and any DH chain in the plane have), each prismatic axis in the plane. Their
rotations are then [[P, 0], [0, +-1]] exactly, and every product below is the floating-point expression of
the 6-vector kernels' component, its terms in the same order, less the terms that are exact zeros (``x +
0.0`` is x): H, C and the frames are :mod:`.dynamics`' bit for bit (tests/test_planar_dynamics.py). Other
planar robots take the 6-vector kernels.

:func:`planar_terms_into` takes the arrays themselves and is compiled into its callers: in compiled code each
array read from a structure or passed to a function takes and drops a reference count (tens of ns), which a
forward dynamics made of a dozen small kernels spent a third of its time on. The integrator's planar step
(:func:`~spacectl.sim.integrators.planar_rk4_step_into`) binds the arrays once for its four stages.
"""

from __future__ import annotations

import math

import numpy as np

from .spatial import inlined, jit
from .tree import PLANAR_BASE_DOF, PRISMATIC, Data, ModelRef

__all__ = ["planar_terms", "planar_terms_into"]


@jit
def planar_terms(model: ModelRef, data: Data, q: np.ndarray, v: np.ndarray, bias: bool) -> None:
    """H(q) into data.H and, if ``bias``, C(q, v) into data.C, for a robot of ``model.plane_aligned``; the
    frames (data.R, o, axis_w) and CoMs (data.r) at q as :func:`~spacectl.model.kinematics.frames` gives them
    (:func:`planar_terms_into` on model's and data's arrays)."""
    m, d = model, data
    planar_terms_into(
        m.parent, m.R_fix, m.p_fix, m.joint_type, m.axis, m.mass, m.com, m.inertia, d.R, d.o, d.r, d.axis_w, d.I_h,
        d.I_O, d.S, d.Ic_m, d.Ic_h, d.Ic_O, d.V, d.A, d.f, d.H, d.C, q, v, bias,
    )  # fmt: skip


@inlined
def planar_terms_into(
    parent, R_fix, p_fix, joint_type, axis, mass, com, inertia, R, o, r, z, Ih, IO, S, Icm, Ich, IcO, V, A, f, H, C,
    q, v, bias,
) -> None:  # fmt: skip
    """:func:`planar_terms` on the arrays, for a caller that binds them once for several calls (the
    integrator's four stages): the model's (parent .. inertia), then data's (R .. C). The composite inertias
    (M, h_x, h_y, J) are kept in Ic_m, Ic_h[:, :2] and Ic_O[:, 2, 2], the subspaces (s_z; s_x, s_y) in
    S[:, 2:5], the RNEA's velocities, bias accelerations and forces in V, A and f[:, 2:5], as :mod:`.dynamics`
    keeps them."""
    nb = parent.shape[0]
    # frames (kinematics.frames: R_b = R_p R_fix Rz(theta), o_b = o_p + R_p p_fix (+ theta z_b, prismatic))
    c0, s0 = math.cos(q[2]), math.sin(q[2])
    R[0, 0, 0], R[0, 0, 1], R[0, 1, 0], R[0, 1, 1], R[0, 2, 2] = c0, -s0, s0, c0, 1.0
    R[0, 0, 2] = R[0, 1, 2] = R[0, 2, 0] = R[0, 2, 1] = 0.0
    o[0, 0], o[0, 1], o[0, 2] = q[0], q[1], 0.0
    for b in range(1, nb):
        p = parent[b]
        prismatic = joint_type[b] == PRISMATIC
        th = q[PLANAR_BASE_DOF + b - 1]
        c, s = (1.0, 0.0) if prismatic else (math.cos(th), math.sin(th))
        for i in range(2):
            a0 = R[p, i, 0] * R_fix[b, 0, 0] + R[p, i, 1] * R_fix[b, 1, 0]
            a1 = R[p, i, 0] * R_fix[b, 0, 1] + R[p, i, 1] * R_fix[b, 1, 1]
            if prismatic:
                R[b, i, 0], R[b, i, 1] = a0, a1
            else:
                R[b, i, 0] = a0 * c + a1 * s
                R[b, i, 1] = -a0 * s + a1 * c
            o[b, i] = o[p, i] + R[p, i, 0] * p_fix[b, 0] + R[p, i, 1] * p_fix[b, 1]
        R[b, 2, 2] = R[p, 2, 2] * R_fix[b, 2, 2]
        R[b, 0, 2] = R[b, 1, 2] = R[b, 2, 0] = R[b, 2, 1] = 0.0
        o[b, 2] = o[p, 2] + R[p, 2, 2] * p_fix[b, 2]
        if prismatic:
            ax, ay = axis[b, 0], axis[b, 1]
            z[b, 0] = R[b, 0, 0] * ax + R[b, 0, 1] * ay
            z[b, 1] = R[b, 1, 0] * ax + R[b, 1, 1] * ay
            z[b, 2] = 0.0
            o[b, 0] = o[b, 0] + th * z[b, 0]
            o[b, 1] = o[b, 1] + th * z[b, 1]
        else:
            z[b, 0], z[b, 1], z[b, 2] = 0.0, 0.0, R[b, 2, 2]
    # CoMs r_b = o_b + R_b c_b, and the planar spatial inertias and subspaces (dynamics.body_state)
    r0x, r0y, r0z = o[0, 0], o[0, 1], o[0, 2]
    for b in range(nb):
        r[b, 0] = o[b, 0] + (R[b, 0, 0] * com[b, 0] + R[b, 0, 1] * com[b, 1])
        r[b, 1] = o[b, 1] + (R[b, 1, 0] * com[b, 0] + R[b, 1, 1] * com[b, 1])
        r[b, 2] = o[b, 2] + R[b, 2, 2] * com[b, 2]
        m = mass[b]
        cx, cy, cz = r[b, 0] - r0x, r[b, 1] - r0y, r[b, 2] - r0z
        Ih[b, 0], Ih[b, 1], Ih[b, 2] = m * cx, m * cy, m * cz
        Iw = R[b, 2, 2] * inertia[b, 2, 2] * R[b, 2, 2]  # (R I R^T)_zz
        IO[b, 2, 2] = Iw - m * cz * cz + m * (cx * cx + cy * cy + cz * cz)
        Icm[b], Ich[b, 0], Ich[b, 1], IcO[b, 2, 2] = m, Ih[b, 0], Ih[b, 1], IO[b, 2, 2]
        if b > 0:
            if joint_type[b] == PRISMATIC:
                S[b, 2], S[b, 3], S[b, 4] = 0.0, z[b, 0], z[b, 1]
            else:
                S[b, 2] = z[b, 2]
                S[b, 3] = (o[b, 1] - r0y) * z[b, 2]
                S[b, 4] = -((o[b, 0] - r0x) * z[b, 2])
    # H: the CRBA (dynamics.crba) on (n_z; f_x, f_y)
    for i in range(nb - 1, 0, -1):  # inward: Ic_parent += Ic_i
        p = parent[i]
        Icm[p] += Icm[i]
        Ich[p, 0] += Ich[i, 0]
        Ich[p, 1] += Ich[i, 1]
        IcO[p, 2, 2] += IcO[i, 2, 2]
    n_v = H.shape[0]
    for a in range(n_v):  # two joints on different branches: zero
        for c in range(n_v):
            H[a, c] = 0.0
    for i in range(1, nb):
        w, ux, uy = S[i, 2], S[i, 3], S[i, 4]
        m, hx, hy = Icm[i], Ich[i, 0], Ich[i, 1]
        n = IcO[i, 2, 2] * w + (hx * uy - hy * ux)  # F = Ic_i S_i
        fx = m * ux - hy * w
        fy = m * uy + hx * w
        ci = PLANAR_BASE_DOF + i - 1
        H[ci, ci] = w * n + (ux * fx + uy * fy)
        j = parent[i]
        while j > 0:
            cj = PLANAR_BASE_DOF + j - 1
            H[ci, cj] = H[cj, ci] = S[j, 2] * n + (S[j, 3] * fx + S[j, 4] * fy)
            j = parent[j]
        H[0, ci] = H[ci, 0] = fx
        H[1, ci] = H[ci, 1] = fy
        H[2, ci] = H[ci, 2] = n
    H[0, 0] = H[1, 1] = Icm[0]  # the base's block [[M, 0, -h_y], [0, M, h_x], [-h_y, h_x, J_0]]
    H[0, 2] = H[2, 0] = -Ich[0, 1]
    H[1, 2] = H[2, 1] = Ich[0, 0]
    H[2, 2] = IcO[0, 2, 2]
    if not bias:
        return
    # C: the RNEA with zero acceleration (dynamics.rnea_bias) on (omega_z; v_x, v_y) and (n_z; f_x, f_y)
    for b in range(nb):
        if b == 0:  # a_0 = -omega_0 e_z x v_0
            w, ux, uy, dw, dux, duy = v[2], v[0], v[1], 0.0, v[2] * v[1], -(v[2] * v[0])
        else:
            p = parent[b]
            dth = v[PLANAR_BASE_DOF + b - 1]
            sw, sx, sy = dth * S[b, 2], dth * S[b, 3], dth * S[b, 4]
            w, ux, uy = V[p, 2] + sw, V[p, 3] + sx, V[p, 4] + sy
            dw = A[p, 2]
            dux = A[p, 3] + (uy * sw - w * sy)  # V_i x S_i dtheta
            duy = A[p, 4] + (w * sx - ux * sw)
        m, hx, hy, J = mass[b], Ih[b, 0], Ih[b, 1], IO[b, 2, 2]
        na = J * dw + (hx * duy - hy * dux)  # I_i A_i
        fax = m * dux - hy * dw
        fay = m * duy + hx * dw
        fvx = m * ux - hy * w  # I_i V_i (its n_z is not needed)
        fvy = m * uy + hx * w
        V[b, 2], V[b, 3], V[b, 4], A[b, 2], A[b, 3], A[b, 4] = w, ux, uy, dw, dux, duy
        f[b, 2] = na + (ux * fvy - uy * fvx)  # + V_i x* I_i V_i
        f[b, 3] = fax - w * fvy
        f[b, 4] = fay + w * fvx
    for i in range(nb - 1, 0, -1):  # inward: C_i = S_i^T f_i, f_p += f_i
        p = parent[i]
        C[PLANAR_BASE_DOF + i - 1] = S[i, 2] * f[i, 2] + (S[i, 3] * f[i, 3] + S[i, 4] * f[i, 4])
        f[p, 2] += f[i, 2]
        f[p, 3] += f[i, 3]
        f[p, 4] += f[i, 4]
    C[0], C[1], C[2] = f[0, 3], f[0, 4], f[0, 2]
