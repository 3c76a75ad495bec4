"""Inverse kinematics to end-effector goals with the base held (Section 4: grasp targets).

A :class:`Goal` names an end effector (a tip; a single-tip arm's is named after its arm) and asks for its
position (x, y on a planar robot, x, y, z on a spatial one) and, optionally, its attitude (the absolute angle
planar, a rotation matrix spatial): 2 + 1 or 3 + 3 task coordinates. The joints that move are those on the
path from the base to the tip; the base and every other joint are held.

- A goal asking for more task coordinates than its path has free joints cannot be reached in general (a
  point in space by two joints): it is refused before any iteration (:func:`solve_goals`).
- Goals whose paths share joints (a torso carrying two arms) are solved together, as one stacked
  least-squares problem over the union of their joints; goals that share none are solved apart, each from
  the same starting posture.
- Redundancy (more free joints than task coordinates) is resolved by the posture nearest the starting one
  theta_0 in joint coordinates (rad, m for a prismatic joint): theta* minimises 1/2 |theta - theta_0|^2
  subject to the goals, so to first order (I - J^+ J)(theta* - theta_0) = 0, the null-space component of
  the gradient vanishes. It does not depend on the solver's damping, is the smallest joint motion the
  quintic reference has to make, and is checkable. It is a local minimum: the nearest posture on the part
  of the solution set the solver reaches from theta_0 (Levenberg-Marquardt on the task error, then steps
  along the null space; :func:`_nearest_posture`). Revolute joints end within pi of theta_0.
- Planar arms of three revolute joints about +z (the paper's) with an attitude goal keep their closed form,
  which keeps the elbow sign of the starting pose.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .robot import Robot
from .spatial import rotation_vector
from .tree import REVOLUTE

__all__ = ["Goal", "IKError", "path_dofs", "solve_goals", "solve_ik"]

TASK_TOL = 1e-12
"""|e| at which the goals are reached (m and rad, stacked)."""
NULL_TOL = 1e-11
"""|(I - J^+ J)(theta - theta_0)| at which a redundant solution is the nearest posture (rad, m)."""
MAX_STEP = 0.5
"""The largest joint step (rad, m)."""
LM_START, LM_MIN, LM_MAX = 1e-2, 1e-9, 1e8
"""The Levenberg-Marquardt damping: its start, its floor, and the value at which no step lowers |e|."""
ITERATIONS = 500
STALL = 25
"""Levenberg-Marquardt steps in a row over which |e| must fall by a millionth of itself, or the goal is out
of reach."""


class IKError(ValueError):
    """One or more goals cannot be reached; ``problems`` holds (tip name, message) for each."""

    def __init__(self, problems: Sequence[tuple[str, str]]):
        self.problems = tuple(problems)
        super().__init__("; ".join(f"{tip}: {msg}" for tip, msg in self.problems))


@dataclass(frozen=True, eq=False)
class Goal:
    """An end effector's target: ``position`` inertial (2 planar, 3 spatial), ``attitude`` the absolute angle
    (rad, planar), a 3 x 3 rotation (spatial) or None for a position-only goal."""

    tip: str
    position: np.ndarray
    attitude: float | np.ndarray | None = None

    def rows(self, planar: bool) -> list[int]:
        """Its task coordinates, as rows of the 6-D [position; rotation] error and tip Jacobian."""
        position = [0, 1] if planar else [0, 1, 2]
        if self.attitude is None:
            return position
        return position + ([5] if planar else [3, 4, 5])

    def asks(self, planar: bool) -> str:
        """What the goal asks for, in words."""
        if self.attitude is None:
            return "a position in the plane" if planar else "a position in space"
        return "a position and an attitude in the plane" if planar else "a position and an orientation"


# -- the robot's end effectors (named after their arm until the tree API gives tips of their own) ----------
def path_dofs(robot: Robot, tip: str) -> np.ndarray:
    """The velocity indices of the joints on the path from the base to ``tip``, base to tip."""
    return np.asarray(robot.tip_dofs(tip), dtype=int)


# -- solving -------------------------------------------------------------------------------------------
def solve_ik(
    robot: Robot,
    q: np.ndarray,
    tip: str,
    position: np.ndarray,
    attitude: np.ndarray | float | None = None,
) -> np.ndarray:
    """The values of the joints on ``tip``'s path putting it at ``position`` with ``attitude``, the rest of q
    held (:func:`solve_goals` for one goal)."""
    x = solve_goals(robot, q, [Goal(tip, np.asarray(position, float), attitude)])
    return x[path_dofs(robot, tip) + (robot.nq - robot.nv)]


def solve_goals(robot: Robot, q: np.ndarray, goals: Sequence[Goal], *, held: Iterable[int] = ()) -> np.ndarray:
    """The configuration reaching every goal from ``q``: the joints on the goals' paths moved, the base, the
    joints in ``held`` (velocity indices) and all others as in ``q``. Raises :class:`IKError` naming each goal
    that is under-specified (checked before iterating) or was not reached (with the closest pose found)."""
    q = np.asarray(q, dtype=float)
    held = frozenset(int(i) for i in held)
    planar = robot.kind == "planar"
    paths = {g.tip: [int(i) for i in path_dofs(robot, g.tip) if int(i) not in held] for g in goals}
    problems = [(g.tip, msg) for g in goals if (msg := _too_few_joints(robot, g, paths[g.tip], held, planar))]
    if problems:
        raise IKError(problems)
    x = q.copy()
    shift = robot.nq - robot.nv
    for group in _groups(goals, paths):
        free = sorted({i for g in group for i in paths[g.tip]})
        m = sum(len(g.rows(planar)) for g in group)
        if len(free) < m:
            names = ", ".join(g.tip for g in group)
            msg = (
                f"the goals of {names} share joints: together they ask for {m} task coordinates of "
                f"{len(free)} joints; give joints_deg for one of them"
            )
            problems.extend((g.tip, msg) for g in group)
            continue
        try:
            if len(group) == 1 and _planar_3r(robot, q, group[0], free):
                theta = _planar_3r_closed_form(robot, q, group[0], np.asarray(free))
            else:
                theta = _nearest_posture(robot, q, group, np.asarray(free))
        except IKError as exc:
            problems.extend(exc.problems)
            continue
        x[np.asarray(free) + shift] = theta
    if problems:
        raise IKError(problems)
    return x


def _too_few_joints(robot: Robot, goal: Goal, free: list[int], held: frozenset[int], planar: bool) -> str | None:
    """Why a goal cannot be reached in general, said up front: more task coordinates than free joints."""
    m = len(goal.rows(planar))
    n = len(free)
    if n >= m:
        return None
    names = ", ".join(robot.dof_names[i] for i in free) or "none"
    fixed = sum(1 for i in path_dofs(robot, goal.tip) if int(i) in held)
    if fixed:
        names += f"; {fixed} more set by joints_deg"
    n_pos = 2 if planar else 3
    where = "in the plane" if planar else "in space"
    what = "pose" if goal.attitude is not None else "point"
    also = ""
    if goal.attitude is not None and n >= n_pos:
        also = f"a position-only goal (leave out {'attitude_deg' if planar else 'rpy_deg'}) or "
    return (
        f"the path to {goal.tip} has {n} free joints ({names}) and the goal asks for {m} task coordinates "
        f"({goal.asks(planar)}): {n} joints cannot reach an arbitrary {what} {where}; give {also}joints_deg"
    )


def _groups(goals: Sequence[Goal], paths: dict[str, list[int]]) -> list[list[Goal]]:
    """The goals in groups whose paths share joints (connected through shared joints), in goal order."""
    groups: list[tuple[set[int], list[Goal]]] = []
    for g in goals:
        joints, members = set(paths[g.tip]), [g]
        for other in [grp for grp in groups if grp[0] & joints]:
            groups.remove(other)
            joints |= other[0]
            members = [*other[1], *members]
        groups.append((joints, members))
    order = {g.tip: k for k, g in enumerate(goals)}
    return sorted((sorted(m, key=lambda g: order[g.tip]) for _, m in groups), key=lambda m: order[m[0].tip])


def _pose_error(robot: Robot, q: np.ndarray, goal: Goal) -> np.ndarray:
    """[position still to go; rotation still to go] (inertial, 6), 0 where the goal asks for nothing."""
    R, p = robot.forward_kinematics(q).tip(goal.tip)
    dp = np.zeros(3)
    n = goal.position.shape[0]
    dp[:n] = goal.position - p[:n]
    rot = np.zeros(3)
    if goal.attitude is not None and robot.kind == "planar":
        rot[2] = _wrap(float(goal.attitude) - _angle(R[:2, 0]))
    elif goal.attitude is not None:
        rot[:] = rotation_vector(np.ascontiguousarray(np.asarray(goal.attitude) @ R.T))  # inertial
    return np.concatenate([dp, rot])


def _nearest_posture(robot: Robot, q: np.ndarray, group: list[Goal], free: np.ndarray) -> np.ndarray:
    """The free joints' values reaching every goal of the group nearest q's (see the module docstring).

    Levenberg-Marquardt steps on the task error e, each at most MAX_STEP long and taken only if it lowers |e|
    (else with more damping), until the goals are met (|e| < TASK_TOL); from there a step along the null
    space, -alpha (I - J^+ J)(theta - theta_0), alpha by Barzilai-Borwein from the last two postures meeting
    the goals (1 at first; quartered when a step brought it neither nearer theta_0 nor flatter), and back to
    the goals. Revolute joints are taken within pi of theta_0 (the same pose, a nearer posture)."""
    planar = robot.kind == "planar"
    cols = free + (robot.nq - robot.nv)
    turns = robot.model.joint_type[free - robot.n_base + 1] == REVOLUTE  # body b + 1 is link b
    theta0 = q[cols].copy()
    m = sum(len(g.rows(planar)) for g in group)
    redundant = free.shape[0] > m

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, float]:
        e = np.concatenate([_pose_error(robot, x, g)[g.rows(planar)] for g in group])
        return e, float(np.linalg.norm(e))

    def jacobian(x: np.ndarray) -> np.ndarray:
        return np.vstack([robot.tip_jacobian(x, g.tip)[g.rows(planar)][:, free] for g in group])

    def bounded(step: np.ndarray) -> np.ndarray:
        size = float(np.linalg.norm(step))
        return step if size <= MAX_STEP else step * (MAX_STEP / size)

    def damped(J: np.ndarray, e: np.ndarray, lam: float) -> np.ndarray:
        return bounded(J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(m), e))

    x = q.copy()
    e, norm_e = evaluate(x)
    lam, alpha = LM_START, 1.0
    met: tuple[np.ndarray, np.ndarray, float] | None = None  # the nearest posture yet meeting the goals: theta, g, |d|
    far: list[float] = []  # |e| since the last posture meeting the goals
    for _ in range(ITERATIONS):
        if norm_e < TASK_TOL:  # the goals met: toward theta_0 along the null space
            theta = theta0 + np.where(
                turns, np.remainder(x[cols] - theta0 + math.pi, 2 * math.pi) - math.pi, x[cols] - theta0
            )
            dist = float(np.linalg.norm(theta - theta0))
            if not redundant:
                return theta
            g = _null_component(jacobian(x), theta - theta0)
            norm_g = float(np.linalg.norm(g))
            if norm_g < NULL_TOL:
                return theta
            if met is not None and dist >= met[2] and norm_g >= float(np.linalg.norm(met[1])):
                alpha *= 0.25  # the last step along the null space brought it neither nearer nor flatter
            else:
                if met is not None:
                    s, y = theta - met[0], g - met[1]
                    alpha = float(s @ s) / float(s @ y) if float(s @ y) > 0.0 else alpha
                met = (theta, g, dist)
            if alpha * float(np.linalg.norm(met[1])) < NULL_TOL:
                return met[0]  # no step along the null space brings it nearer
            x[cols] = met[0] - bounded(alpha * met[1])
            e, norm_e = evaluate(x)
            far.clear()
            continue
        J = jacobian(x)  # Levenberg-Marquardt on the task error
        while lam < LM_MAX:
            trial = x.copy()
            trial[cols] += damped(J, e, lam)
            trial_e, trial_norm = evaluate(trial)
            if trial_norm < norm_e:
                x, e, norm_e, lam = trial, trial_e, trial_norm, max(lam / 3.0, LM_MIN)
                break
            lam *= 4.0
        else:
            break  # no step lowers the error: a local minimum of |e|
        far.append(norm_e)
        if len(far) > STALL and norm_e > (1.0 - 1e-6) * far[-STALL - 1]:
            break  # the error no longer falls
    if met is not None:
        return met[0]  # the goals met; the nearest posture only as closely as the iterations allowed
    raise IKError([(goal.tip, _not_reached(robot, x, goal, group, free)) for goal in group])


def _null_component(J: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(I - J^+ J) d: d less its part in the row space of J (by the normal equations where J has full row
    rank, the pseudo-inverse where it has not)."""
    try:
        return d - J.T @ np.linalg.solve(J @ J.T, J @ d)
    except np.linalg.LinAlgError:
        return d - np.linalg.pinv(J) @ (J @ d)


