"""Kinematics of a base with N serial arms (paper Section 2, Table 1, Eqs. 2-3, 9).

Everything is expressed in the inertial frame. For body b the kernels give its frame rotation R_b, its
frame origin o_b (the base CoM r_0 for the base, the joint position P_i for a link), its CoM r_b and, for a
link, the joint axis z_i = R_b axis_b (R_b e_z for the paper's DH joints), which a revolute joint turns
about and a prismatic one slides along. Coordinates: q = [r_0, attitude, theta], the attitude being the yaw
angle for a planar base and the unit quaternion [x, y, z, w] for a spatial one; the velocity is
v = [v_0, omega_0, dtheta] with v_0 and omega_0 inertial (only v_x, v_y, omega_z for a planar base).
"""

from __future__ import annotations

import math

import numpy as np

from .spatial import add, at, cross, inlined, jit, matvec_at, put, quat_to_rot, rot_mul_T, rotation_vector, scale, sub
from .tree import (
    BASE_DOF,
    PLANAR,
    PLANAR_BASE_DOF,
    PLANAR_BASE_NQ,
    PRISMATIC,
    SPATIAL_BASE_NQ,
    Data,
    ModelRef,
    full_column,
)

__all__ = [
    "base_pose",
    "base_twist",
    "body_coms",
    "body_jacobians",
    "configuration_error",
    "configuration_rate",
    "forward_kinematics",
    "frames",
    "normalize_configuration",
    "tip_jacobian",
    "tip_poses",
    "velocities",
]


@inlined
def n_base_q(kind: int) -> int:
    """The base's configuration coordinates in q."""
    return PLANAR_BASE_NQ if kind == PLANAR else SPATIAL_BASE_NQ


@inlined
def n_base_v(kind: int) -> int:
    """The base's velocity coordinates in the robot's own velocity."""
    return PLANAR_BASE_DOF if kind == PLANAR else BASE_DOF


@inlined
def base_pose(kind: int, q: np.ndarray, R0: np.ndarray, r0: np.ndarray) -> None:
    """Write the base rotation R_0 and CoM position r_0 of configuration q into R0 and r0."""
    if kind == PLANAR:
        c, s = math.cos(q[2]), math.sin(q[2])
        R0[0, 0], R0[0, 1], R0[0, 2] = c, -s, 0.0
        R0[1, 0], R0[1, 1], R0[1, 2] = s, c, 0.0
        R0[2, 0], R0[2, 1], R0[2, 2] = 0.0, 0.0, 1.0
        r0[0], r0[1], r0[2] = q[0], q[1], 0.0
    else:
        E = quat_to_rot(q[3], q[4], q[5], q[6])
        for i in range(3):  # element by element: an array assignment compiles numba's broadcasting and its
            for j in range(3):  # error messages, seconds of a cold start
                R0[i, j] = E[i, j]
        r0[0], r0[1], r0[2] = q[0], q[1], q[2]


@jit
def base_twist(kind: int, v: np.ndarray):
    """(v_0, omega_0) as 3-tuples from the velocity vector."""
    if kind == PLANAR:
        return (v[0], v[1], 0.0), (0.0, 0.0, v[2])
    return (v[0], v[1], v[2]), (v[3], v[4], v[5])


