"""Kinematics (Table 1, Eq. 9) and inverse kinematics to the paper's grasp targets (Section 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.robots import PAPER_Q0, random_state

from spacectl import load_robot
from spacectl.model.ik import IKError, solve_ik
from spacectl.model.kinematics import configuration_rate


def test_paper_initial_tips(paper_robot):
    """docs/paper.md: both EEs at -15 deg, tips (2.79193, 1.69826) and (2.53311, 0.73234), 1.0 m apart."""
    kin = paper_robot.forward_kinematics(PAPER_Q0)
    np.testing.assert_allclose(kin.tip("arm1")[1][:2], [2.79193, 1.69826], atol=1e-5)
    np.testing.assert_allclose(kin.tip("arm2")[1][:2], [2.53311, 0.73234], atol=1e-5)
    for arm in ("arm1", "arm2"):
        assert np.degrees(kin.tip_attitude(arm)) == pytest.approx(-15.0, abs=1e-9)
    assert np.linalg.norm(kin.tip_positions[0] - kin.tip_positions[1]) == pytest.approx(1.0, abs=1e-4)


def test_paper_joint_one_at_mount_point(paper_robot):
    """a0 = |b0| = 0.7071 puts joint 1 at b0 = (0.5, +-0.5) in the base frame (Table 3)."""
    q = PAPER_Q0.copy()
    q[:3] = 0.0
    P = paper_robot.forward_kinematics(q).joint_positions
    np.testing.assert_allclose(P[0, :2], [0.5, 0.5], atol=1e-4)
    np.testing.assert_allclose(P[3, :2], [0.5, -0.5], atol=1e-4)


def test_jacobians_match_differentiated_kinematics(any_robot):
    """J_T dq is the CoM velocity and J_R dq the angular velocity (Eq. 9c-d plus the base columns)."""
    rng = np.random.default_rng(11)
    q, dq = random_state(any_robot, rng)
    h = 1e-6
    rate = configuration_rate(any_robot.model.kind, q, dq)
    kp, km = any_robot.forward_kinematics(q + h * rate), any_robot.forward_kinematics(q - h * rate)
    JT, JR = any_robot.jacobians(q)
    np.testing.assert_allclose(JT @ dq, (kp.coms - km.coms) / (2 * h), atol=1e-6)
    for b in range(JR.shape[0]):
        W = (
            (kp.body_rotations[b] - km.body_rotations[b])
            / (2 * h)
            @ any_robot.forward_kinematics(q).body_rotations[b].T
        )
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(JR[b] @ dq, omega, atol=1e-6)


PAPER_TARGETS = {"arm1": ([3.2, 1.4], -60.0), "arm2": ([3.04471, 0.82044], 30.0)}


@pytest.mark.parametrize("arm", ["arm1", "arm2"])
def test_ik_reaches_paper_targets_keeping_elbow(paper_robot, arm):
    tip, attitude = PAPER_TARGETS[arm]
    theta = solve_ik(paper_robot, PAPER_Q0, arm, np.array(tip), np.radians(attitude))
    q = PAPER_Q0.copy()
    s = paper_robot.arm_dofs(arm)
    q[s] = theta
    kin = paper_robot.forward_kinematics(q)
    np.testing.assert_allclose(kin.tip(arm)[1][:2], tip, atol=1e-9)
    assert kin.tip_attitude(arm) == pytest.approx(np.radians(attitude), abs=1e-9)
    assert np.sign(theta[1]) == np.sign(PAPER_Q0[s][1])  # no pass through theta_2 = 0
    np.testing.assert_array_equal(q[:3], PAPER_Q0[:3])  # the base is held


def test_ik_out_of_reach_is_a_clear_error(paper_robot):
    with pytest.raises(IKError, match="arm1: target out of reach"):
        solve_ik(paper_robot, PAPER_Q0, "arm1", np.array([6.0, 1.4]), 0.0)


def test_spatial_ik_numeric(spatial_robot):
    rng = np.random.default_rng(12)
    q, _ = random_state(spatial_robot, rng)
    s = spatial_robot.arm_dofs("right")
    shift = spatial_robot.nq - spatial_robot.nv
    target_q = q.copy()
    target_q[s.start + shift : s.stop + shift] += rng.normal(scale=0.3, size=s.stop - s.start)
    R_goal, p_goal = spatial_robot.forward_kinematics(target_q).tip("right")
    theta = solve_ik(spatial_robot, q, "right", p_goal, R_goal)
    q_sol = q.copy()
    q_sol[s.start + shift : s.stop + shift] = theta
    R, p = spatial_robot.forward_kinematics(q_sol).tip("right")
    np.testing.assert_allclose(p, p_goal, atol=1e-9)
    np.testing.assert_allclose(R, R_goal, atol=1e-9)


def test_spatial_ik_unreachable(spatial_robot):
    q, _ = random_state(spatial_robot, np.random.default_rng(13))
    with pytest.raises(IKError, match=r"short: not reached: the closest pose found is 8[0-9.]+ m from the goal.s"):
        solve_ik(spatial_robot, q, "short", q[:3] + 50.0, None)


def test_rotation_vector_is_the_log_map_also_near_pi():
    from scipy.spatial.transform import Rotation

    from spacectl.model.spatial import rotation_vector

    rng = np.random.default_rng(14)
    axes = rng.normal(size=(40, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, 20), np.pi - np.logspace(-9, -2, 10), [0.0, 1e-9, np.pi] * 3, [2.0]])
    for axis, angle in zip(axes, angles, strict=True):
        R = Rotation.from_rotvec(axis * angle).as_matrix()
        got = np.array(rotation_vector(R))
        assert np.linalg.norm(got) == pytest.approx(angle, abs=1e-7)
        np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), R, atol=1e-7)


@pytest.mark.parametrize(("name", "arm"), [("planar_prismatic", "arm"), ("spatial_joints", "slider")])
def test_ik_with_prismatic_joints_and_tilted_axes(name, arm):
    """Damped least squares through the tip Jacobian of prismatic and tilted revolute joints (the planar
    3R closed form is not taken: the arm has a prismatic joint)."""
    robot = load_robot(Path(__file__).parent / "data" / "robots" / f"{name}.yaml")
    rng = np.random.default_rng(14)
    q, _ = random_state(robot, rng)
    s, shift = robot.arm_dofs(arm), robot.nq - robot.nv
    q[s.start + shift : s.stop + shift] = rng.uniform(-0.5, 0.5, s.stop - s.start)
    target_q = q.copy()
    target_q[s.start + shift : s.stop + shift] += rng.normal(scale=0.1, size=s.stop - s.start)
    R_goal, p_goal = robot.forward_kinematics(target_q).tip(arm)
    attitude = float(np.arctan2(R_goal[1, 0], R_goal[0, 0])) if robot.kind == "planar" else None
    theta = solve_ik(robot, q, arm, p_goal[:2] if robot.kind == "planar" else p_goal, attitude)
    q[s.start + shift : s.stop + shift] = theta
    R, p = robot.forward_kinematics(q).tip(arm)
    np.testing.assert_allclose(p, p_goal, atol=1e-9)
    if attitude is not None:
        np.testing.assert_allclose(R, R_goal, atol=1e-9)
