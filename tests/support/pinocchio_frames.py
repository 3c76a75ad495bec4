"""Pinocchio's dynamics in spacectl's coordinates, the oracle of tests/test_pinocchio.py and tests/test_payload.py.

Coordinates (spatial base). spacectl: v = [v0, w0, dtheta], v0 and w0 in the inertial frame, at the base
origin (= base CoM); F = [f, n, tau], wrench at the base origin, inertial. Pinocchio's free flyer:
v_p = [R^T v0, R^T w0, dtheta] = J v with J = blockdiag(R^T, R^T, I). Kinetic energy and power give
H = J^T H_p J and F = J^T tau_p, so tau_p = blockdiag(R^T, R^T, I) F (the wrench in the base frame).
Accelerations: a_p = d(J v)/dt = J a + Jdot v; d(R^T)/dt = -R^T [w0]x, so Jdot v = [-R^T (w0 x v0), 0, 0].
Substituting in H_p a_p + C_p = tau_p and multiplying by J^T: C = J^T (C_p + H_p Jdot v).
A planar base maps one to one: Pinocchio's [x, y, yaw] joints are spacectl's base coordinates.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from spacectl import Robot, load_robot
from spacectl.formats.urdf import robot_to_urdf

from .conventions import to_pinocchio

ROBOTS = Path(__file__).resolve().parents[2] / "scenarios" / "robots"
JOINT_ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"  # prismatic joints, axes other than z
NAMES = ["paper_dual_arm", "spatial_three_arm", "spatial_joints", "planar_prismatic"]
N_STATES = 20
RTOL = 1e-9


def load(name: str) -> Robot:
    """A robot of scenarios/robots (or of tests/data/robots), through the production loader."""
    path = ROBOTS / f"{name}.yaml"
    return load_robot(path if path.is_file() else JOINT_ROBOTS / f"{name}.yaml")


def pin_model(robot: Robot, tmp_path: Path) -> tuple[pin.Model, pin.Data]:
    """Pinocchio's model of the exported URDF, without gravity."""
    path = tmp_path / f"{robot.name}.urdf"
    path.write_text(robot_to_urdf(robot.description, robot.overrides))
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    return model, model.createData()


def random_state(robot: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, dq, F): random base pose (unit quaternion), joint angles, velocities and forces of order 1."""
    quat = rng.normal(size=4)
    attitude = rng.uniform(-np.pi, np.pi) if robot.kind == "planar" else quat / np.linalg.norm(quat)
    joints = {arm: rng.uniform(-np.pi, np.pi, len(robot.description.arm(arm).links)) for arm in robot.arm_names}
    q = robot.configuration(rng.normal(size=3), attitude, joints)
    return q, rng.normal(size=robot.nv), 10.0 * rng.normal(size=robot.nv)


def states(robot: Robot, seed: int = 0):
    rng = np.random.default_rng(seed)
    return [random_state(robot, rng) for _ in range(N_STATES)]


# -- coordinate maps -------------------------------------------------------------------------------------
def velocity_map(robot: Robot, q: np.ndarray) -> np.ndarray:
    """J with v_pinocchio = J v_spacectl: blockdiag(R^T, R^T, I) for a spatial base (conventions.to_pinocchio's
    T at c = 0), I for a planar one."""
    if robot.kind != "spatial":
        return np.eye(robot.nv)
    return to_pinocchio(q, np.zeros(robot.nv), np.zeros(3))[2]


def jdot_v(robot: Robot, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """(dJ/dt) v = [-R^T (w0 x v0), 0, 0] (zero for a planar base)."""
    if robot.kind != "spatial":
        return np.zeros(robot.nv)
    return to_pinocchio(q, dq, np.zeros(3))[3]


def pin_mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """pin.crba fills the upper triangle only."""
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def pin_h_c(model, data, robot: Robot, q, dq) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's H and C in spacectl's coordinates: J^T H_p J and J^T (C_p + H_p Jdot v)."""
    J = velocity_map(robot, q)
    Hp = pin_mass_matrix(model, data, q)
    Cp = pin.rnea(model, data, q, J @ dq, np.zeros(robot.nv))
    return J.T @ Hp @ J, J.T @ (Cp + Hp @ jdot_v(robot, q, dq))


def pin_forward_dynamics(model, data, robot: Robot, q, dq, F) -> np.ndarray:
    """ddq from pin.aba: tau_p = J^-T F, a = J^-1 (a_p - Jdot v)."""
    J = velocity_map(robot, q)
    tau = np.linalg.solve(J.T, F)
    a_p = pin.aba(model, data, q, J @ dq, tau)
    return np.linalg.solve(J, a_p - jdot_v(robot, q, dq))


def assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * np.linalg.norm(expected))
