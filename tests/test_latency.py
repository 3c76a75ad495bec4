"""trajectory.reference_latency: the controllers receive q_d(t - tau), the error stays against q_d(t).

Also the default path: with tau = 0 (or the field absent) the paper cases give the metrics the code gave
before the field existed (the paper's golden set, baselines/paper.json: tests/support/golden.py), to issue
12's 1e-9 relative or 1e-12 absolute.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.golden import assert_matches_recorded, recorded
from support.refusals import refused

import spacectl
from spacectl.control import Controller
from spacectl.scenario.load import load_scenario
from spacectl.sim.metrics import metrics
from spacectl.views.paper import TABLE4_RMS_ERROR

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
DIAGNOSTICS = REPO / "scenarios" / "diagnostics"


def with_latency(scenario, tau: float):
    trajectory = scenario.spec.trajectory.model_copy(update={"reference_latency": tau})
    return dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"trajectory": trajectory}))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["a", "b", "c", "d"])
def test_zero_latency_is_the_code_before_it(case: str) -> None:
    """A latency of 0 is bit-identical to no latency field, and both equal the metrics recorded before the
    field existed to 1e-9 relative or 1e-12 absolute (issue 12's criterion: since then the laws' H u is a
    loop, not BLAS's dgemv, whose order of summation differs; measured: 8.5e-12 relative at worst).
    Case C is also checked through its link-override form in tests/test_payload.py."""
    scenario = load_scenario(PAPER / f"case_{case}.yaml")
    assert scenario.spec.trajectory.reference_latency == 0.0
    for name in scenario.controllers:
        plain, zero = (metrics(spacectl.simulate(s, name)) for s in (scenario, with_latency(scenario, 0.0)))
        assert (plain.rms_error, plain.rms_input) == (zero.rms_error, zero.rms_input), name
        assert_matches_recorded(plain, f"case_{case}/{name}")


def test_controller_receives_the_delayed_reference_and_the_error_stays_against_the_current_one() -> None:
    """A probe law records what it is given: q_d(t - tau) (the reference at 0 before tau); run.q_d, run.e
    are against q_d(t)."""
    tau, period = 0.0095, 0.001
    scenario = load_scenario(PAPER / "case_a.yaml")
    sim = scenario.spec.simulation.model_copy(update={"duration": 0.03, "max_error": 1e3})
    scenario = with_latency(
        dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"simulation": sim})), tau
    )
    received = []

    def probe(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
        received.append((t, q_d.copy(), dq_d.copy(), ddq_d.copy()))
        return np.zeros(dq.shape[0])

    ctrl = Controller("probe", "probe", period, probe, ())
    # a reference that moves from t = 0: a 0.05 s quintic
    ref = dataclasses.replace(scenario.reference, duration=0.05)
    run = spacectl.simulate(dataclasses.replace(scenario, controllers={"probe": ctrl}, reference=ref), "probe")
    kind = scenario.robot.model.kind
    assert len(received) == len(run.t) == 31
    for k, (t, q_d, dq_d, ddq_d) in enumerate(received):
        assert t == run.t[k]
        expected = ref.sample(kind, t - tau)
        np.testing.assert_array_equal(q_d, expected[0])
        np.testing.assert_array_equal(dq_d, expected[1])
        np.testing.assert_array_equal(ddq_d, expected[2])
        if t < tau:
            np.testing.assert_array_equal(q_d, ref.q_start)
            assert not dq_d.any() and not ddq_d.any()
        np.testing.assert_array_equal(run.q_d[k], ref.sample(kind, t)[0])
    assert np.abs(run.q_d[-1] - received[-1][1]).max() > 1e-3  # the two references differ
    np.testing.assert_allclose(run.e, run.q_d - run.q, atol=1e-15)


@pytest.mark.parametrize("value", ["-0.001", ".inf", "fast"])
def test_reference_latency_is_validated_with_its_location(cli: Cli, tmp_path: Path, value: str) -> None:
    path = tmp_path / "lat.yaml"
    path.write_text(f"extends: {PAPER / 'case_a.yaml'}\nname: lat\ntrajectory:\n  reference_latency: {value}\n")
    problem = refused(cli("validate", path), path)
    assert (problem.place, problem.field) == ("4:22", "trajectory.reference_latency"), problem


ARMS = slice(3, 9)  # the arm joints of the paper robot


@pytest.mark.slow
def test_latency_diagnostic_reaches_the_paper_floor_and_keeps_the_inputs() -> None:
    """scenarios/diagnostics/latency_case_a.yaml: ours/paper on the arm joints within the band measured
    (0.90-1.05 at tau = 9 ms, both SMCs), the inputs within 1% of the tau = 0 run's."""
    diagnostic = load_scenario(DIAGNOSTICS / "latency_case_a.yaml")
    assert diagnostic.spec.trajectory.reference_latency == pytest.approx(0.009)
    assert list(diagnostic.controllers) == ["ctc_smc", "tde_smc"]
    for name in diagnostic.controllers:
        m = metrics(spacectl.simulate(diagnostic, name))
        ours = np.array(list(m.rms_error.values()))[ARMS]
        ratio = ours / np.array(TABLE4_RMS_ERROR[("A", name)])[ARMS]
        assert np.all((ratio > 0.8) & (ratio < 1.2)), (name, ratio)
        undelayed = recorded(f"case_a/{name}")["rms_input"]
        for dof, value in m.rms_input.items():
            assert value == pytest.approx(undelayed[dof], rel=0.01), (name, dof)
        assert max(recorded(f"case_a/{name}")["rms_error"].values()) < 0.05 * ours.min()  # without it: ~100x below
