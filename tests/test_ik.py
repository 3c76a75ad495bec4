"""Inverse kinematics to end-effector goals (spacectl/model/ik.py): pose goals on the 7- and 6-joint arms of the
spatial robot and the paper's planar arms, targets made by forward kinematics of known joint angles, the
redundancy rule (the posture nearest the initial one, to first order), and goals refused or not reached."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import PAPER_Q0

from spacectl import Robot
from spacectl.model import ik
from spacectl.model.ik import Goal, IKError, path_dofs, solve_goals
from spacectl.model.spatial import rotation_vector

# the shipped spatial scenario's initial posture (scenarios/spatial/three_arm_capture.yaml)
SPATIAL_JOINTS_DEG = {
    "left": [0.0, -30.0, 0.0, 60.0, 0.0, 40.0, 0.0],
    "right": [0.0, -20.0, 40.0, 0.0, 30.0, 0.0],
    "short": [0.0, 30.0, -60.0, 30.0],
}


@pytest.fixture(scope="module")
def spatial_q0(spatial_robot: Robot) -> np.ndarray:
    joints = {arm: np.radians(v) for arm, v in SPATIAL_JOINTS_DEG.items()}
    return spatial_robot.configuration([0.1, -0.2, 0.3], [0.0, 0.0, np.sin(0.1), np.cos(0.1)], joints)


def moved(robot: Robot, q: np.ndarray, tip: str, rng: np.random.Generator, scale: float) -> np.ndarray:
    """q with the joints on ``tip``'s path turned by random angles of about ``scale`` rad."""
    out = q.copy()
    cols = path_dofs(robot, tip) + (robot.nq - robot.nv)
    out[cols] += rng.normal(scale=scale, size=cols.shape[0])
    return out


def pose_goal(robot: Robot, q: np.ndarray, tip: str, attitude: bool = True) -> Goal:
    """The goal that ``tip`` has at q: made by forward kinematics."""
    R, p = robot.forward_kinematics(q).tip(tip)
    if robot.kind == "planar":
        return Goal(tip, p[:2], float(np.arctan2(R[1, 0], R[0, 0])) if attitude else None)
    return Goal(tip, p, R if attitude else None)


def assert_reached(robot: Robot, q: np.ndarray, goal: Goal, tol: float = 1e-10) -> None:
    R, p = robot.forward_kinematics(q).tip(goal.tip)
    n = goal.position.shape[0]
    assert np.max(np.abs(p[:n] - goal.position)) < tol
    if goal.attitude is not None and robot.kind == "planar":
        assert abs(np.remainder(np.arctan2(R[1, 0], R[0, 0]) - goal.attitude + np.pi, 2 * np.pi) - np.pi) < tol
    elif goal.attitude is not None:
        assert np.linalg.norm(rotation_vector(np.ascontiguousarray(goal.attitude @ R.T))) < tol


