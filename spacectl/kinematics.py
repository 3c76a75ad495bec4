"""Kinematics of a base with N serial arms (paper Section 2, Table 1, Eqs. 2-3, 9).

Everything is expressed in the inertial frame. For body b the kernels give its frame rotation R_b, its
frame origin o_b (the base CoM r_0 for the base, the joint position P_i for a link), its CoM r_b and, for a
link, the joint axis z_i = R_b e_z. Coordinates: q = [r_0, attitude, theta], the attitude being the yaw
angle for a planar base and the unit quaternion [x, y, z, w] for a spatial one; the velocity is
v = [v_0, omega_0, dtheta] with v_0 and omega_0 inertial (only v_x, v_y, omega_z for a planar base).
"""

from __future__ import annotations

import math

import numpy as np

from .model import COM, P_FIX, PLANAR, R_FIX, TIP_P, TIP_R
from .spatial import add, cross, jit, matvec, quat_to_rot, rotation_vector, row_times_flat, sub

__all__ = [
    "base_pose",
    "base_twist",
    "body_coms",
    "body_jacobians",
    "forward_kinematics",
    "frames",
    "full_index",
    "tip_jacobian",
    "tip_poses",
    "velocities",
]


@jit
def n_base_q(kind: int) -> int:
    return 3 if kind == PLANAR else 7


@jit
def n_base_v(kind: int) -> int:
    return 3 if kind == PLANAR else 6


@jit
def full_index(kind: int, n_joints: int) -> np.ndarray:
    """Positions of the robot's velocity coordinates inside the full [v_0 (3), omega_0 (3), dtheta] vector."""
    nb = n_base_v(kind)
    idx = np.empty(nb + n_joints, dtype=np.int64)
    if kind == PLANAR:
        idx[0], idx[1], idx[2] = 0, 1, 5
    else:
        for i in range(6):
            idx[i] = i
    for j in range(n_joints):
        idx[nb + j] = 6 + j
    return idx


@jit
def base_pose(kind: int, q: np.ndarray, R0: np.ndarray, r0: np.ndarray) -> None:
    """Write the base rotation R_0 and CoM position r_0 of configuration q into R0 and r0."""
    if kind == PLANAR:
        c, s = math.cos(q[2]), math.sin(q[2])
        R0[0, 0], R0[0, 1], R0[0, 2] = c, -s, 0.0
        R0[1, 0], R0[1, 1], R0[1, 2] = s, c, 0.0
        R0[2, 0], R0[2, 1], R0[2, 2] = 0.0, 0.0, 1.0
        r0[0], r0[1], r0[2] = q[0], q[1], 0.0
    else:
        R0[:, :] = quat_to_rot(q[3], q[4], q[5], q[6])
        r0[0], r0[1], r0[2] = q[0], q[1], q[2]


@jit
def base_twist(kind: int, v: np.ndarray):
    """(v_0, omega_0) as 3-tuples from the velocity vector."""
    if kind == PLANAR:
        return (v[0], v[1], 0.0), (0.0, 0.0, v[2])
    return (v[0], v[1], v[2]), (v[3], v[4], v[5])


@jit
def frames(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray):
    """Rotations R (nb, 3, 3) and origins o (nb, 3) of every body frame: forward kinematics along each arm."""
    nb = body.shape[0]
    R = np.empty((nb, 3, 3))
    o = np.empty((nb, 3))
    frames_into(kind, arms, body, q, R, o)
    return R, o


@jit
def frames_into(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray, R: np.ndarray, o: np.ndarray) -> None:
    """:func:`frames` writing into R and o."""
    base_pose(kind, q, R[0], o[0])
    nq0 = n_base_q(kind)
    for k in range(arms.shape[0]):
        first, count = arms[k, 0], arms[k, 1]
        for b in range(first, first + count):
            p = 0 if b == first else b - 1
            th = q[nq0 + b - 1]
            c, s = math.cos(th), math.sin(th)
            # R_b = R_p R_fix Rz(theta); o_b = o_p + R_p p_fix
            for i in range(3):
                a0, a1, a2 = row_times_flat(R[p], i, body[b], R_FIX)
                R[b, i, 0] = a0 * c + a1 * s
                R[b, i, 1] = -a0 * s + a1 * c
                R[b, i, 2] = a2
                o[b, i] = (
                    o[p, i]
                    + R[p, i, 0] * body[b, P_FIX]
                    + R[p, i, 1] * body[b, P_FIX + 1]
                    + R[p, i, 2] * body[b, P_FIX + 2]
                )


