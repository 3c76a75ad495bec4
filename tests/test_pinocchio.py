"""spacectl's dynamics against Pinocchio on the exported URDF (H, C, forward dynamics, tip positions); the
coordinate maps between the two are derived in tests/support/pinocchio_frames.py.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.pinocchio_frames import (
    NAMES,
    assert_close,
    jdot_v,
    load,
    pin_forward_dynamics,
    pin_h_c,
    pin_model,
    states,
    velocity_map,
)


@pytest.fixture(params=NAMES)
def setup(request, tmp_path):
    robot = load(request.param)
    return robot, *pin_model(robot, tmp_path)


# -- tests -----------------------------------------------------------------------------------------------
def test_dof_order_matches(setup):
    robot, model, _ = setup
    base = ["base_x", "base_y", "base_yaw"] if robot.kind == "planar" else ["base_free"]
    assert list(model.names)[1:] == base + list(robot.dof_names[robot.n_base :])
    assert (model.nq, model.nv) == (robot.nq, robot.nv)


def test_jdot_v_by_finite_differences(setup):
    """Jdot v of the map, against a central difference of J(q(t)) along the motion."""
    robot, model, _ = setup
    for q, dq, _ in states(robot)[:5]:
        v_p = velocity_map(robot, q) @ dq
        h = 1e-6
        Jp = velocity_map(robot, pin.integrate(model, q, h * v_p))
        Jm = velocity_map(robot, pin.integrate(model, q, -h * v_p))
        np.testing.assert_allclose((Jp - Jm) @ dq / (2 * h), jdot_v(robot, q, dq), rtol=1e-6, atol=1e-8)


def test_mass_matrix(setup):
    robot, model, data = setup
    for q, dq, _ in states(robot):
        H, _ = pin_h_c(model, data, robot, q, dq)
        assert_close(robot.mass_matrix(q), H)


def test_bias_forces(setup):
    robot, model, data = setup
    for q, dq, _ in states(robot):
        _, C = pin_h_c(model, data, robot, q, dq)
        assert_close(robot.bias_forces(q, dq), C)


def test_forward_dynamics(setup):
    robot, model, data = setup
    for q, dq, F in states(robot):
        expected = pin_forward_dynamics(model, data, robot, q, dq, F)
        H, C = pin_h_c(model, data, robot, q, dq)
        assert_close(np.linalg.solve(H, F - C), expected)  # the conversion agrees with itself
        assert_close(robot.forward_dynamics(q, dq, F), expected)


def test_tip_positions(setup):
    """URDF frames <arm>_tip at the end effectors of forward_kinematics."""
    robot, model, data = setup
    for q, _, _ in states(robot):
        kin = robot.forward_kinematics(q)
        pin.framesForwardKinematics(model, data, q)
        for k, arm in enumerate(robot.arm_names):
            frame = data.oMf[model.getFrameId(f"{arm}_tip")]
            np.testing.assert_allclose(frame.translation, kin.tip_positions[k], rtol=0, atol=1e-12)
            np.testing.assert_allclose(frame.rotation, kin.tip_rotations[k], rtol=0, atol=1e-12)