def null_space_gradient(robot: Robot, q: np.ndarray, q0: np.ndarray, goals: list[Goal], free: np.ndarray):
    """The gradient of 1/2 |theta - theta_0|^2 projected on the null space of the stacked task Jacobian,
    the null space taken from its SVD (not from the solver's pseudo-inverse)."""
    planar = robot.kind == "planar"
    J = np.vstack([robot.tip_jacobian(q, g.tip)[g.rows(planar)][:, free] for g in goals])
    _, sv, Vt = np.linalg.svd(J)
    assert sv[-1] > 1e-6 * sv[0]  # the solution is not singular: its null space is well defined
    null = Vt[J.shape[0] :]
    cols = free + (robot.nq - robot.nv)
    return null.T @ (null @ (q[cols] - q0[cols]))


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("scale", [0.3, 0.8])
def test_seven_joint_arm_reaches_a_pose_nearest_the_initial_posture(spatial_robot, spatial_q0, seed, scale):
    """A 6-D pose on the 7-joint arm: reached to 1e-10 m / rad, the only joints moved those of the arm, and
    the redundancy resolved as documented: the null-space component of the gradient of |theta - theta_0|^2
    vanishes (a local minimum of the distance), and for a near target the posture found is nearer than the
    one the target was made from."""
    rng = np.random.default_rng(seed)
    target_q = moved(spatial_robot, spatial_q0, "left", rng, scale)
    goal = pose_goal(spatial_robot, target_q, "left")
    q = solve_goals(spatial_robot, spatial_q0, [goal])
    assert_reached(spatial_robot, q, goal)
    cols = path_dofs(spatial_robot, "left") + (spatial_robot.nq - spatial_robot.nv)
    others = np.setdiff1d(np.arange(spatial_robot.nq), cols)
    np.testing.assert_array_equal(q[others], spatial_q0[others])  # base and other arms held
    g = null_space_gradient(spatial_robot, q, spatial_q0, [goal], path_dofs(spatial_robot, "left"))
    assert np.linalg.norm(g) < 1e-9
    assert not np.allclose(q[cols], target_q[cols], atol=1e-6)  # redundant: not merely the made-from angles
    if scale < 0.5:  # a local minimum: nearer than the made-from posture when that one is near theta_0
        assert np.linalg.norm(q[cols] - spatial_q0[cols]) < np.linalg.norm(target_q[cols] - spatial_q0[cols])


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_six_joint_arm_reaches_a_pose(spatial_robot, spatial_q0, seed):
    """A 6-D pose on the 6-joint arm (no redundancy): reached to 1e-10, the angles it was made from found."""
    rng = np.random.default_rng(seed)
    target_q = moved(spatial_robot, spatial_q0, "right", rng, 0.3)
    goal = pose_goal(spatial_robot, target_q, "right")
    q = solve_goals(spatial_robot, spatial_q0, [goal])
    assert_reached(spatial_robot, q, goal)
    np.testing.assert_allclose(q, target_q, atol=1e-9)


def test_goals_on_separate_arms_are_solved_apart(spatial_robot, spatial_q0):
    """Three goals at once (pose, pose, position) give what each gives alone: paths that share no joint."""
    rng = np.random.default_rng(7)
    target_q = spatial_q0
    for tip in ("left", "right", "short"):
        target_q = moved(spatial_robot, target_q, tip, rng, 0.3)
    goals = [pose_goal(spatial_robot, target_q, t, attitude=t != "short") for t in ("left", "right", "short")]
    together = solve_goals(spatial_robot, spatial_q0, goals)
    for goal in goals:
        assert_reached(spatial_robot, together, goal)
        cols = path_dofs(spatial_robot, goal.tip) + (spatial_robot.nq - spatial_robot.nv)
        alone = solve_goals(spatial_robot, spatial_q0, [goal])
        np.testing.assert_array_equal(together[cols], alone[cols])


def test_position_goal_on_a_redundant_arm(spatial_robot, spatial_q0):
    """A 3-D position on the 4-joint arm: one joint to spare, resolved by the same rule."""
    target_q = moved(spatial_robot, spatial_q0, "short", np.random.default_rng(8), 0.4)
    goal = pose_goal(spatial_robot, target_q, "short", attitude=False)
    q = solve_goals(spatial_robot, spatial_q0, [goal])
    assert_reached(spatial_robot, q, goal)
    g = null_space_gradient(spatial_robot, q, spatial_q0, [goal], path_dofs(spatial_robot, "short"))
    assert np.linalg.norm(g) < 1e-9


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_planar_arm_pose_and_position_goals(paper_robot, arm):
    """The paper's planar 3R arms: a pose goal (3 coordinates of 3 joints: the closed form) finds the angles
    it was made from; a position goal (2 of 3) the posture nearest the initial one."""
    target_q = moved(paper_robot, PAPER_Q0, arm, np.random.default_rng(9), 0.3)
    pose = pose_goal(paper_robot, target_q, arm)
    q = solve_goals(paper_robot, PAPER_Q0, [pose])
    assert_reached(paper_robot, q, pose)
    np.testing.assert_allclose(q, target_q, atol=1e-9)
    position = pose_goal(paper_robot, target_q, arm, attitude=False)
    q = solve_goals(paper_robot, PAPER_Q0, [position])
    assert_reached(paper_robot, q, position)
    g = null_space_gradient(paper_robot, q, PAPER_Q0, [position], path_dofs(paper_robot, arm))
    assert np.linalg.norm(g) < 1e-9


