"""The sampled-data closed loop on the paper's scenarios (Sections 3-4): what must hold, and divergence."""

from __future__ import annotations

import dataclasses
import importlib
import itertools
from pathlib import Path

import numpy as np
import pytest
from support.robots import packed

import spacectl
from spacectl.scenario.load import load_scenario
from spacectl.sim.metrics import metrics

PAPER = Path(__file__).parents[1] / "scenarios" / "paper"
simulate = importlib.import_module("spacectl.sim.loop")  # the module (spacectl.sim.loop is also a function)


@pytest.fixture(scope="module")
def cases():
    return {c: load_scenario(PAPER / f"case_{c}.yaml") for c in ("a", "b", "c", "d")}


@pytest.fixture(scope="module")
def runs(cases):
    """Every controller of Cases A-D, run once for the module."""
    return {(c, name): spacectl.simulate(s, name) for c, s in cases.items() for name in s.controllers}


def _max_rms(run) -> float:
    return max(metrics(run).rms_error.values())


@pytest.mark.slow
def test_perfect_model_ctc_tracks_to_numerical_precision(runs):
    run = runs[("a", "ctc")]
    assert run.status == "ok"
    assert _max_rms(run) < 1e-8


@pytest.mark.slow
def test_every_paper_run_is_ok_and_momentum_balances(runs):
    for key, run in runs.items():
        assert run.status == "ok", key
        drift = metrics(run).momentum_drift
        assert drift["linear"] < 1e-9 and drift["angular"] < 1e-9, key


@pytest.mark.slow
def test_tde_smc_approaches_ideal_tracking_as_delta_shrinks(runs):
    """Case D: the TDE error falls with delta (its TDE error is O(delta)) on every DOF."""
    rms = [
        np.array(list(metrics(runs[("d", f"tde_smc_{d}")]).rms_error.values())) for d in ("4ms", "2ms", "1ms", "0p5ms")
    ]
    for coarse, fine in itertools.pairwise(rms):
        assert np.all(fine < coarse)
    assert np.all(rms[-1] < 0.25 * rms[0])


@pytest.mark.slow
def test_tde_smc_almost_immune_to_disturbance_and_payload(runs):
    """The paper's claim 2 for the TDE-based SMC: Cases B and C stay within a factor 2 of Case A."""
    a = _max_rms(runs[("a", "tde_smc")])
    assert _max_rms(runs[("b", "tde_smc")]) < 2 * a
    assert _max_rms(runs[("c", "tde_smc")]) < 2 * a


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["ctc_smc", "tde_smc"])
def test_sliding_variable_stays_in_the_boundary_layer(cases, runs, controller):
    """After reaching (t > 0.1 s), |s_i| = |de_i + Lambda e_i| <= psi_i (Eqs. 29, 35)."""
    run = runs[("c", controller)]
    cfg = cases["c"].spec.controllers[controller]
    s = run.de + cfg["lambda"] * run.e
    after = run.t > 0.1
    assert np.abs(s[after]).max() <= cfg["boundary_layer"]


@pytest.mark.slow
def test_payload_changes_the_plant_not_the_controllers_model(cases, runs):
    b, c = cases["b"], cases["c"]
    np.testing.assert_array_equal(packed(c.robot.model), packed(b.robot.model))  # nominal: what controllers know
    assert c.plant.model.mass[3] == 13.0 and c.robot.model.mass[3] == 10.0
    for name in c.controllers:
        for mine, theirs in zip(c.controllers[name].params, b.controllers[name].params, strict=True):
            np.testing.assert_array_equal(mine, theirs)
    assert _max_rms(runs[("c", "ctc")]) > 1.05 * _max_rms(runs[("b", "ctc")])  # the model error shows


def test_ctc_at_one_millisecond_diverges():
    scenario = load_scenario(PAPER / "case_a_ctc_1ms.yaml")
    run = spacectl.simulate(scenario, "ctc")
    assert run.status == "diverged"
    assert 0.0 < run.diverged_at < 1.0
    assert np.all(np.isfinite(run.e)) and np.all(np.isfinite(run.F))  # nothing recorded past the divergence
    m = metrics(run)
    assert m.rms_error is None and m.rms_input is None and m.diverged_at == run.diverged_at


@pytest.mark.slow
def test_same_scenario_gives_bit_identical_results(cases, runs):
    again = spacectl.simulate(cases["c"], "tde_smc")
    first = runs[("c", "tde_smc")]
    assert metrics(again) == metrics(first)
    np.testing.assert_array_equal(again.q, first.q)


@pytest.mark.slow
def test_integration_step_does_not_change_the_results(cases, runs):
    """RK4 at 1 ms vs 62.5 us within each period (F held): RMS errors agree to 1e-8 relative."""
    scenario = cases["c"]
    fine_sim = scenario.spec.simulation.model_copy(update={"max_step": 6.25e-5})
    fine = dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"simulation": fine_sim}))
    coarse = metrics(runs[("c", "tde_smc")]).rms_error
    refined = metrics(spacectl.simulate(fine, "tde_smc")).rms_error
    for dof, value in coarse.items():
        assert refined[dof] == pytest.approx(value, rel=1e-8)


