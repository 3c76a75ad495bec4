"""Runs simulated together (spacectl.sim.batch_loop.closed_loop_batch) give each run what the single loop
(spacectl.sim.loop.closed_loop) gives it, bit for bit: np.array_equal on every series (t, q, dq, q_d, dq_d, F,
e, q_m, dq_m, F_cmd, the law's signals), the status, diverged_at, the reason and the momentum residual. A
batch mixes the runs the structure-of-arrays loop takes (Case C with its Eq. 42 disturbances and drawn
payloads, a run that diverges mid-batch) and runs it leaves to the single loop (seeded sensor noise,
actuators, the compiled plugin laws of tests/plugin_pd); a sweep's runs batched store what they store alone.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from spacectl.run.simulation import loop_inputs, simulate, simulate_batch
from spacectl.scenario.load import load_scenario
from spacectl.sim.batch_loop import batch_key, batchable, closed_loop_batch
from spacectl.sim.loop import Interrupted

REPO = Path(__file__).resolve().parents[1]
CASE_C = REPO / "scenarios" / "paper" / "case_c.yaml"
HARDWARE = REPO / "scenarios" / "studies" / "case_c_hardware.yaml"
PLUGIN = Path(__file__).parent / "plugin_pd"
SHORT = {"simulation.duration": 0.3}

SERIES = ("t", "q", "dq", "q_d", "dq_d", "F", "e", "q_m", "dq_m", "F_cmd", "momentum_residual")


def variants() -> list:
    """Case C as it is, two drawn payloads (each its own plant), the hardware study (sensor noise of two
    seeds, quantisation, actuators), and a run whose error bound it leaves within the batch (diverged)."""
    return [
        load_scenario(CASE_C, overrides=SHORT),
        load_scenario(CASE_C, overrides={**SHORT, "payload.arm1.plant.mass": 4.5, "payload.arm2.plant.mass": 0.5}),
        load_scenario(CASE_C, overrides={**SHORT, "payload.arm1.plant.mass": 1.0e-3}),
        load_scenario(HARDWARE, overrides=SHORT),
        load_scenario(HARDWARE, overrides={**SHORT, "sensors.seed": 2}),
        load_scenario(CASE_C, overrides={**SHORT, "simulation.max_error": 2e-7}),
    ]


def assert_same(batched, single) -> None:
    """Bit for bit: every series, the status, diverged_at, the reason, the signals."""
    for name in SERIES:
        a, b = getattr(batched, name), getattr(single, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), name
    assert (batched.status, batched.diverged_at, batched.reason) == (single.status, single.diverged_at, single.reason)
    assert [s.name for s in batched.signals] == [s.name for s in single.signals]
    for a, b in zip(batched.signals, single.signals, strict=True):
        assert np.array_equal(a.values, b.values, equal_nan=True), a.name


@pytest.mark.parametrize("controller", ["ctc", "ctc_smc", "tde_smc"])
def test_every_builtin_law_batched_is_the_single_loop_bit_for_bit(controller: str) -> None:
    scenarios = variants()
    batched = simulate_batch([(s, controller) for s in scenarios])
    singles = [simulate(s, controller) for s in scenarios]
    statuses = [r.status for r in singles]
    assert "diverged" in statuses and statuses.count("ok") >= 4  # a run ends mid-batch, the others go on
    assert singles[-1].diverged_at is not None and 0.0 < singles[-1].diverged_at < 0.3
    assert not np.array_equal(singles[0].q, singles[1].q)  # the plants differ
    assert singles[3].q_m is not None and not np.array_equal(singles[3].q_m, singles[4].q_m)  # seeded noise
    for b, s in zip(batched, singles, strict=True):
        assert_same(b, s)


@pytest.fixture
def plugin(monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGIN))
    import spacectl_pd_plugin

    yield spacectl_pd_plugin
    sys.modules.pop("spacectl_pd_plugin", None)


@pytest.mark.parametrize("name", ["pd_jit", "pd_sig"])
def test_a_compiled_plugin_law_batched_is_the_single_loop_bit_for_bit(plugin, name: str) -> None:
    """A law with no structure-of-arrays form (a plugin's): its runs made by the single loop, the same."""
    ctype = {"pd_jit": plugin.JIT_TYPE, "pd_sig": plugin.SIG_TYPE}[name]
    config = plugin.PDConfig(type=name, period=0.002, kp=np.linspace(50.0, 150.0, 9).tolist(), kd=10.0)
    scenarios = []
    for s in variants():
        scenarios.append(dataclasses.replace(s, controllers={name: ctype.build(name, config, s.robot)}))
    batched = simulate_batch([(s, name) for s in scenarios])
    for b, s in zip(batched, [simulate(s, name) for s in scenarios], strict=True):
        assert_same(b, s)
    assert batched[0].signals if name == "pd_sig" else not batched[0].signals


def test_what_a_batch_shares_and_what_falls_back() -> None:
    """Runs of different laws, periods or durations are not one batch (ValueError); a plain-Python law
    is not batchable; runs differing only in payloads, hardware and bounds share a key."""
    scenarios = variants()
    keys = {batch_key(loop_inputs(s, "tde_smc")) for s in scenarios}
    assert len(keys) == 1
    longer = load_scenario(CASE_C, overrides={"simulation.duration": 0.4})
    assert batch_key(loop_inputs(longer, "tde_smc")) not in keys
    assert batch_key(loop_inputs(scenarios[0], "ctc")) not in keys
    with pytest.raises(ValueError, match="must share"):
        closed_loop_batch([loop_inputs(scenarios[0], "ctc"), loop_inputs(scenarios[0], "tde_smc")])
    plain = dataclasses.replace(
        scenarios[0].controllers["tde_smc"], law=scenarios[0].controllers["tde_smc"].law.py_func
    )
    assert not batchable(dataclasses.replace(loop_inputs(scenarios[0], "tde_smc"), controller=plain))


def test_a_stop_request_ends_the_batch_between_chunks() -> None:
    scenario = load_scenario(CASE_C, overrides={"simulation.duration": 5.0})
    seen = []
    with pytest.raises(Interrupted, match="a batch of 2 runs"):
        simulate_batch(
            [(scenario, "tde_smc")] * 2, progress=lambda phase, t: seen.append((phase, t)), stop=lambda: True
        )
    assert seen[-1][0] == "running" and 0.0 < seen[-1][1] < 5.0


def sweep_file(tmp_path: Path) -> Path:
    """A short payload Monte Carlo of Case C (two controllers, six draws, one run held to a bound it leaves)."""
    (tmp_path / "base.yaml").write_text(
        f"name: short\nextends: {CASE_C}\nsimulation: {{duration: 0.2}}\ntrajectory: {{duration: 0.2}}\n"
    )
    path = tmp_path / "mc.yaml"
    path.write_text(
        "name: mc\nscenario: base.yaml\ncontrollers: [ctc_smc, tde_smc]\nsamples: 3\nseed: 3\n"
        "grid:\n  simulation.max_error: [1.0, 1.0e-6]\n"
        "draws:\n  payload.arm1.plant.mass: {uniform: [0.0, 6.0]}\n  payload.arm2.plant.mass: {uniform: [0.0, 6.0]}\n"
    )
    return path


def plan_jobs(sweep, tmp_path: Path) -> list:
    """The sweep's jobs as its plan makes them (in a store of its own)."""
    from spacectl.run.plan import plan_sweep
    from spacectl.store.sweep import StoreState

    return plan_sweep(sweep, tmp_path / "plan", state=StoreState()).jobs


def test_a_sweep_run_batched_stores_what_it_stores_run_alone(tmp_path: Path) -> None:
    """The same sweep with its runs in batches and each alone: the same row of every run in the sweep's
    dataset (every indicator, all but the times) and the same summary, a run that diverged among them."""
    from spacectl.run.execute import run_sweep
    from spacectl.run.executors import ThreadExecutor
    from spacectl.run.expand import load_sweep
    from spacectl.store import sweep_table

    sweep, _ = load_sweep(sweep_file(tmp_path))
    results = {}
    for batch in (1, 4):
        with ThreadExecutor(1) as executor:
            results[batch] = run_sweep(sweep, tmp_path / f"out{batch}", executor, batch=batch)
    alone, batched = results[1], results[4]
    assert len(alone.outcomes) == len(batched.outcomes) == 12
    assert {o.status for o in batched.outcomes} == {"ok", "diverged"}
    a, b = (sweep_table.frame(r.root) for r in (alone, batched))
    assert len(a) == 12
    untimed = [c for c in a.columns if not c.endswith("_time")]
    pd.testing.assert_frame_equal(a[untimed], b[untimed])
    columns = [c for c in alone.frame.columns if c not in ("wall_time", "compile_time", "elapsed")]
    pd.testing.assert_frame_equal(alone.frame[columns], batched.frame[columns])


@pytest.mark.slow
def test_a_sweep_batched_on_a_process_pool_stores_what_threads_store_run_alone(tmp_path: Path, monkeypatch) -> None:
    """Batches sent to worker processes (pickled jobs in, one outcome per run back): the same metrics."""
    from spacectl.run import execute
    from spacectl.run.execute import run_sweep
    from spacectl.run.executors import ProcessExecutor, ThreadExecutor
    from spacectl.run.expand import load_sweep

    sweep, _ = load_sweep(sweep_file(tmp_path))
    with ThreadExecutor(1) as executor:
        alone = run_sweep(sweep, tmp_path / "alone", executor, batch=1)
    monkeypatch.setattr(execute, "UNITS_PER_WORKER", 1)  # six runs per controller: batches of three
    assert execute._units(plan_jobs(sweep, tmp_path), 16, 2)[0] == (0, 2, 4)
    with ProcessExecutor(2) as executor:
        pooled = run_sweep(sweep, tmp_path / "pooled", executor, batch=16)
    columns = [c for c in alone.frame.columns if c not in ("wall_time", "compile_time", "elapsed")]
    pd.testing.assert_frame_equal(alone.frame[columns], pooled.frame[columns])


def test_a_sweep_is_cut_into_batches_of_one_controller_enough_for_every_worker(tmp_path: Path) -> None:
    from spacectl.run.execute import _units

    jobs = plan_jobs(load_sweep_file(tmp_path), tmp_path)  # 6 samples x (ctc_smc, tde_smc), interleaved
    assert _units(jobs, 16, 1) == [(0, 2), (1, 3), (4, 6), (5, 7), (8, 10), (9, 11)]  # four units per worker
    assert _units(jobs, 16, 2) == [(i,) for i in range(12)]  # too few runs to batch for two workers
    assert _units(jobs, 1, 1) == [(i,) for i in range(12)]
    assert sorted(i for unit in _units(jobs, 2, 1) for i in unit) == list(range(12))


def load_sweep_file(tmp_path: Path):
    from spacectl.run.expand import load_sweep

    return load_sweep(sweep_file(tmp_path))[0]
