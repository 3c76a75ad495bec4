"""The decoupling controllers (Eqs. 25, 29-40, 44), their switching function (Eq. 35) and the registry."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_Q0

from spacectl.controllers import controller_types, get_type
from spacectl.controllers.ctc import CTCConfig
from spacectl.controllers.ctc import build as build_ctc
from spacectl.controllers.registry import controller_types as cached_types
from spacectl.controllers.switching import SAT, SGN, switch
from spacectl.controllers.tde_smc import TDESMCConfig
from spacectl.controllers.tde_smc import build as build_tde

PLUGIN = Path(__file__).parent / "plugin_pd"


def test_sat_is_eq_35():
    psi = np.array([0.1, 0.1, 0.1, 0.1, 0.1])
    s = np.array([-0.3, -0.05, 0.0, 0.02, 0.5])
    np.testing.assert_allclose(switch(s, psi, SAT), [-1.0, -0.5, 0.0, 0.2, 1.0], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(switch(s, psi, SGN), [-1.0, -1.0, 0.0, 1.0, 1.0])


def test_sat_tends_to_sgn_as_psi_shrinks():
    s = np.linspace(-1, 1, 21)
    s = s[s != 0.0]
    np.testing.assert_array_equal(switch(s, np.full(s.size, 1e-12), SAT), np.sign(s))


def test_ctc_with_zero_error_is_the_feedforward(paper_robot):
    ctc = build_ctc("ctc", CTCConfig(period=1e-3, kp=1e6, kd=1e5), paper_robot)
    rng = np.random.default_rng(31)
    dq, ddq_d = rng.normal(size=9), rng.normal(size=9)
    model, data = paper_robot.model, paper_robot.data
    F = ctc.law(0, ctc.params, ctc.new_memory(), 0.0, PAPER_Q0, dq, PAPER_Q0, dq, ddq_d, model, data)
    expected = paper_robot.mass_matrix(PAPER_Q0) @ ddq_d + paper_robot.bias_forces(PAPER_Q0, dq)
    np.testing.assert_allclose(F, expected, rtol=1e-12)


def test_tde_estimates_n_from_the_last_period(paper_robot):
    """N_hat = F_{k-1} - Hbar (dq_k - dq_{k-1}) / delta (Eq. 38); no history at the first sample."""
    h_bar = [10.0, 10.0, 20.0, 1, 1, 1, 1, 1, 1]
    cfg = TDESMCConfig(period=1e-3, h_bar=h_bar, gain=0.0, boundary_layer=0.05, **{"lambda": 5.0})
    tde = build_tde("tde", cfg, paper_robot)
    memory = tde.new_memory()
    model, data = paper_robot.model, paper_robot.data
    rng = np.random.default_rng(32)
    q = PAPER_Q0
    dq0, dq1, ddq_d = rng.normal(size=9), rng.normal(size=9), rng.normal(size=9)
    zero = np.zeros(9)
    F0 = tde.law(2, tde.params, memory, 0.0, q, dq0, q, dq0, ddq_d, model, data)
    np.testing.assert_allclose(F0, np.array(h_bar) * ddq_d)  # N_hat = 0, e = e' = 0
    F1 = tde.law(2, tde.params, memory, 1e-3, q, dq1, q, dq1, zero, model, data)
    np.testing.assert_allclose(F1, F0 - np.array(h_bar) * (dq1 - dq0) / 1e-3, rtol=1e-12)


def test_builtin_types_and_unknown_type():
    assert {"ctc", "ctc_smc", "tde_smc"} <= set(controller_types())
    with pytest.raises(KeyError, match="unknown controller type 'lqr'"):
        get_type("lqr")


def test_gain_vector_length_is_checked(paper_robot):
    with pytest.raises(ValueError, match="kp: needs 1 or 9 values"):
        build_ctc("ctc", CTCConfig(period=1e-3, kp=[1.0] * 8, kd=1.0), paper_robot)


@pytest.fixture
def pd_plugin_installed(tmp_path, monkeypatch):
    """Make the example package discoverable as an installed distribution (a dist-info with entry points)."""
    dist = tmp_path / "spacectl_pd_plugin-0.1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: spacectl-pd-plugin\nVersion: 0.1.0\n")
    (dist / "entry_points.txt").write_text("[spacectl.controllers]\npd = spacectl_pd_plugin:TYPE\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(PLUGIN))
    cached_types.cache_clear()
    yield
    cached_types.cache_clear()
    sys.modules.pop("spacectl_pd_plugin", None)


def test_plugin_controller_through_entry_point(pd_plugin_installed, tmp_path):
    from spacectl.scenario_loader import load_scenario

    assert "pd" in controller_types()
    scenario_file = tmp_path / "pd.yaml"
    case_a = Path(__file__).parents[1] / "scenarios" / "paper" / "case_a.yaml"
    scenario_file.write_text(
        f"name: pd_demo\nextends: {case_a}\nsimulation: {{duration: 0.05}}\n"
        "controllers: {ctc: null, ctc_smc: null, tde_smc: null,\n"
        "  pd: {type: pd, period: 0.002, kp: [1.0e5, 1.0e5, 1.0e5, 1.0e3, 1.0e3, 1.0e3, 1.0e3, 1.0e3, 1.0e3],\n"
        "       kd: 1.0e3}}\n"
    )
    scenario = load_scenario(scenario_file)
    import spacectl_pd_plugin

    spacectl_pd_plugin.SAMPLES.clear()
    run = scenario.simulate("pd")
    assert run.status == "ok"
    np.testing.assert_allclose(spacectl_pd_plugin.SAMPLES, np.arange(26) * 0.002, atol=1e-15)  # sampled at k delta
    np.testing.assert_allclose(run.t, np.arange(26) * 0.002, atol=1e-15)