def _not_reached(robot: Robot, x: np.ndarray, goal: Goal, group: list[Goal], free: np.ndarray) -> str:
    """A goal not reached: the closest pose found, the joints and task coordinates, the alternatives."""
    planar = robot.kind == "planar"
    e = _pose_error(robot, x, goal)
    off = f"{np.linalg.norm(e[:3]):.4g} m from the goal's position"
    if goal.attitude is not None:
        off += f" and {math.degrees(float(np.linalg.norm(e[3:]))):.4g} deg from its attitude"
    n, m = len(path_dofs(robot, goal.tip)), len(goal.rows(planar))
    shared = f", solved with {', '.join(g.tip for g in group if g is not goal)}" if len(group) > 1 else ""
    J = np.vstack([robot.tip_jacobian(x, g.tip)[g.rows(planar)][:, free] for g in group])
    sv = np.linalg.svd(J, compute_uv=False)
    rank = int(np.sum(sv > 1e-9 * sv[0])) if sv.size and sv[0] > 0 else 0
    singular = (
        f"; there its joints move the tip in {rank} of the {J.shape[0]} asked directions" if rank < J.shape[0] else ""
    )
    also = ""
    if goal.attitude is not None:
        also = f"a position-only goal (leave out {'attitude_deg' if planar else 'rpy_deg'}) or "
    return (
        f"not reached: the closest pose found is {off} ({goal.tip}: {n} joints on its path, {m} task "
        f"coordinates{shared}){singular}; give {also}joints_deg instead"
    )


