"""Physics of H and C (Eqs. 6-23): symmetry, definiteness, Christoffel consistency, energy, momentum."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import random_state

from spacectl.model.kinematics import configuration_rate, normalize_configuration
from spacectl.sim.disturbances import no_disturbance
from spacectl.sim.integrators import rk4_step


def test_mass_matrix_symmetric_positive_definite(any_robot):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, _ = random_state(any_robot, rng)
        H = any_robot.mass_matrix(q)
        assert H.shape == (any_robot.nv, any_robot.nv)
        np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12 * np.abs(H).max())
        assert np.linalg.eigvalsh(H).min() > 0.0


def test_total_mass_block(paper_robot):
    H = paper_robot.mass_matrix(np.zeros(paper_robot.nq))
    np.testing.assert_allclose(np.diag(H)[:2], 480.0, rtol=1e-15)  # Eq. 8a: M = 400 + 2 (15 + 15 + 10)


def test_bias_forces_equal_christoffel_form_planar(paper_robot):
    """C_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) dq_j dq_k: no potential energy in orbit."""
    rng = np.random.default_rng(2)
    n, eps = paper_robot.nv, 1e-6
    for _ in range(5):
        q, dq = random_state(paper_robot, rng)
        dH = np.empty((n, n, n))
        for k in range(n):
            e = np.zeros(n)
            e[k] = eps
            dH[:, :, k] = (paper_robot.mass_matrix(q + e) - paper_robot.mass_matrix(q - e)) / (2 * eps)
        C_christoffel = np.einsum("ijk,j,k->i", dH, dq, dq) - 0.5 * np.einsum("jki,j,k->i", dH, dq, dq)
        C = paper_robot.bias_forces(q, dq)
        np.testing.assert_allclose(C, C_christoffel, rtol=0, atol=1e-6 * np.abs(C).max())


def _advance(robot, q, dq, h):
    qn = q + h * configuration_rate(robot.model.kind, q, dq)
    normalize_configuration(robot.model.kind, qn)
    return qn


def test_bias_forces_power_balance(any_robot):
    """dq^T C = 1/2 dq^T H' dq (H' - 2 C_mat skew in the directions of motion), also with a spatial base."""
    rng = np.random.default_rng(3)
    eps = 1e-6
    for _ in range(10):
        q, dq = random_state(any_robot, rng)
        Hdot = (
            any_robot.mass_matrix(_advance(any_robot, q, dq, eps))
            - any_robot.mass_matrix(_advance(any_robot, q, dq, -eps))
        ) / (2 * eps)
        lhs = dq @ any_robot.bias_forces(q, dq)
        rhs = 0.5 * dq @ Hdot @ dq
        assert lhs == pytest.approx(rhs, rel=1e-6, abs=1e-6)


def test_bias_forces_vanish_at_rest_and_are_quadratic(any_robot):
    rng = np.random.default_rng(4)
    q, dq = random_state(any_robot, rng)
    np.testing.assert_array_equal(any_robot.bias_forces(q, np.zeros(any_robot.nv)), 0.0)
    np.testing.assert_allclose(
        any_robot.bias_forces(q, 3 * dq), 9 * any_robot.bias_forces(q, dq), rtol=1e-12, atol=1e-9
    )


def _rotation_rate(R_plus, R_minus, h):
    """omega from central differences of a rotation: skew(omega) = R' R^T."""
    W = (R_plus - R_minus) / (2 * h) @ (0.5 * (R_plus + R_minus)).T
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


def test_kinetic_energy_from_bodies_equals_quadratic_form(any_robot):
    """1/2 dq^T H dq equals Eq. 1 summed over the bodies, velocities from differentiated poses."""
    rng = np.random.default_rng(5)
    model = any_robot.model
    h = 1e-6
    for _ in range(5):
        q, dq = random_state(any_robot, rng)
        kp = any_robot.forward_kinematics(_advance(any_robot, q, dq, h))
        km = any_robot.forward_kinematics(_advance(any_robot, q, dq, -h))
        k0 = any_robot.forward_kinematics(q)
        T = 0.0
        for b in range(model.n_bodies):
            v = (kp.coms[b] - km.coms[b]) / (2 * h)
            w = _rotation_rate(kp.body_rotations[b], km.body_rotations[b], h)
            I_world = k0.body_rotations[b] @ model.inertia[b] @ k0.body_rotations[b].T
            T += 0.5 * (model.mass[b] * v @ v + w @ I_world @ w)
        H = any_robot.mass_matrix(q)
        assert 0.5 * dq @ H @ dq == pytest.approx(T, rel=1e-7)
        assert any_robot.kinetic_energy(q, dq) == pytest.approx(T, rel=1e-7)


def test_momentum_conserved_free_floating(any_robot):
    """Zero input, nonzero initial velocities: P and L constant to 1e-9 over 10 s of RK4."""
    rng = np.random.default_rng(6)
    q, v = random_state(any_robot, rng, speed=0.3)
    model, data = any_robot.kernel_model, any_robot.data
    terms, noise = no_disturbance()
    F = np.zeros(any_robot.nv)
    p0 = any_robot.momentum(q, v)
    T0 = any_robot.kinetic_energy(q, v)
    dt = 1e-3
    worst = 0.0
    for k in range(10_000):
        q, v, _ = rk4_step(model, data, terms, noise, k * dt, dt, q, v, F)
        if k % 500 == 0:
            worst = max(worst, float(np.abs(any_robot.momentum(q, v) - p0).max()))
    p1 = any_robot.momentum(q, v)
    worst = max(worst, float(np.abs(p1 - p0).max()))
    assert np.linalg.norm(p0[:3]) > 1.0 and np.linalg.norm(p0[3:]) > 1.0
    assert worst <= 1e-9 * np.abs(p0).max()
    assert any_robot.kinetic_energy(q, v) == pytest.approx(T0, rel=1e-8)


def test_forward_dynamics_inverts_mass_matrix(any_robot):
    rng = np.random.default_rng(7)
    q, dq = random_state(any_robot, rng)
    F = rng.normal(size=any_robot.nv) * 10
    f_ext = rng.normal(size=any_robot.nv)
    ddq = any_robot.forward_dynamics(q, dq, F, f_ext)
    H, C = any_robot.mass_matrix(q), any_robot.bias_forces(q, dq)
    np.testing.assert_allclose(H @ ddq + C + f_ext, F, rtol=1e-10, atol=1e-10 * np.abs(F).max())