@jit
def body_coms(body: np.ndarray, R: np.ndarray, o: np.ndarray) -> np.ndarray:
    """CoM positions r_b = o_b + R_b c_b (r_0 and r_i of Table 1)."""
    r = np.empty((body.shape[0], 3))
    body_coms_into(body, R, o, r)
    return r


@jit
def body_coms_into(body: np.ndarray, R: np.ndarray, o: np.ndarray, r: np.ndarray) -> None:
    for b in range(body.shape[0]):
        c = (body[b, COM], body[b, COM + 1], body[b, COM + 2])
        r[b] = add(o[b], matvec(R[b], c))


@jit
def velocities(kind: int, arms: np.ndarray, R: np.ndarray, o: np.ndarray, r: np.ndarray, v: np.ndarray):
    """Angular velocities w (nb, 3) and CoM velocities vc (nb, 3): the outward recursion, Eqs. 10-11."""
    w = np.empty((R.shape[0], 3))
    vc = np.empty((R.shape[0], 3))
    velocities_into(kind, arms, R, o, r, v, w, vc)
    return w, vc


@jit
def velocities_into(
    kind: int,
    arms: np.ndarray,
    R: np.ndarray,
    o: np.ndarray,
    r: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    vc: np.ndarray,
) -> None:
    v0, w0 = base_twist(kind, v)
    w[0] = w0
    vc[0] = v0
    nv0 = n_base_v(kind)
    for k in range(arms.shape[0]):
        first, count = arms[k, 0], arms[k, 1]
        for b in range(first, first + count):
            p = 0 if b == first else b - 1
            dth = v[nv0 + b - 1]
            z = (R[b, 0, 2], R[b, 1, 2], R[b, 2, 2])
            b_prev = sub(o[b], r[p])  # b_{i-1}: CoM of the parent to joint i
            a_i = sub(r[b], o[b])  # a_i: joint i to CoM i
            wi = (w[p, 0] + z[0] * dth, w[p, 1] + z[1] * dth, w[p, 2] + z[2] * dth)
            w[b] = wi
            vc[b] = add(add(vc[p], cross(w[p], b_prev)), cross(wi, a_i))


@jit
def tip_poses(arms: np.ndarray, tips: np.ndarray, R: np.ndarray, o: np.ndarray):
    """End-effector rotations (N, 3, 3) and positions P_E (N, 3)."""
    n = arms.shape[0]
    Rt = np.empty((n, 3, 3))
    pt = np.empty((n, 3))
    for k in range(n):
        last = arms[k, 0] + arms[k, 1] - 1
        Rf = tips[k, TIP_R : TIP_R + 9].reshape((3, 3))
        for i in range(3):
            for j in range(3):
                Rt[k, i, j] = R[last, i, 0] * Rf[0, j] + R[last, i, 1] * Rf[1, j] + R[last, i, 2] * Rf[2, j]
        pt[k] = add(o[last], matvec(R[last], (tips[k, TIP_P], tips[k, TIP_P + 1], tips[k, TIP_P + 2])))
    return Rt, pt


@jit
def forward_kinematics(kind: int, arms: np.ndarray, body: np.ndarray, tips: np.ndarray, q: np.ndarray):
    """(R, o, r, R_E, P_E): body frames, origins, CoMs and end-effector poses, in one compiled call (one
    entry point to load from the cache, not three)."""
    R, o = frames(kind, arms, body, q)
    Rt, pt = tip_poses(arms, tips, R, o)
    return R, o, body_coms(body, R, o), Rt, pt


@jit
def tip_jacobian(kind: int, arms: np.ndarray, body: np.ndarray, tips: np.ndarray, q: np.ndarray, k: int):
    """The 6 x nv Jacobian [J_T; J_R] of arm k's end-effector point in the robot's velocity coordinates."""
    R, o = frames(kind, arms, body, q)
    _, pt = tip_poses(arms, tips, R, o)
    last = arms[k, 0] + arms[k, 1] - 1
    JT, JR = point_jacobian(kind, arms, R, o, last, pt[k])
    idx = full_index(kind, body.shape[0] - 1)
    J = np.empty((6, idx.shape[0]))
    for c in range(idx.shape[0]):
        for i in range(3):
            J[i, c] = JT[i, idx[c]]
            J[3 + i, c] = JR[i, idx[c]]
    return J