def test_held_joints_do_not_move(spatial_robot, spatial_q0):
    """A joint held (set by a joints_deg goal) keeps its value; the 6 others reach a pose made with it."""
    left = path_dofs(spatial_robot, "left")
    target_q = moved(spatial_robot, spatial_q0, "left", np.random.default_rng(10), 0.3)
    col = left[2] + (spatial_robot.nq - spatial_robot.nv)
    target_q[col] = spatial_q0[col]
    goal = pose_goal(spatial_robot, target_q, "left")
    q = solve_goals(spatial_robot, spatial_q0, [goal], held=[left[2]])
    assert q[col] == spatial_q0[col]
    assert_reached(spatial_robot, q, goal)
    np.testing.assert_allclose(q, target_q, atol=1e-9)  # six joints, six coordinates: the made-from angles


def test_too_few_joints_refused_before_iterating(spatial_robot, spatial_q0, monkeypatch):
    """A pose on the 4-joint arm and a pose with 2 of the 7-joint arm's joints held: refused up front with the
    count of joints and of task coordinates, and the alternatives."""

    def no_iteration(*args, **kwargs):
        raise AssertionError("iterated")

    monkeypatch.setattr(ik, "_nearest_posture", no_iteration)
    R, p = spatial_robot.forward_kinematics(spatial_q0).tip("short")
    left = path_dofs(spatial_robot, "left")
    goals = [Goal("short", p, R), pose_goal(spatial_robot, spatial_q0, "left")]
    with pytest.raises(IKError) as caught:
        solve_goals(spatial_robot, spatial_q0, goals, held=left[:2])
    (tip1, msg1), (tip2, msg2) = caught.value.problems
    assert tip1 == "short" and msg1 == (
        "the path to short has 4 free joints (short_j1, short_j2, short_j3, short_j4) and the goal asks for 6 "
        "task coordinates (a position and an orientation): 4 joints cannot reach an arbitrary pose in space; "
        "give a position-only goal (leave out rpy_deg) or joints_deg"
    )
    assert tip2 == "left" and msg2.startswith(
        "the path to left has 5 free joints (left_j3, left_j4, left_j5, left_j6, left_j7; 2 more set by joints_deg) "
        "and the goal asks for 6"
    )


def test_unreachable_pose_says_the_closest_pose(spatial_robot, spatial_q0):
    """A pose 10 m away: not reached, with the distance of the closest pose found (the arm stretched toward
    the target: about 10 m less its reach) and the alternatives."""
    R, p = spatial_robot.forward_kinematics(spatial_q0).tip("left")
    with pytest.raises(IKError) as caught:
        solve_goals(spatial_robot, spatial_q0, [Goal("left", p + np.array([10.0, 0.0, 0.0]), R)])
    [(tip, msg)] = caught.value.problems
    assert tip == "left"
    assert msg.startswith("not reached: the closest pose found is ")
    distance = float(msg.split("found is ")[1].split(" m")[0])
    assert 10.0 - 2.0 < distance < 10.0  # the arm reaches less than 2 m
    assert "(left: 7 joints on its path, 6 task coordinates)" in msg
    assert msg.endswith("give a position-only goal (leave out rpy_deg) or joints_deg instead")


def test_unreachable_planar_pose_by_closed_form(paper_robot):
    with pytest.raises(IKError) as caught:
        solve_goals(paper_robot, PAPER_Q0, [Goal("arm1", np.array([6.0, 1.4]), 0.0)])
    [(tip, msg)] = caught.value.problems
    assert tip == "arm1" and msg.startswith("target out of reach: wrist ")
    assert "3 joints on its path, 3 task coordinates" in msg and msg.endswith("joints_deg instead")


