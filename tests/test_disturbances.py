"""f_D(t, q) of Eq. 42 and the other disturbance kinds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from spacectl.scenario.load import load_scenario
from spacectl.sim.disturbances import evaluate

PAPER = Path(__file__).parents[1] / "scenarios" / "paper"


@pytest.fixture(scope="module")
def case_b():
    return load_scenario(PAPER / "case_b.yaml")


@pytest.mark.parametrize("t", [0.0, 0.37, 1.0, 4.2, 9.99])
def test_case_b_disturbance_is_eq_42(case_b, t):
    terms, noise = case_b.disturbance
    q = case_b.q0.copy()
    q[2] = math.radians(-15.0)
    f = evaluate(0, terms, noise, t, q, 9)
    base = 0.2 * (math.sin(0.5 * math.pi * t) + math.sin(2 * math.pi * t))
    joints = 0.05 * (math.sin(2.5 * math.pi * t) + math.sin(0.4 * math.pi * t))
    c, s = math.cos(q[2]), math.sin(q[2])
    np.testing.assert_allclose(f[:2], [c * base - s * base, s * base + c * base], atol=1e-15)  # base frame -> inertial
    assert f[2] == pytest.approx(base, abs=1e-15)
    np.testing.assert_allclose(f[3:], joints, atol=1e-15)


def test_case_a_has_no_disturbance():
    scenario = load_scenario(PAPER / "case_a.yaml")
    terms, noise = scenario.disturbance
    np.testing.assert_array_equal(evaluate(0, terms, noise, 1.3, scenario.q0, 9), 0.0)


def _scenario_with(tmp_path, disturbances: str):
    path = tmp_path / "d.yaml"
    path.write_text(f"name: d\nextends: {PAPER / 'case_a.yaml'}\ndisturbances:\n{disturbances}")
    return load_scenario(path)


MIXED = (
    "  - {dofs: [arm1_j1], constant: 0.5, steps: [{amplitude: 2.0, time: 1.0}]}\n"
    "  - {dofs: [arm2_j2], noise: {std: 0.1, dt: 0.01, seed: 7}}\n"
)


def test_constant_step_and_noise(tmp_path):
    scenario = _scenario_with(tmp_path, MIXED)
    terms, noise = scenario.disturbance
    q = scenario.q0
    assert evaluate(0, terms, noise, 0.999, q, 9)[3] == 0.5
    assert evaluate(0, terms, noise, 1.0, q, 9)[3] == 2.5
    samples = np.array([evaluate(0, terms, noise, 0.01 * k + 0.005, q, 9)[7] for k in range(1000)])
    held = np.array([evaluate(0, terms, noise, 0.01 * k + 0.001, q, 9)[7] for k in range(1000)])
    np.testing.assert_array_equal(samples, held)  # held over dt
    assert 0.09 < samples.std() < 0.11
    np.testing.assert_array_equal(_scenario_with(tmp_path, MIXED).disturbance[1], noise)  # seeded: reproducible
    other = _scenario_with(tmp_path, MIXED.replace("seed: 7", "seed: 8")).disturbance[1]
    assert not np.array_equal(other, noise)


def test_hand_built_term_tables_evaluate_each_row():
    """A table built without link_shared_signals (SAME_AS = 0: none) evaluates every row itself."""
    from spacectl.sim import disturbances as dist

    terms = np.zeros((2, dist.TERM_COLS))
    terms[:, dist.KIND] = dist.CONSTANT
    terms[0, dist.DOF], terms[0, dist.AMP] = 0, 1.0
    terms[1, dist.DOF], terms[1, dist.AMP] = 1, 2.0
    np.testing.assert_array_equal(evaluate(0, terms, np.zeros(0), 0.3, np.zeros(9), 9)[:3], [1.0, 2.0, 0.0])