@jit
def point_jacobian(kind: int, arms: np.ndarray, R: np.ndarray, o: np.ndarray, b: int, point):
    """Translational (3, 6 + n_A) and rotational (3, 6 + n_A) Jacobians of a point fixed on body b (Eq. 9c-d).

    Columns follow the full velocity [v_0, omega_0, dtheta]: v_point = v_0 + omega_0 x (point - r_0)
    + sum_j z_j x (point - P_j) dtheta_j, omega_b = omega_0 + sum_j z_j dtheta_j.
    """
    nfull = 6 + R.shape[0] - 1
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
    if b == 0:
        return JT, JR
    first = b
    for k in range(arms.shape[0]):
        if arms[k, 0] <= b < arms[k, 0] + arms[k, 1]:
            first = arms[k, 0]
    for j in range(first, b + 1):
        z = (R[j, 0, 2], R[j, 1, 2], R[j, 2, 2])
        t = cross(z, sub(point, o[j]))
        for i in range(3):
            JT[i, 5 + j] = t[i]
            JR[i, 5 + j] = z[i]
    return JT, JR


@jit
def body_jacobians(kind: int, arms: np.ndarray, body: np.ndarray, q: np.ndarray):
    """J_T (nb, 3, nv) of every CoM and J_R (nb, 3, nv) of every body, in the robot's velocity coordinates."""
    R, o = frames(kind, arms, body, q)
    r = body_coms(body, R, o)
    nb = body.shape[0]
    idx = full_index(kind, nb - 1)
    JT = np.empty((nb, 3, idx.shape[0]))
    JR = np.empty((nb, 3, idx.shape[0]))
    for b in range(nb):
        T, W = point_jacobian(kind, arms, R, o, b, r[b])
        for c in range(idx.shape[0]):
            for i in range(3):
                JT[b, i, c] = T[i, idx[c]]
                JR[b, i, c] = W[i, idx[c]]
    return JT, JR


@jit
def configuration_rate(kind: int, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """dq/dt of the configuration from the velocity: the identity for a planar base; for a spatial one
    r_0' = v_0 and quat' = 1/2 [omega_0, 0] (x) quat, omega_0 in the inertial frame."""
    qd = np.empty(q.shape[0])
    configuration_rate_into(kind, q, v, qd)
    return qd


@jit
def configuration_rate_into(kind: int, q: np.ndarray, v: np.ndarray, qd: np.ndarray) -> None:
    """:func:`configuration_rate` writing into qd."""
    if kind == PLANAR:
        for i in range(v.shape[0]):
            qd[i] = v[i]
        return
    for i in range(3):
        qd[i] = v[i]
    x, y, z, w = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    qd[3] = 0.5 * (wx * w + wy * z - wz * y)
    qd[4] = 0.5 * (-wx * z + wy * w + wz * x)
    qd[5] = 0.5 * (wx * y - wy * x + wz * w)
    qd[6] = 0.5 * (-wx * x - wy * y - wz * z)
    for i in range(6, v.shape[0]):
        qd[i + 1] = v[i]


@jit
def normalize_configuration(kind: int, q: np.ndarray) -> None:
    """Project a spatial base quaternion back to unit length (in place) after an integration step."""
    if kind != PLANAR:
        n = math.sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6])
        q[3:7] /= n


@jit
def configuration_error(kind: int, q_d: np.ndarray, q: np.ndarray) -> np.ndarray:
    """e = q_d - q in velocity coordinates; a spatial base's attitude error is the rotation vector of
    R_d R^T (inertial frame), which is q_d - q to first order."""
    if kind == PLANAR:
        return q_d - q
    nv = q.shape[0] - 1
    e = np.empty(nv)
    e[0:3] = q_d[0:3] - q[0:3]
    Rd = quat_to_rot(q_d[3], q_d[4], q_d[5], q_d[6])
    R = quat_to_rot(q[3], q[4], q[5], q[6])
    e[3], e[4], e[5] = rotation_vector(Rd @ R.T)
    e[6:] = q_d[7:] - q[7:]
    return e