def test_no_sample_after_the_end(cases):
    """Samples at t_k = k delta <= duration, also when duration is not a multiple of delta."""
    scenario = cases["a"]
    sim = scenario.spec.simulation.model_copy(update={"duration": 0.05})
    short = dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"simulation": sim}))
    ctrl = dataclasses.replace(scenario.controllers["tde_smc"], period=0.003)
    run = spacectl.simulate(dataclasses.replace(short, controllers={"tde_3ms": ctrl}), "tde_3ms")
    np.testing.assert_allclose(run.t, np.arange(17) * 0.003)
    assert run.t[-1] <= 0.05


@pytest.mark.slow
def test_spatial_three_arm_capture_runs_every_controller():
    """Beyond the paper: the spatial robot (quaternion base, 7-, 6- and 4-link arms) tracks its grasp targets."""
    scenario = load_scenario(Path(__file__).parents[1] / "scenarios" / "spatial" / "three_arm_capture.yaml")
    results = {name: metrics(spacectl.simulate(scenario, name)) for name in scenario.controllers}
    for name, m in results.items():
        assert m.status == "ok", name
        assert m.momentum_drift["linear"] < 1e-9 and m.momentum_drift["angular"] < 1e-9, name
    worst = {name: max(m.rms_error.values()) for name, m in results.items()}
    # the 0.05 N m joint disturbances are large for the light wrists (H_ii ~ 0.004 kg m^2): the CTC's
    # modest gains leave centiradians there, the TDE-SMC estimates and cancels them
    assert worst["tde_smc"] < 1e-4 < worst["ctc_smc"] < worst["ctc"] < 0.1
    final_goal = scenario.reference.q_goal
    run = spacectl.simulate(scenario, "tde_smc")
    np.testing.assert_allclose(run.q[-1, 7:], final_goal[7:], atol=1e-3)  # the arms reached their goals


@pytest.fixture(scope="module")
def short_case_c(cases):
    """Case C's TDE-SMC over 0.3 s: enough samples for several chunks."""
    spec = cases["c"].spec
    return dataclasses.replace(
        cases["c"], spec=spec.model_copy(update={"simulation": spec.simulation.model_copy(update={"duration": 0.3})})
    )


def test_chunks_do_not_change_the_run(short_case_c, monkeypatch):
    """The compiled loop returns to Python every STEPS_PER_CHUNK steps; where it does cannot matter."""
    whole = spacectl.simulate(short_case_c, "tde_smc")
    monkeypatch.setattr(simulate, "STEPS_PER_CHUNK", 7)
    chunked = spacectl.simulate(short_case_c, "tde_smc")
    for name in ("t", "q", "dq", "q_d", "dq_d", "F", "e", "momentum_residual"):
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name), err_msg=name)


def test_progress_reports_the_simulated_time_and_stop_interrupts(short_case_c, monkeypatch):
    monkeypatch.setattr(simulate, "STEPS_PER_CHUNK", 50)
    seen: list[tuple[str, float]] = []
    sc, ctrl = short_case_c, short_case_c.controllers["tde_smc"]
    kwargs = dict(
        scenario=sc.name, controller=ctrl, nominal=sc.robot, plant=sc.plant, reference=sc.reference,
        disturbance=sc.disturbance, q0=sc.q0, dq0=sc.dq0, duration=0.3, substeps=1, max_error=1.0,
    )  # fmt: skip
    simulate.closed_loop(**{**kwargs, "duration": 0.01})  # the loop compiled or loaded in this process first
    simulate.closed_loop(**kwargs, progress=lambda phase, t: seen.append((phase, t)))
    times = [t for phase, t in seen if phase == "running"]
    assert [phase for phase, _ in seen] == ["running"] * 7  # compiled already: no compile phase
    assert len(times) == 7 and times == sorted(times) and times[-1] == pytest.approx(0.3)  # 301 samples, 50 a chunk
    calls = []
    with pytest.raises(simulate.Interrupted, match=r"stopped at t = 0\.1 s"):
        simulate.closed_loop(**kwargs, stop=lambda: calls.append(1) or len(calls) == 2)


@pytest.mark.slow
def test_the_api_logs_the_kernel_load_once_per_process(tmp_path):
    """A notebook user learns why the first call waits: one log record, the first time only."""
    import subprocess
    import sys

    code = (
        "import logging, spacectl\n"
        "logging.basicConfig(level=logging.INFO, format='%(name)s %(levelname)s %(message)s')\n"
        f"s = spacectl.load_scenario({str(PAPER / 'case_a.yaml')!r}, overrides={{'simulation.duration': 0.05, "
        "'trajectory.duration': 0.05})\n"
        "spacectl.simulate(s, 'tde_smc'); spacectl.simulate(s, 'tde_smc')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    records = [line for line in done.stderr.splitlines() if line.startswith("spacectl ")]
    assert len(records) == 1, done.stderr
    assert "kernels" in records[0] and ("INFO loading" in records[0] or "WARNING compiling" in records[0])
