"""RK4 converges at fourth order to the adaptive DOP853 reference; quaternions stay unit."""

from __future__ import annotations

import numpy as np
from support.robots import random_state

from spacectl.sim.disturbances import no_disturbance
from spacectl.sim.integrators import reference_solution, rk4_step


def _rk4(robot, q, v, F, t_end, n):
    model, data = robot.kernel_model, robot.data
    terms, noise = no_disturbance()
    dt = t_end / n
    for k in range(n):
        q, v, _ = rk4_step(model, data, terms, noise, k * dt, dt, q, v, F)
    return q, v


def test_rk4_fourth_order_convergence(any_robot):
    rng = np.random.default_rng(21)
    q0, v0 = random_state(any_robot, rng, speed=1.0)
    F = any_robot.mass_matrix(q0) @ rng.normal(size=any_robot.nv)  # accelerations of order 1
    t_end = 1.0
    q_ref, v_ref = reference_solution(any_robot, q0, v0, F, (0.0, t_end))
    errors = []
    for n in (100, 200, 400):
        q, v = _rk4(any_robot, q0, v0, F, t_end, n)
        errors.append(np.abs(np.concatenate([q - q_ref, v - v_ref])).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-6
    assert np.all((orders > 3.6) & (orders < 4.4)), orders


def test_quaternion_stays_unit(spatial_robot):
    q0, v0 = random_state(spatial_robot, np.random.default_rng(22), speed=2.0)
    q, _ = _rk4(spatial_robot, q0, v0, np.zeros(spatial_robot.nv), 1.0, 50)
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-14
