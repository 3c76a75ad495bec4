"""The planar kernels (spacectl.model.planar_dynamics and the integrator's planar step) give, bit for bit, what
the 6-vector kernels give, on the paper's robot and on random branched planar trees with prismatic joints,
flipped frames and bodies off the plane: H, C, q'', the frames and CoMs they leave in the workspace, an RK4
step with Eq. 42's disturbances, and a whole closed-loop run. Which robots take them (plane_aligned) is
checked too: a spatial robot, or a planar one with a tilted frame or axis, takes the 6-vector kernels."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import ROBOTS, random_state
from support.trees import random_planar_tree, random_tree

import spacectl
from spacectl import Robot, load_robot
from spacectl.model import dynamics
from spacectl.model.description import rot_rpy
from spacectl.model.tree import _new_model_ref, make_workspace, model_ref, plane_aligned
from spacectl.sim import disturbances
from spacectl.sim.integrators import rk4_step_into

ROOT = ROBOTS.parents[1]
PLANAR_ROBOTS = {
    "paper_dual_arm": load_robot(ROBOTS / "paper_dual_arm.yaml"),
    **{f"planar_tree_{s}": Robot(random_planar_tree(np.random.default_rng(s), arms=2, links=5)) for s in (1, 2, 3)},
}


def six_vector(robot: Robot):
    """The robot's ModelRef with the planar kernels switched off: the 6-vector kernels' answer."""
    return _new_model_ref(*robot.model._replace(plane_aligned=False))


def test_which_robots_take_the_planar_kernels():
    assert all(plane_aligned(r.model) and r.model.plane_aligned for r in PLANAR_ROBOTS.values())
    assert not plane_aligned(load_robot(ROBOTS / "spatial_three_arm.yaml").model)
    tilted = Robot(random_tree(np.random.default_rng(2), kind="planar", arms=2, links=4))  # axes in any direction
    assert not plane_aligned(tilted.model)
    paper = PLANAR_ROBOTS["paper_dual_arm"].model
    leaning = paper.R_fix.copy()
    leaning[2] = rot_rpy(1e-3, 0.0, 0.0) @ leaning[2]  # one frame tipped out of the plane
    assert not plane_aligned(paper._replace(R_fix=leaning))
    axis = paper.axis.copy()
    axis[3] = [0.0, 0.0, -1.0]  # a joint about -z: Rodrigues' rotation, not Rz, in the 6-vector kernels
    assert not plane_aligned(paper._replace(axis=axis))


@pytest.mark.parametrize("name", sorted(PLANAR_ROBOTS))
def test_planar_h_c_and_accelerations_are_the_six_vector_kernels_bit_for_bit(name):
    robot = PLANAR_ROBOTS[name]
    planar, full = model_ref(robot.model), six_vector(robot)
    (dp, wp), (df, wf) = make_workspace(robot.model, planar), make_workspace(robot.model, full)
    rng = np.random.default_rng(11)
    for _ in range(50):
        q, v = random_state(robot, rng, speed=3.0)
        F = rng.normal(scale=50.0, size=robot.nv)
        H, C = (a.copy() for a in dynamics.mass_matrix_and_bias(planar, dp, q, v))
        assert np.array_equal(H, dynamics.mass_matrix(full, df, q))
        assert np.array_equal(C, dynamics.bias_forces(full, df, q, v))
        assert np.array_equal(dynamics.mass_matrix(planar, dp, q), H)
        assert np.array_equal(dynamics.bias_forces(planar, dp, q, v), C)
        ddq = dynamics.forward_dynamics(planar, dp, q, v, F).copy()
        assert np.array_equal(ddq, dynamics.forward_dynamics(full, df, q, v, F))
        for field in ("R", "o", "r", "axis_w"):  # the frames left for kinematics: frames() and body_coms()'s
            assert np.array_equal(wp[field], wf[field]), field
        assert not np.allclose(H, np.diag(np.diag(H)))  # a coupled H: the test compares something


@pytest.mark.parametrize("name", sorted(PLANAR_ROBOTS))
def test_planar_rk4_step_is_the_six_vector_step_bit_for_bit(name):
    robot = PLANAR_ROBOTS[name]
    scenario = spacectl.load_scenario(ROOT / "scenarios" / "paper" / "case_c.yaml")
    terms, noise = scenario.disturbance if name == "paper_dual_arm" else disturbances.no_disturbance()
    rng = np.random.default_rng(5)
    steps = []
    for ref in (model_ref(robot.model), six_vector(robot)):
        data = make_workspace(robot.model, ref)[0]
        q, v = random_state(robot, np.random.default_rng(3), speed=2.0)
        F, impulse, values = rng.normal(scale=20.0, size=robot.nv), np.zeros(6), np.empty(terms.shape[0])
        for k in range(20):
            rk4_step_into(ref, data, terms, noise, values, k * 1e-3, 1e-3, q, v, F, impulse)
        steps.append((q, v, impulse))
        rng = np.random.default_rng(5)
    for a, b in zip(*steps, strict=True):
        assert np.array_equal(a, b)


def test_a_case_c_run_is_the_six_vector_run_bit_for_bit(monkeypatch):
    """The closed loop (plant, CTC's nominal H and C) through the planar kernels gives the run the 6-vector
    kernels give: every series, for the CTC (model-based) and the TDE-SMC."""
    scenario = spacectl.load_scenario(ROOT / "scenarios" / "paper" / "case_c.yaml", {"simulation.duration": 0.5})
    planar = {law: spacectl.simulate(scenario, law) for law in ("ctc", "tde_smc")}
    taken = []
    monkeypatch.setattr(Robot, "kernel_model", property(lambda robot: taken.append(robot) or six_vector(robot)))
    for law, run in planar.items():
        taken.clear()
        full = spacectl.simulate(scenario, law)
        assert scenario.plant in taken and scenario.robot in taken  # the loop took the 6-vector refs
        for series in ("q", "dq", "F", "e", "momentum_residual"):
            assert np.array_equal(getattr(run, series), getattr(full, series)), (law, series)
