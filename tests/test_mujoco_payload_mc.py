"""bench/mujoco_payload_mc.py, the MuJoCo batch script of the payload Monte Carlo, simulates spacectl's study:
its per-sample RMS errors (Eq. 43) and final states against ``spacectl.simulate`` of the same samples.

Without Eq. 42's disturbances the two are the same computation (the exported MJCF, one RK4 step per control
period, F held) and agree to round-off (measured: RMS errors within 2e-13 relative, final q and dq within
6e-16). With them they differ by design: MuJoCo holds f_D(t_k, q_k) over the step where spacectl evaluates
f_D(t, q) at each RK4 stage. Measured on payload_mc's first two samples over the first 2 s of Case C's 10 s
(each run here): RMS errors within 4e-5 relative for the CTC, 1.4e-3 for the CTC-SMC, 5.6e-4 for the
TDE-SMC; final q within 5e-9, 8.4e-7, 2e-8 and dq within 1.7e-8, 1.1e-5, 7.6e-8 (over the full 10 s:
2.2e-5, 1.3e-4, 5.9e-4 and q within 3.4e-9, 9.0e-7, 2.0e-8).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import spacectl
from spacectl.run.expand import load_sweep
from spacectl.scenario.overrides import Override
from spacectl.sim.metrics import rms

pytest.importorskip("mujoco.batch")

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = 2
DURATION = 2.0  # s of the 10 s runs
# (RMS error, relative; final q and dq, absolute): round-off without f_D; with it, about 4x what was measured
WITHOUT_DISTURBANCE = (1e-10, 1e-12)
WITH_DISTURBANCE = {"ctc": (2e-4, 1e-7), "ctc_smc": (5e-3, 5e-5), "tde_smc": (2e-3, 5e-7)}


def _script():
    spec = importlib.util.spec_from_file_location("mujoco_payload_mc", ROOT / "bench" / "mujoco_payload_mc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def studies(tmp_path_factory: pytest.TempPathFactory):
    """(the script module, {disturbance on?: (study, the sweep, its scenario source)})."""
    mc = _script()
    folder = tmp_path_factory.mktemp("payload_mc")
    sweep_path = mc.sweep_file(folder, SAMPLES)
    sweep, source = load_sweep(sweep_path)
    out = {}
    for disturbance in (True, False):
        study = mc.prepare(sweep_path, disturbance=disturbance)
        study["duration"] = DURATION
        out[disturbance] = study
    return mc, sweep, source, out


def spacectl_runs(sweep, source, controller: str, disturbance: bool):
    runs = []
    for sample in sweep.samples:
        overrides = [*sweep.overrides(sample), Override("simulation.duration", DURATION, "test")]
        if not disturbance:
            overrides.append(Override("disturbances", None, "test"))
        runs.append(spacectl.simulate(source.load(overrides), controller))
    return runs


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["ctc", "ctc_smc", "tde_smc"])
@pytest.mark.parametrize("disturbance", [False, True], ids=["no_disturbance", "eq42"])
def test_mujoco_script_agrees_with_spacectl(studies, controller: str, disturbance: bool) -> None:
    mc, sweep, source, by_disturbance = studies
    study = by_disturbance[disturbance]
    ours = mc.run_controller(study, controller, threads=2)
    rms_tol, state_tol = WITH_DISTURBANCE[controller] if disturbance else WITHOUT_DISTURBANCE
    differences = []
    for i, run in enumerate(spacectl_runs(sweep, source, controller, disturbance)):
        assert run.status == spacectl.Status.OK
        assert np.isnan(ours["diverged_at"][i])
        theirs = rms(run.e)
        relative = np.abs(ours["rms"][i] - theirs) / theirs
        dq = np.abs(ours["q"][i] - run.q[-1]).max(), np.abs(ours["dq"][i] - run.dq[-1]).max()
        assert relative.max() <= rms_tol, (sweep.samples[i].id, relative)
        assert max(dq) <= state_tol, (sweep.samples[i].id, dq)
        differences.append(relative.max())
    if disturbance:  # the hold of f_D is a real difference, not round-off: the test would see a wrong f_D
        assert max(differences) > 1e-8


@pytest.mark.slow
def test_mujoco_script_stops_a_diverging_sample_where_spacectl_does(studies) -> None:
    """The CTC at 1 ms diverges (case_a_ctc_1ms.yaml): the script marks it at spacectl's sampling instant."""
    mc, sweep, source, by_disturbance = studies
    study = dict(by_disturbance[False])
    study["controllers"] = {"ctc": {**study["controllers"]["ctc"], "period": 0.001}}
    ours = mc.run_controller(study, "ctc", threads=1)
    for i, sample in enumerate(sweep.samples):
        overrides = [*sweep.overrides(sample), Override("disturbances", None, "test")]
        overrides += [Override("simulation.duration", DURATION, "test"), Override("controllers.ctc.period", 0.001, "t")]
        run = spacectl.simulate(source.load(overrides), "ctc")
        assert run.status == spacectl.Status.DIVERGED
        assert ours["diverged_at"][i] == pytest.approx(run.diverged_at, abs=1e-12)
        assert np.isnan(ours["rms"][i]).all()


@pytest.mark.slow
def test_bench_batch_mc_writes_both_sides(tmp_path: Path) -> None:
    """bench/bench_batch_mc.py end to end on two samples: both sides ran and were measured, as JSON."""
    import json
    import subprocess
    import sys

    out = tmp_path / "batch_mc.json"
    cmd = [sys.executable, str(ROOT / "bench" / "bench_batch_mc.py"), "--samples", "2", "--controllers", "tde_smc"]
    subprocess.run([*cmd, "--workers", "1", "--json", str(out)], check=True, capture_output=True, timeout=900)
    (entry,) = json.loads(out.read_text())["table"]
    assert (entry["samples"], entry["runs"], entry["workers"]) == (2, 2, 1)
    for side in ("spacectl", "mujoco"):
        assert entry[side]["exit"] == [0]
        assert entry[side]["wall"] > 0 and entry[side]["peak_rss_mb"] > 10
    assert entry["spacectl"]["disk_per_run"] > 0
    assert entry["ratio"] == pytest.approx(entry["spacectl"]["wall"] / entry["mujoco"]["wall"])