# -- the paper's planar 3R arms ------------------------------------------------------------------------
def _planar_3r(robot: Robot, q: np.ndarray, goal: Goal, free: list[int]) -> bool:
    """Whether the closed form applies: a planar attitude goal on a path of exactly three revolute joints
    about +z, none held."""
    if robot.kind != "planar" or goal.attitude is None:
        return False
    path = path_dofs(robot, goal.tip)
    if path.shape[0] != 3 or list(path) != free:
        return False
    links = path - robot.n_base
    if np.any(robot.model.joint_type[links + 1] != REVOLUTE):  # body b + 1 is link b
        return False
    axes = robot.forward_kinematics(q).joint_axes[links]
    return bool(np.allclose(axes, [0.0, 0.0, 1.0], atol=1e-12))


def _angle(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


def _planar_3r_closed_form(robot: Robot, q: np.ndarray, goal: Goal, path: np.ndarray) -> np.ndarray:
    """Closed-form planar 3R solution from the arm's geometry at zero joint angles (base held)."""
    qs = path + (robot.nq - robot.nv)
    tip, phi = goal.position[:2], float(goal.attitude)
    q0 = q.copy()
    q0[qs] = 0.0
    kin = robot.forward_kinematics(q0)
    P = kin.joint_positions[path - robot.n_base, :2]
    R_tip, p_tip = kin.tip(goal.tip)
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
        lo, hi = abs(l1 - l2), l1 + l2
        raise IKError(
            [
                (
                    goal.tip,
                    f"target out of reach: wrist {dist:.4g} m from joint 1, reach is [{lo:.4g}, {hi:.4g}] m: "
                    f"the closest pose is {abs(dist - min(max(dist, lo), hi)):.4g} m from the goal's position "
                    f"with its attitude ({goal.tip}: 3 joints on its path, 3 task coordinates); give "
                    "a position-only goal (leave out attitude_deg) or joints_deg instead",
                )
            ]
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
