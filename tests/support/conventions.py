"""spacectl's state of a free base in Pinocchio's and MuJoCo's coordinates (docs/robots.md shows this file).

c is the base CoM in the root body's frame (zero for `spacectl urdf` and `spacectl mjcf`, whose root frame is
the base frame); R the base attitude (a planar base's: about z by its yaw). Each map gives the library's
(q, v) and T with v_lib = T dq; then H = T^T H_lib T, C = T^T (C_lib + H_lib dT dq), F = T^T tau_lib.
"""

import numpy as np

from spacectl.model.spatial import quat_to_rot


def skew(u: np.ndarray) -> np.ndarray:
    """[u]x, the matrix of u x ."""
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def to_pinocchio(q: np.ndarray, dq: np.ndarray, c: np.ndarray):
    """Free flyer: q_pin = [p, quat xyzw, theta], v_pin = [R^T dp, R^T w0, dtheta] (the root frame's local
    twist) with p = r0 - R c; returns (q_pin, v_pin, T, dT dq)."""
    R = quat_to_rot(*q[3:7])
    T = np.eye(len(dq))
    T[0:3, 0:3], T[0:3, 3:6], T[3:6, 3:6] = R.T, skew(c) @ R.T, R.T
    dT_dq = np.zeros(len(dq))
    dT_dq[0:3] = -R.T @ np.cross(dq[3:6], dq[0:3])
    return np.concatenate([q[0:3] - R @ c, q[3:]]), T @ dq, T, dT_dq


def to_mujoco(q: np.ndarray, dq: np.ndarray, c: np.ndarray):
    """Free joint: qpos = [p, quat wxyz, theta], qvel = [dp, R^T w0, dtheta] (the body origin's velocity,
    world; the angular velocity, body) with p = r0 - R c; returns (qpos, qvel, T, dT dq)."""
    R = quat_to_rot(*q[3:7])
    T = np.eye(len(dq))
    T[0:3, 3:6], T[3:6, 3:6] = skew(R @ c), R.T
    dT_dq = np.zeros(len(dq))
    dT_dq[0:3] = np.cross(np.cross(dq[3:6], R @ c), dq[3:6])
    return np.concatenate([q[0:3] - R @ c, [q[6]], q[3:6], q[7:]]), T @ dq, T, dT_dq


def ours(H_lib: np.ndarray, C_lib: np.ndarray, T: np.ndarray, dT_dq: np.ndarray):
    """spacectl's (H, C) of the library's, both at the same state."""
    return T.T @ H_lib @ T, T.T @ (C_lib + H_lib @ dT_dq)


def planar(q: np.ndarray, dq: np.ndarray, c: np.ndarray):
    """A planar base's R (about z), the root origin p = r0 - R c and its velocity dp = v0 + wz e_z x (-R c)."""
    R = np.array([[np.cos(q[2]), -np.sin(q[2]), 0.0], [np.sin(q[2]), np.cos(q[2]), 0.0], [0.0, 0.0, 1.0]])
    Rc = R @ c
    return R, q[0:2] - Rc[0:2], dq[0:2] + dq[2] * np.array([Rc[1], -Rc[0]])


def to_pinocchio_planar(q: np.ndarray, dq: np.ndarray, c: np.ndarray):
    """URDF planar joint: q_pin = [p_x, p_y, cos yaw, sin yaw, theta], v_pin = [R^T dp (x, y), wz, dtheta]
    (local, as the free flyer); returns (q_pin, v_pin, T, dT dq)."""
    R, p, _ = planar(q, dq, c)
    T = np.eye(len(dq))
    T[0:2, 0:2], T[0:2, 2] = R[0:2, 0:2].T, [c[1], -c[0]]
    dT_dq = np.zeros(len(dq))
    dT_dq[0:2] = -R[0:2, 0:2].T @ (dq[2] * np.array([-dq[1], dq[0]]))
    return np.concatenate([p, [np.cos(q[2]), np.sin(q[2])], q[3:]]), T @ dq, T, dT_dq


def to_mujoco_planar(q: np.ndarray, dq: np.ndarray, c: np.ndarray):
    """Slide x, slide y, hinge z at the body origin: qpos = [p_x, p_y, yaw, theta], qvel = [dp (x, y), wz,
    dtheta] (world); returns (qpos, qvel, T, dT dq)."""
    R, p, dp = planar(q, dq, c)
    Rc = R @ c
    T = np.eye(len(dq))
    T[0:2, 2] = [Rc[1], -Rc[0]]
    dT_dq = np.zeros(len(dq))
    dT_dq[0:2] = dq[2] ** 2 * Rc[0:2]
    return np.concatenate([p, q[2:]]), np.concatenate([dp, dq[2:]]), T, dT_dq
