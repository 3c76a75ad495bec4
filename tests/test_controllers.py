"""The decoupling controllers (Eqs. 25, 29-40, 44), their switching function (Eq. 35) and the registry."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from support.robots import PAPER_Q0

import spacectl
from spacectl.control import controller_types, get_type
from spacectl.control.ctc import TYPE as CTC
from spacectl.control.ctc import CTCConfig
from spacectl.control.registry import controller_types as cached_types
from spacectl.control.switching import SAT, SGN, switch
from spacectl.control.tde_smc import TYPE as TDE
from spacectl.control.tde_smc import TDESMCConfig
from spacectl.model.jitcache import CACHE_DIR

PLUGIN = Path(__file__).parent / "plugin_pd"
NONE = np.zeros((0, 9))  # the signals array of a call that asks for none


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
    ctc = CTC.build("ctc", CTCConfig(period=1e-3, kp=1e6, kd=1e5), paper_robot)
    rng = np.random.default_rng(31)
    dq, ddq_d = rng.normal(size=9), rng.normal(size=9)
    model, data, zero = paper_robot.kernel_model, paper_robot.data, np.zeros(9)
    q = PAPER_Q0
    F = ctc.law(ctc.params, ctc.new_memory(), model, data, 0.0, 1e-3, q, dq, q, dq, ddq_d, zero, zero, NONE)
    expected = paper_robot.mass_matrix(PAPER_Q0) @ ddq_d + paper_robot.bias_forces(PAPER_Q0, dq)
    np.testing.assert_allclose(F, expected, rtol=1e-12)


def test_tde_estimates_n_from_the_last_period(paper_robot):
    """N_hat = F_{k-1} - Hbar (dq_k - dq_{k-1}) / delta (Eq. 38); no history at the first sample."""
    h_bar = [10.0, 10.0, 20.0, 1, 1, 1, 1, 1, 1]
    cfg = TDESMCConfig(period=1e-3, h_bar=h_bar, gain=0.0, boundary_layer=0.05, **{"lambda": 5.0})
    tde = TDE.build("tde", cfg, paper_robot)
    memory = tde.new_memory()
    model, data = paper_robot.kernel_model, paper_robot.data
    rng = np.random.default_rng(32)
    q = PAPER_Q0
    dq0, dq1, ddq_d = rng.normal(size=9), rng.normal(size=9), rng.normal(size=9)
    zero = np.zeros(9)
    F0 = tde.law(tde.params, memory, model, data, 0.0, 1e-3, q, dq0, q, dq0, ddq_d, zero, zero, NONE)
    np.testing.assert_allclose(F0, np.array(h_bar) * ddq_d)  # N_hat = 0, e = e' = 0
    F1 = tde.law(tde.params, memory, model, data, 1e-3, 1e-3, q, dq1, q, dq1, zero, zero, zero, NONE)
    np.testing.assert_allclose(F1, F0 - np.array(h_bar) * (dq1 - dq0) / 1e-3, rtol=1e-12)


def test_builtin_types_and_unknown_type():
    assert {"ctc", "ctc_smc", "tde_smc"} <= set(controller_types())
    with pytest.raises(KeyError, match="unknown controller type 'lqr'"):
        get_type("lqr")


def test_gain_vector_length_is_checked(paper_robot):
    with pytest.raises(ValueError, match="kp: needs 1 or 9 values"):
        CTC.build("ctc", CTCConfig(period=1e-3, kp=[1.0] * 8, kd=1.0), paper_robot)


@pytest.fixture
def pd_plugin_installed(tmp_path, monkeypatch):
    """Make the example package discoverable as an installed distribution (a dist-info with entry points)."""
    dist = tmp_path / "spacectl_pd_plugin-0.1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: spacectl-pd-plugin\nVersion: 0.1.0\n")
    (dist / "entry_points.txt").write_text(
        "[spacectl.controllers]\npd = spacectl_pd_plugin:TYPE\npd_jit = spacectl_pd_plugin:JIT_TYPE\n"
        "pd_sig = spacectl_pd_plugin:SIG_TYPE\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(PLUGIN))
    cached_types.cache_clear()
    yield
    cached_types.cache_clear()
    sys.modules.pop("spacectl_pd_plugin", None)


def test_plugin_controller_through_entry_point(pd_plugin_installed, tmp_path):
    from spacectl.scenario.load import load_scenario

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
    run = spacectl.simulate(scenario, "pd")
    assert run.status == "ok"
    np.testing.assert_allclose(spacectl_pd_plugin.SAMPLES, np.arange(26) * 0.002, atol=1e-15)  # sampled at k delta
    np.testing.assert_allclose(run.t, np.arange(26) * 0.002, atol=1e-15)


PLUGIN_SETTINGS = {"type": "pd", "period": 0.002, "kp": 100.0, "kd": 10.0}


def test_every_registered_controller_runs_the_closed_loop(pd_plugin_installed):
    """The contract: each registered type (a plain-Python and a jitted plugin among them) builds from its
    settings (Case A's for the built-ins) and runs 50 ms of Case A; a compiled loop is made once per law and
    process and kept on disk."""
    import dataclasses

    from spacectl.scenario.load import load_scenario
    from spacectl.sim.loop import loop_for

    case_a = load_scenario(Path(__file__).parents[1] / "scenarios" / "paper" / "case_a.yaml")
    sim = case_a.spec.simulation.model_copy(update={"duration": 0.05})
    case_a = dataclasses.replace(case_a, spec=case_a.spec.model_copy(update={"simulation": sim}))
    types = controller_types()
    assert {"ctc", "ctc_smc", "tde_smc", "pd", "pd_jit", "pd_sig"} <= set(types)
    for name, ctype in types.items():
        settings = case_a.spec.controllers.get(name, {**PLUGIN_SETTINGS, "type": name})
        config = ctype.config.model_validate(settings)
        controller = ctype.build(name, config, case_a.robot)
        assert controller.period == settings["period"] and controller.type == name
        scenario = dataclasses.replace(case_a, controllers={name: controller})
        run = spacectl.simulate(scenario, name)
        assert run.status == "ok", name
        n = round(0.05 / controller.period) + 1
        np.testing.assert_allclose(run.t, np.arange(n) * controller.period, rtol=1e-12, atol=1e-15)
        assert np.all(np.isfinite(run.F)) and np.abs(run.F).max() > 0.0, name
        np.testing.assert_allclose(run.e, run.q_d - run.q, atol=1e-15)
        loop = loop_for(controller.law, bool(controller.signals))
        assert loop_for(controller.law, bool(controller.signals)) is loop  # once per law and process
        if name != "pd":
            generated = Path(sys.modules[loop.py_func.__module__].__file__)
            assert generated.parent == CACHE_DIR / "generated", name  # numba caches it there, as any module
            again = spacectl.simulate(scenario, name)
            np.testing.assert_array_equal(again.F, run.F)
            assert again.compile_time < 0.5, name  # the compiled loop is reused, not rebuilt


def test_a_plugin_declares_signals_and_a_law_of_none_stores_todays_columns(pd_plugin_installed, tmp_path):
    """pd_sig's declared signal is stored as sig.p_term.<dof> with its units, equal to K_P e from the stored
    e; the 13-argument laws (pd, pd_jit) run unchanged and store no sig.* column nor signals metadata."""
    import dataclasses

    from spacectl.scenario.load import load_scenario
    from spacectl.store.runs import load_run, read_timeseries

    case_a = load_scenario(
        Path(__file__).parents[1] / "scenarios" / "paper" / "case_a.yaml",
        overrides={"simulation.duration": 0.05},
    )
    kp = np.linspace(50.0, 150.0, 9)
    frames = {}
    for name in ("pd", "pd_jit", "pd_sig"):
        ctype = controller_types()[name]
        config = ctype.config.model_validate({**PLUGIN_SETTINGS, "type": name, "kp": kp.tolist()})
        scenario = dataclasses.replace(case_a, controllers={name: ctype.build(name, config, case_a.robot)})
        (outcome,) = spacectl.run_scenarios(scenario, out=tmp_path / "runs", force=True)
        assert outcome.status == "ok", outcome.error
        frames[name] = read_timeseries(outcome.path)
    for name in ("pd", "pd_jit"):
        assert not [c for c in frames[name].columns if c.startswith("sig.")]
        assert "signals" not in frames[name].attrs["spacectl"] and len(frames[name].columns) == 1 + 6 * 9
    with_signal = frames["pd_sig"]
    assert list(with_signal.columns[: 1 + 6 * 9]) == list(frames["pd_jit"].columns)
    for series in ("q", "dq", "F", "e"):  # the same law: the same numbers
        columns = [c for c in with_signal.columns if c.startswith(f"{series}.")]
        np.testing.assert_array_equal(with_signal[columns].to_numpy(), frames["pd_jit"][columns].to_numpy())
    run = load_run(tmp_path / "runs" / "case_a" / "pd_sig")
    np.testing.assert_array_equal(run.signal("p_term").values, kp * run.e)
    assert with_signal.attrs["spacectl"]["units"]["sig.p_term.base_x"] == "N"
    assert with_signal.attrs["spacectl"]["units"]["sig.p_term.arm1_j1"] == "N m"


def test_law_parameters_are_named_fields_of_the_config(paper_robot):
    """Generated from the config: per-DOF gains as arrays, the switching mode as an integer code."""
    from spacectl.control.ctc_smc import CTCSMCConfig

    config = CTCSMCConfig(period=1e-3, gain=[1.0] * 9, switching="sgn", **{"lambda": 5.0})
    params = config.law_parameters(9)
    assert params._fields == ("lambda_", "gain", "boundary_layer", "switching")
    np.testing.assert_array_equal(params.lambda_, np.full(9, 5.0))
    np.testing.assert_array_equal(params.boundary_layer, np.full(9, 0.05))
    assert params.switching == SGN and isinstance(params.switching, int)
