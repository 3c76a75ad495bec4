"""Kinematic trees through the exporters: a branched robot's H, C and forward dynamics against Pinocchio (URDF)
and MuJoCo (MJCF) at random states, joints matched by name (both go depth first through a tree, which need
not be an arm's list order); tips as frames and sites; massless links as several joints in one MJCF body;
C Christoffel-consistent with H and momentum conserved in free floating.

Coordinate maps as in tests/support/pinocchio_frames.py and tests/test_mjcf.py, with the permutation P of
the joints: v_other = P J v.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from support.pinocchio_frames import assert_close, jdot_v, random_state, velocity_map
from support.trees import random_inertial, random_pose, random_tree

from spacectl import Robot, load_robot
from spacectl.formats.mjcf import robot_to_mjcf
from spacectl.formats.urdf import robot_to_urdf
from spacectl.model.description import ArmDescription, Inertial, LinkDescription, RobotDescription
from spacectl.model.spatial import quat_to_rot
from spacectl.sim.disturbances import no_disturbance
from spacectl.sim.integrators import rk4_step

BRANCHED = Path(__file__).parent / "data" / "robots" / "branched_spatial.yaml"


def massless_chain() -> RobotDescription:
    """An arm whose first two links are massless (three joints meeting at a wrist, as an MJCF body with
    several joints is imported), then a massive link carrying a finger; and a random tree beside it."""
    rng = np.random.default_rng(21)
    nothing = Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
    links = (
        LinkDescription(random_pose(rng), nothing, "revolute", rng.normal(size=3), name="w1"),
        LinkDescription(random_pose(rng), nothing, "prismatic", rng.normal(size=3), name="w2"),
        LinkDescription(random_pose(rng), random_inertial(rng), "revolute", rng.normal(size=3), name="w3"),
        LinkDescription(random_pose(rng), random_inertial(rng), "revolute", rng.normal(size=3), name="f"),
    )
    tree = random_tree(rng, arms=1, links=6)
    arm = ArmDescription("wrist", random_pose(rng), links, random_pose(rng))
    return RobotDescription("massless_chain", "spatial", tree.base, (arm, *tree.arms))


ROBOTS = {
    "branched_file": lambda: load_robot(BRANCHED),
    "random_tree": lambda: Robot(random_tree(np.random.default_rng(12), arms=2, links=6)),
    "massless_chain": lambda: Robot(massless_chain()),
}


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request) -> Robot:
    return ROBOTS[request.param]()


def test_the_robots_are_trees(robot):
    """Some link has two children, or a later link hangs from the mount; and a list order that is not depth
    first where the random tree has one (so matching by name is tested)."""
    parents = [p for arm in robot.description.arms for p in arm.parents]
    assert len(set(parents)) < len(parents)


# -- Pinocchio (URDF) ------------------------------------------------------------------------------------
def pin_setup(robot: Robot, tmp_path: Path):
    path = tmp_path / "robot.urdf"
    path.write_text(robot_to_urdf(robot.description))
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    joints = [model.joints[model.getJointId(name)] for name in robot.dof_names[6:]]
    P = np.zeros((robot.nv, robot.nv))
    P[:6, :6] = np.eye(6)
    for k, joint in enumerate(joints):
        P[joint.idx_v, 6 + k] = 1.0
    q_index = [*range(7), *(joint.idx_q for joint in joints)]
    return model, model.createData(), P, q_index


def test_h_c_and_forward_dynamics_equal_pinocchios(robot, tmp_path):
    model, data, P, q_index = pin_setup(robot, tmp_path)
    assert model.nv == robot.nv and P.sum(axis=0).tolist() == [1.0] * robot.nv
    rng = np.random.default_rng(31)
    for _ in range(10):
        q, dq, F = random_state(robot, rng)
        q_pin = np.empty(robot.nq)
        q_pin[q_index] = q
        J = P @ velocity_map(robot, q)
        Hp = pin.crba(model, data, q_pin)
        Hp = np.triu(Hp) + np.triu(Hp, 1).T
        Cp = pin.rnea(model, data, q_pin, J @ dq, np.zeros(robot.nv))
        assert_close(robot.mass_matrix(q), J.T @ Hp @ J)
        assert_close(robot.bias_forces(q, dq), J.T @ (Cp + Hp @ P @ jdot_v(robot, q, dq)))
        a_p = pin.aba(model, data, q_pin, J @ dq, np.linalg.solve(J.T, F))
        assert_close(robot.forward_dynamics(q, dq, F), np.linalg.solve(J, a_p - P @ jdot_v(robot, q, dq)))
        pin.framesForwardKinematics(model, data, q_pin)
        kin = robot.forward_kinematics(q)
        for name in robot.tip_names:
            frame = data.oMf[model.getFrameId(f"{name}_tip")]
            np.testing.assert_allclose(frame.translation, kin.tip(name)[1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(frame.rotation, kin.tip(name)[0], rtol=0, atol=1e-12)


# -- MuJoCo (MJCF) ---------------------------------------------------------------------------------------
def test_h_c_and_forward_dynamics_equal_mujocos(robot):
    model = mujoco.MjModel.from_xml_string(robot_to_mjcf(robot.description))
    data = mujoco.MjData(model)
    assert model.nv == robot.nv
    massless = sum(lk.inertial.mass == 0.0 for arm in robot.description.arms for lk in arm.links)
    assert model.nbody == 2 + robot.n_joints - massless  # world, base, a body per massive link
    P = np.zeros((robot.nv, robot.nv))
    P[:6, :6] = np.eye(6)
    q_index = [0, 1, 2, 4, 5, 6, 3]  # spacectl's [x, y, z, qx, qy, qz, qw] in MuJoCo's qpos
    for k, name in enumerate(robot.dof_names[6:]):
        P[model.joint(name).dofadr[0], 6 + k] = 1.0
        q_index.append(model.joint(name).qposadr[0])
    rng = np.random.default_rng(32)
    for _ in range(10):
        q, dq, F = random_state(robot, rng)
        T = np.eye(robot.nv)
        T[3:6, 3:6] = quat_to_rot(*q[3:7]).T
        J = P @ T  # qvel = J dq; d(J)/dt dq = 0 (d(R^T)/dt w0 = -R^T (w0 x w0))
        data.qpos[q_index] = q
        data.qvel[:] = J @ dq
        data.ctrl[:] = F[6:]  # the motors are in spacectl's DOF order
        data.xfrc_applied[:] = 0.0
        data.xfrc_applied[model.body("base").id] = F[:6]
        mujoco.mj_forward(model, data)
        H = np.zeros((robot.nv, robot.nv))
        mujoco.mj_fullM(model, data, H)
        assert_close(robot.mass_matrix(q), J.T @ H @ J)
        assert_close(robot.bias_forces(q, dq), J.T @ data.qfrc_bias)
        assert_close(robot.forward_dynamics(q, dq, F), np.linalg.solve(J, data.qacc))
        kin = robot.forward_kinematics(q)
        for name in robot.tip_names:
            np.testing.assert_allclose(data.site(f"{name}_tip").xpos, kin.tip(name)[1], rtol=0, atol=1e-12)
            R = data.site(f"{name}_tip").xmat.reshape(3, 3)
            np.testing.assert_allclose(R, kin.tip(name)[0], rtol=0, atol=1e-12)


# -- physics ---------------------------------------------------------------------------------------------
def test_c_is_christoffel_consistent_with_h(robot):
    """C_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) dq_j dq_k along the joints (base at rest: the
    configuration's derivative is then the velocity)."""
    rng = np.random.default_rng(33)
    q, dq, _ = random_state(robot, rng)
    dq[:6] = 0.0
    n, eps = robot.nv, 1e-6
    dH = np.zeros((n, n, n))
    for k in range(6, n):
        e = np.zeros(robot.nq)
        e[k + 1] = eps
        dH[:, :, k] = (robot.mass_matrix(q + e) - robot.mass_matrix(q - e)) / (2 * eps)
    expected = np.einsum("ijk,j,k->i", dH, dq, dq) - 0.5 * np.einsum("jki,j,k->i", dH, dq, dq)
    np.testing.assert_allclose(robot.bias_forces(q, dq), expected, rtol=0, atol=1e-6 * np.abs(expected).max())


def test_momentum_is_conserved_free_floating(robot):
    """Zero input: P and L constant to 1e-9 (relative) over 2 s of RK4, the energy to 1e-8."""
    rng = np.random.default_rng(34)
    q, dq, _ = random_state(robot, rng)
    dq *= 0.3
    terms, noise = no_disturbance()
    p0, T0 = robot.momentum(q, dq), robot.kinetic_energy(q, dq)
    worst = 0.0
    for k in range(2000):
        q, dq, _ = rk4_step(robot.kernel_model, robot.data, terms, noise, k * 1e-3, 1e-3, q, dq, np.zeros(robot.nv))
        worst = max(worst, float(np.abs(robot.momentum(q, dq) - p0).max()))
    assert np.linalg.norm(p0[3:]) > 0.1
    assert worst <= 1e-9 * np.abs(p0).max()
    assert robot.kinetic_energy(q, dq) == pytest.approx(T0, rel=1e-8)