# -- goals whose paths share joints: a torso carrying two arms (the tree API of issue 18) -----------------
def torso_robot(torso_joints: int, arm_joints: int) -> Robot:
    """A spatial base carrying one arm that is a torso of ``torso_joints`` joints branching into two arms of
    ``arm_joints`` joints, a hand at the end of each."""
    description = pytest.importorskip("spacectl.model.description")
    if not hasattr(description, "TipDescription"):
        pytest.skip("needs the kinematic-tree model (TipDescription)")
    D = description
    inertial = D.Inertial(2.0, [0.0, 0.0, 0.1], np.diag([0.02, 0.02, 0.01]))
    axes = ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])

    def placement(z: float, x: float = 0.0) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = [x, 0.0, z]
        return T

    links = [
        D.LinkDescription(placement(0.2), inertial, axis=axes[i % 2], name=f"torso{i}") for i in range(torso_joints)
    ]
    for side, x in (("l", 0.3), ("r", -0.3)):
        for i in range(arm_joints):
            parent = torso_joints - 1 if i == 0 else len(links) - 1
            links.append(
                D.LinkDescription(placement(0.25, x if i == 0 else 0.0), inertial, axis=axes[i % 3], parent=parent,
                                  name=f"{side}{i}")
            )  # fmt: skip
    tips = (
        D.TipDescription("left_hand", torso_joints + arm_joints - 1, placement(0.1)),
        D.TipDescription("right_hand", len(links) - 1, placement(0.1)),
    )
    arm = D.ArmDescription("body", placement(0.5), tuple(links), tips)
    base = D.Inertial(100.0, np.zeros(3), np.diag([10.0, 12.0, 14.0]))
    return Robot(D.RobotDescription("torso", "spatial", base, (arm,)))


def test_goals_sharing_torso_joints_are_solved_together():
    """Both hands' poses (12 task coordinates) over the torso's 2 and the arms' 6 + 6 joints: one stacked
    problem, both reached, the torso moved, and the union's posture the nearest (first order, stacked
    Jacobian); with the torso held, the two goals share nothing and are solved apart."""
    robot = torso_robot(2, 6)
    rng = np.random.default_rng(15)
    q0 = robot.configuration([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], {"body": rng.uniform(-0.5, 0.5, 14)})
    target_q = q0.copy()
    target_q[7:] += rng.normal(scale=0.3, size=14)
    goals = [pose_goal(robot, target_q, "left_hand"), pose_goal(robot, target_q, "right_hand")]
    q = solve_goals(robot, q0, goals)
    for goal in goals:
        assert_reached(robot, q, goal)
    union = np.union1d(path_dofs(robot, "left_hand"), path_dofs(robot, "right_hand"))
    assert union.shape[0] == 14 and not np.allclose(q[7:9], q0[7:9])  # the torso moved
    assert np.linalg.norm(null_space_gradient(robot, q, q0, goals, union)) < 1e-9
    torso = path_dofs(robot, "left_hand")[:2]
    right = moved(robot, q0, "right_hand", rng, 0.3)
    right[torso + 1] = q0[torso + 1]  # a pose the right hand reaches with the torso where it is
    goals = [pose_goal(robot, right, "left_hand"), pose_goal(robot, right, "right_hand")]
    apart = solve_goals(robot, q0, goals, held=torso)
    np.testing.assert_array_equal(apart, solve_goals(robot, q0, goals[1:], held=torso))  # the left hand stays
    assert_reached(robot, apart, goals[1])


def test_goals_sharing_joints_with_too_few_together():
    """Each hand has 1 + 5 = 6 joints for its 6 coordinates, but both together 11 for 12: refused up front."""
    robot = torso_robot(1, 5)
    q0 = robot.configuration([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], {"body": np.full(11, 0.2)})
    goals = [pose_goal(robot, q0, "left_hand"), pose_goal(robot, q0, "right_hand")]
    with pytest.raises(IKError) as caught:
        solve_goals(robot, q0, goals)
    message = (
        "the goals of left_hand, right_hand share joints: together they ask for 12 task coordinates of 11 joints; "
        "give joints_deg for one of them"
    )
    assert caught.value.problems == (("left_hand", message), ("right_hand", message))