@jit
def frames(model: ModelRef, data: Data, q: np.ndarray) -> None:
    """Rotations R_b, origins o_b and joint axes z_b of every body into data, outward over the tree
    (p = parent[b], a the unit axis in b's frame, theta its joint's coordinate):
    revolute R_b = R_p R_fix E(a, theta), o_b = o_p + R_p p_fix; prismatic R_b = R_p R_fix,
    o_b = o_p + R_p p_fix + theta R_b a; z_b = R_b a. E is Rodrigues' rotation, Rz(theta) for a = e_z."""
    R, o, z, R_fix, p_fix = data.R, data.o, data.axis_w, model.R_fix, model.p_fix
    parent, axis, joint_type = model.parent, model.axis, model.joint_type
    base_pose(model.kind, q, R[0], o[0])
    nq0 = n_base_q(model.kind)
    for b in range(1, parent.shape[0]):
        p = parent[b]
        th = q[nq0 + b - 1]
        ax, ay, az = axis[b, 0], axis[b, 1], axis[b, 2]
        revolute = joint_type[b] != PRISMATIC
        c, s = (math.cos(th), math.sin(th)) if revolute else (1.0, 0.0)
        if revolute and ax == 0.0 and ay == 0.0 and az == 1.0:  # a DH joint: E = Rz(theta), z_b = R_b e_z
            for i in range(3):
                a0 = R[p, i, 0] * R_fix[b, 0, 0] + R[p, i, 1] * R_fix[b, 1, 0] + R[p, i, 2] * R_fix[b, 2, 0]
                a1 = R[p, i, 0] * R_fix[b, 0, 1] + R[p, i, 1] * R_fix[b, 1, 1] + R[p, i, 2] * R_fix[b, 2, 1]
                R[b, i, 2] = z[b, i] = (
                    R[p, i, 0] * R_fix[b, 0, 2] + R[p, i, 1] * R_fix[b, 1, 2] + R[p, i, 2] * R_fix[b, 2, 2]
                )
                R[b, i, 0] = a0 * c + a1 * s
                R[b, i, 1] = -a0 * s + a1 * c
                o[b, i] = o[p, i] + R[p, i, 0] * p_fix[b, 0] + R[p, i, 1] * p_fix[b, 1] + R[p, i, 2] * p_fix[b, 2]
            continue
        t = 1.0 - c
        E00, E11, E22 = c + t * ax * ax, c + t * ay * ay, c + t * az * az
        E01, E10 = t * ax * ay - s * az, t * ax * ay + s * az
        E02, E20 = t * ax * az + s * ay, t * ax * az - s * ay
        E12, E21 = t * ay * az - s * ax, t * ay * az + s * ax
        for i in range(3):
            a0 = R[p, i, 0] * R_fix[b, 0, 0] + R[p, i, 1] * R_fix[b, 1, 0] + R[p, i, 2] * R_fix[b, 2, 0]
            a1 = R[p, i, 0] * R_fix[b, 0, 1] + R[p, i, 1] * R_fix[b, 1, 1] + R[p, i, 2] * R_fix[b, 2, 1]
            a2 = R[p, i, 0] * R_fix[b, 0, 2] + R[p, i, 1] * R_fix[b, 1, 2] + R[p, i, 2] * R_fix[b, 2, 2]
            R[b, i, 0] = a0 * E00 + a1 * E10 + a2 * E20
            R[b, i, 1] = a0 * E01 + a1 * E11 + a2 * E21
            R[b, i, 2] = a0 * E02 + a1 * E12 + a2 * E22
            o[b, i] = o[p, i] + R[p, i, 0] * p_fix[b, 0] + R[p, i, 1] * p_fix[b, 1] + R[p, i, 2] * p_fix[b, 2]
        put(z, b, matvec_at(R, b, at(axis, b)))
        if not revolute:
            put(o, b, add(at(o, b), scale(th, at(z, b))))


@jit
def body_coms(model: ModelRef, data: Data) -> None:
    """CoM positions r_b = o_b + R_b c_b (r_0 and r_i of Table 1) into data.r, from data.R and data.o."""
    for b in range(model.parent.shape[0]):
        put(data.r, b, add(at(data.o, b), matvec_at(data.R, b, at(model.com, b))))


@jit
def velocities(model: ModelRef, data: Data, v: np.ndarray) -> None:
    """Angular velocities omega_b and CoM velocities v_c,b into data: the outward recursion, Eqs. 10-11
    (a prismatic joint adds z_i dtheta_i to the velocity of P_i instead of to omega_i)."""
    o, r, w, vc, z = data.o, data.r, data.omega, data.v_c, data.axis_w
    parent, joint_type = model.parent, model.joint_type
    v0, w0 = base_twist(model.kind, v)
    put(w, 0, w0)
    put(vc, 0, v0)
    nv0 = n_base_v(model.kind)
    for b in range(1, parent.shape[0]):
        p = parent[b]
        zb = scale(v[nv0 + b - 1], at(z, b))
        b_prev = sub(at(o, b), at(r, p))  # b_{i-1}: CoM of the parent to joint i
        a_i = sub(at(r, b), at(o, b))  # a_i: joint i to CoM i
        wp = at(w, p)
        dP = add(at(vc, p), cross(wp, b_prev))  # the velocity of P_i
        if joint_type[b] == PRISMATIC:
            wi = wp
            dP = add(dP, zb)
        else:
            wi = add(wp, zb)
        put(w, b, wi)
        put(vc, b, add(dP, cross(wi, a_i)))


@jit
def tip_poses(model: ModelRef, data: Data):
    """End-effector rotations (N, 3, 3) and positions P_E (N, 3) from data.R and data.o."""
    R, o = data.R, data.o
    n = model.tip_body.shape[0]
    Rt = np.empty((n, 3, 3))
    pt = np.empty((n, 3))
    for k in range(n):
        last = model.tip_body[k]
        Rf = model.tip_R[k]
        for i in range(3):
            for j in range(3):
                Rt[k, i, j] = R[last, i, 0] * Rf[0, j] + R[last, i, 1] * Rf[1, j] + R[last, i, 2] * Rf[2, j]
        put(pt, k, add(at(o, last), matvec_at(R, last, at(model.tip_p, k))))
    return Rt, pt


@jit
def forward_kinematics(model: ModelRef, data: Data, q: np.ndarray):
    """(R, o, r, z, R_E, P_E): body frames, origins, CoMs, joint axes (data's arrays) and end-effector poses
    (new arrays), in one compiled call (one entry point to load from the cache, not three)."""
    frames(model, data, q)
    body_coms(model, data)
    Rt, pt = tip_poses(model, data)
    return data.R, data.o, data.r, data.axis_w, Rt, pt


