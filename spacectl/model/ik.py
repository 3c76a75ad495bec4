"""Inverse kinematics of one arm to an end-effector pose with the base held (Section 4: grasp targets).

Planar arms of three revolute joints whose axes all point along +z have a closed form that keeps the elbow sign of
the starting pose; every other arm uses damped least squares on the pose error, started from that pose.
"""

from __future__ import annotations

import math

import numpy as np

from .robot import Robot
from .spatial import rotation_vector
from .tree import REVOLUTE

__all__ = ["IKError", "solve_ik"]


class IKError(ValueError):
    """The target cannot be reached (out of reach, or the solver did not converge)."""


def solve_ik(
    robot: Robot,
    q: np.ndarray,
    arm: str,
    tip: np.ndarray,
    attitude: np.ndarray | float | None = None,
    *,
    tol: float = 1e-12,
) -> np.ndarray:
    """Joint angles of ``arm`` putting its tip at ``tip`` with ``attitude``, the rest of q held.

    ``attitude`` is the absolute EE angle (rad) for a planar robot, a 3x3 rotation matrix for a spatial one,
    or None to constrain the position only. Returns the arm's joint angles.
    """
    q = np.asarray(q, dtype=float)
    tip = np.asarray(tip, dtype=float)
    if robot.kind == "planar" and attitude is not None and _planar_3r(robot, q, arm):
        return _planar_3r_closed_form(robot, q, arm, tip[:2], float(attitude))
    return _damped_least_squares(robot, q, arm, tip, attitude, tol)


def _arm_q(robot: Robot, arm: str) -> slice:
    s = robot.arm_dofs(arm)
    shift = robot.nq - robot.nv
    return slice(s.start + shift, s.stop + shift)


def _planar_3r(robot: Robot, q: np.ndarray, arm: str) -> bool:
    sl = robot.arm_dofs(arm)
    if sl.stop - sl.start != 3:
        return False
    links = slice(sl.start - robot.n_base + 1, sl.stop - robot.n_base + 1)  # the arm's bodies
    if np.any(robot.model.joint_type[links] != REVOLUTE):
        return False
    axes = robot.forward_kinematics(q).joint_axes[sl.start - robot.n_base : sl.stop - robot.n_base]
    return bool(np.allclose(axes, [0.0, 0.0, 1.0], atol=1e-12))


def _angle(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


def _planar_3r_closed_form(robot: Robot, q: np.ndarray, arm: str, tip: np.ndarray, phi: float) -> np.ndarray:
    """Closed-form planar 3R solution from the arm's geometry at zero joint angles (base held)."""
    qs = _arm_q(robot, arm)
    q0 = q.copy()
    q0[qs] = 0.0
    kin = robot.forward_kinematics(q0)
    b = robot.arm_dofs(arm).start - robot.n_base  # index of the arm's first link among the links
    P = kin.joint_positions[b : b + 3, :2]
    R_tip, p_tip = kin.tip(arm)
    d1, d2, d3 = P[1] - P[0], P[2] - P[1], p_tip[:2] - P[2]
    l1, l2 = float(np.hypot(*d1)), float(np.hypot(*d2))
    beta1, beta2 = _angle(d1), _angle(d2)
    s = phi - _angle(R_tip[:2, 0])  # theta_1 + theta_2 + theta_3
    c, sn = math.cos(s), math.sin(s)
    wrist = tip - np.array([c * d3[0] - sn * d3[1], sn * d3[0] + c * d3[1]])
    D = wrist - P[0]
    dist = float(np.hypot(*D))
    cos_w = (dist**2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    if abs(cos_w) > 1.0:
        raise IKError(
            f"{arm}: target out of reach: wrist {dist:.4g} m from joint 1, "
            f"reach is [{abs(l1 - l2):.4g}, {l1 + l2:.4g}] m"
        )
    theta_now = q[qs]
    w_now = theta_now[1] + beta2 - beta1
    elbow = 1.0 if math.sin(w_now) >= 0.0 else -1.0
    w = elbow * math.acos(min(1.0, cos_w))
    u = _angle(D) - math.atan2(l2 * math.sin(w), l1 + l2 * math.cos(w))
    th1 = u - beta1
    th2 = w - beta2 + beta1
    th3 = s - th1 - th2
    theta = np.array([th1, th2, th3])
    return theta_now + np.array([_wrap(t - tn) for t, tn in zip(theta, theta_now, strict=True)])


def _pose_error(robot: Robot, q: np.ndarray, arm: str, tip: np.ndarray, attitude) -> np.ndarray:
    R, p = robot.forward_kinematics(q).tip(arm)
    dp = tip - p[: tip.shape[0]]
    if tip.shape[0] == 2:
        dp = np.array([dp[0], dp[1], 0.0])
    if attitude is None:
        return dp
    if robot.kind == "planar":
        return np.array([dp[0], dp[1], _wrap(float(attitude) - _angle(R[:2, 0]))])
    rot = rotation_vector(np.ascontiguousarray(np.asarray(attitude) @ R.T))  # rotation still to go, inertial
    return np.concatenate([dp, rot])


def _damped_least_squares(robot, q, arm, tip, attitude, tol, iterations: int = 200) -> np.ndarray:
    qs, vs = _arm_q(robot, arm), robot.arm_dofs(arm)
    x = q.copy()
    rows = [0, 1, 2] if attitude is None else ([0, 1, 5] if robot.kind == "planar" else list(range(6)))
    if robot.kind == "planar" and attitude is None:
        rows = [0, 1]
    for _ in range(iterations):
        err = _pose_error(robot, x, arm, tip, attitude)[: len(rows)]
        if np.linalg.norm(err) < tol:
            return x[qs]
        J = robot.tip_jacobian(x, arm)[rows][:, vs]
        lam = 1e-6 + 1e-2 * min(1.0, float(np.linalg.norm(err)))
        step = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(len(rows)), err)
        x[qs] += step
    residual = float(np.linalg.norm(_pose_error(robot, x, arm, tip, attitude)[: len(rows)]))
    raise IKError(f"{arm}: target out of reach (pose error {residual:.3g} after {iterations} iterations)")