@jit
def tip_jacobian(model: ModelRef, data: Data, q: np.ndarray, k: int):
    """The 6 x nv Jacobian [J_T; J_R] of end effector k's point in the robot's velocity coordinates."""
    frames(model, data, q)
    _, pt = tip_poses(model, data)
    JT, JR = point_jacobian(model, data, model.tip_body[k], pt[k])
    idx = model.v_index
    J = np.empty((6, idx.shape[0]))
    for c in range(idx.shape[0]):
        for i in range(3):
            J[i, c] = JT[i, idx[c]]
            J[3 + i, c] = JR[i, idx[c]]
    return J


@jit
def point_jacobian(model: ModelRef, data: Data, b: int, point):
    """Translational (3, 6 + n_A) and rotational (3, 6 + n_A) Jacobians of a point fixed on body b (Eq. 9c-d).

    Columns follow the full velocity [v_0, omega_0, dtheta]: v_point = v_0 + omega_0 x (point - r_0)
    + sum_j z_j x (point - P_j) dtheta_j, omega_b = omega_0 + sum_j z_j dtheta_j, j over b's revolute
    ancestors; a prismatic ancestor j adds z_j dtheta_j to v_point alone.
    """
    o, z = data.o, data.axis_w
    nfull = BASE_DOF + model.parent.shape[0] - 1
    JT = np.zeros((3, nfull))
    JR = np.zeros((3, nfull))
    d0 = sub(point, o[0])
    for i in range(3):
        JT[i, i] = 1.0
        JR[i, 3 + i] = 1.0
    # omega_0 x d0 = -skew(d0) omega_0
    JT[0, 4], JT[0, 5] = d0[2], -d0[1]
    JT[1, 3], JT[1, 5] = -d0[2], d0[0]
    JT[2, 3], JT[2, 4] = d0[1], -d0[0]
    j = b
    while j > 0:
        zj = at(z, j)
        col = full_column(j)
        if model.joint_type[j] == PRISMATIC:
            for i in range(3):
                JT[i, col] = zj[i]
        else:
            t = cross(zj, sub(point, at(o, j)))
            for i in range(3):
                JT[i, col] = t[i]
                JR[i, col] = zj[i]
        j = model.parent[j]
    return JT, JR


@jit
def body_jacobians(model: ModelRef, data: Data, q: np.ndarray):
    """J_T (nb, 3, nv) of every CoM and J_R (nb, 3, nv) of every body, in the robot's velocity coordinates."""
    frames(model, data, q)
    body_coms(model, data)
    nb = model.parent.shape[0]
    idx = model.v_index
    JT = np.empty((nb, 3, idx.shape[0]))
    JR = np.empty((nb, 3, idx.shape[0]))
    for b in range(nb):
        T, W = point_jacobian(model, data, b, data.r[b])
        for c in range(idx.shape[0]):
            for i in range(3):
                JT[b, i, c] = T[i, idx[c]]
                JR[b, i, c] = W[i, idx[c]]
    return JT, JR


@jit
def configuration_rate(kind: int, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """dq/dt of the configuration from the velocity: the identity for a planar base; for a spatial one
    r_0' = v_0 and quat' = 1/2 [omega_0, 0] (x) quat, omega_0 in the inertial frame."""
    qd = np.empty((1, q.shape[0]))
    configuration_rate_into(kind, q, v, qd, 0)
    return qd[0]


@inlined
def configuration_rate_into(kind: int, q: np.ndarray, v: np.ndarray, qd: np.ndarray, row: int) -> None:
    """:func:`configuration_rate` into row ``row`` of the matrix qd (a row given, not a row view: in a compiled
    loop a view takes and drops a reference count)."""
    if kind == PLANAR:
        for i in range(v.shape[0]):
            qd[row, i] = v[i]
        return
    for i in range(3):
        qd[row, i] = v[i]
    x, y, z, w = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    qd[row, 3] = 0.5 * (wx * w + wy * z - wz * y)
    qd[row, 4] = 0.5 * (-wx * z + wy * w + wz * x)
    qd[row, 5] = 0.5 * (wx * y - wy * x + wz * w)
    qd[row, 6] = 0.5 * (-wx * x - wy * y - wz * z)
    for i in range(6, v.shape[0]):
        qd[row, i + 1] = v[i]


@inlined
def normalize_configuration(kind: int, q: np.ndarray) -> None:
    """Project a spatial base quaternion back to unit length (in place) after an integration step."""
    if kind != PLANAR:
        n = math.sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6])
        for i in range(3, 7):  # element by element (see base_pose)
            q[i] /= n


@jit
def configuration_error(kind: int, q_d: np.ndarray, q: np.ndarray) -> np.ndarray:
    """e = q_d - q in velocity coordinates; a spatial base's attitude error is the rotation vector of
    R_d R^T (inertial frame), which is q_d - q to first order."""
    if kind == PLANAR:
        return q_d - q
    nv = q.shape[0] - 1
    e = np.empty(nv)
    for i in range(nv):  # element by element (see base_pose)
        if not 3 <= i < 6:
            j = i if i < 3 else i + 1
            e[i] = q_d[j] - q[j]
    Rd = quat_to_rot(q_d[3], q_d[4], q_d[5], q_d[6])
    R = quat_to_rot(q[3], q[4], q[5], q[6])
    e[3], e[4], e[5] = rotation_vector(rot_mul_T(Rd, R))
    return e
