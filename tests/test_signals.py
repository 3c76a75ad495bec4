"""Law signals (control/signals.py) checked against the stored series they claim to be, and matrix gains.

The signals are recomputed here from the stored time series alone: s = e' + Lambda e (Eq. 29) with e, e'
against the reference the controller received (q_d(t - tau) with a reference latency tau), N_hat from the
stored F and the finite-difference acceleration (Eq. 38).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli

import spacectl
from spacectl.control.ctc_smc import TYPE as CTC_SMC
from spacectl.control.ctc_smc import CTCSMCConfig
from spacectl.scenario.load import load_scenario
from spacectl.store.runs import load_run, read_timeseries

REPO = Path(__file__).resolve().parents[1]
CASE_C = REPO / "scenarios" / "paper" / "case_c.yaml"
SHORT = {"simulation.duration": 0.3, "trajectory.duration": 0.3}
DOFS = 9


def stored(tmp_path: Path, controller: str, overrides: dict | None = None, name: str = "runs"):
    """Case C (model mismatch, disturbances), 0.3 s, run into a store and loaded back."""
    scenario = load_scenario(CASE_C, overrides={**SHORT, **(overrides or {})})
    (outcome,) = spacectl.run_scenarios(scenario, out=tmp_path / name, controllers=[controller], force=True)
    assert outcome.status == "ok", outcome.error
    return load_run(outcome.path), scenario


def received(run, lag: int) -> tuple[np.ndarray, np.ndarray]:
    """(e, e') against the reference the controller received ``lag`` samples late (q_d at sample 0 before),
    from the stored q_d, dq_d, q, dq (the paper robot is planar: e = q_d - q)."""
    k = np.maximum(np.arange(run.t.size) - lag, 0)
    return run.q_d[k] - run.q, run.dq_d[k] - run.dq


@pytest.mark.parametrize("controller", ["ctc_smc", "tde_smc"])
@pytest.mark.parametrize("lag", [0, 3])
def test_the_recorded_s_is_de_plus_lambda_e_from_the_stored_series(tmp_path: Path, controller: str, lag: int):
    period = 0.001
    run, scenario = stored(tmp_path, controller, {"trajectory.reference_latency": lag * period})
    assert run.period == period
    lam = np.asarray(scenario.controllers[controller].params.lambda_)
    e, de = received(run, lag)
    if lag == 0:
        np.testing.assert_array_equal(e, run.e)  # the stored e is the one the law received
    s = run.signal("s").values
    assert s.shape == (run.t.size, DOFS) and np.abs(s).max() > 0.0
    # with a latency the law sampled q_d at k delta - tau, the store holds it at (k - lag) delta: an ulp apart
    tol = {"rtol": 1e-12, "atol": 1e-15} if lag == 0 else {"rtol": 1e-9, "atol": 1e-12 * np.abs(s).max()}
    np.testing.assert_allclose(s, de + lam * e, **tol)
    psi = np.asarray(scenario.controllers[controller].params.boundary_layer)
    np.testing.assert_array_equal(run.signal("in_layer").values, (np.abs(s) < psi).astype(float))
    frame = read_timeseries(run.path)
    assert frame.attrs["spacectl"]["units"]["sig.s.base_x"] == "m/s"
    assert frame.attrs["spacectl"]["units"]["sig.s.arm1_j1"] == "rad/s"
    assert frame.attrs["spacectl"]["units"]["sig.in_layer.arm1_j1"] == "1"


def test_the_tde_estimate_is_eq_38_from_the_stored_input_and_velocities(tmp_path: Path):
    run, scenario = stored(tmp_path, "tde_smc")
    params = scenario.controllers["tde_smc"].params
    N_hat = run.signal("N_hat").values
    np.testing.assert_array_equal(N_hat[0], np.zeros(DOFS))  # no history at the first sample
    k = 150
    expected = run.F[k - 1] - params.h_bar * (run.dq[k] - run.dq[k - 1]) / run.period
    np.testing.assert_allclose(N_hat[k], expected, rtol=1e-12)
    all_k = run.F[:-1] - params.h_bar * np.diff(run.dq, axis=0) / run.period
    np.testing.assert_allclose(N_hat[1:], all_k, rtol=1e-10, atol=1e-9 * np.abs(run.F).max())
    assert read_timeseries(run.path).attrs["spacectl"]["units"]["sig.N_hat.arm1_j1"] == "N m"


def test_ctc_shows_its_commanded_acceleration_of_the_nominal_model(tmp_path: Path):
    run, scenario = stored(tmp_path, "ctc")
    nominal = scenario.robot
    k = 120
    ddq = run.signal("ddq_cmd").values[k]
    H = nominal.mass_matrix(run.q[k])
    C = nominal.bias_forces(run.q[k], run.dq[k])
    np.testing.assert_allclose(H @ ddq, run.F[k] - C, rtol=1e-9, atol=1e-9 * np.abs(run.F[k]).max())


def test_a_matrix_lambda_equal_to_the_diagonal_gives_the_vector_runs_numbers(tmp_path: Path):
    lam = [5.0, 4.0, 6.0, 5.0, 5.5, 5.0, 4.5, 5.0, 5.0]
    matrix = np.diag(lam).tolist()
    for controller in ("ctc_smc", "tde_smc"):
        key = f"controllers.{controller}.lambda"
        vector, _ = stored(tmp_path, controller, {key: lam}, "vector")
        full, scenario = stored(tmp_path, controller, {key: matrix}, "matrix")
        assert scenario.controllers[controller].params.lambda_.shape == (DOFS, DOFS)
        for series in ("q", "dq", "F", "e"):
            np.testing.assert_array_equal(getattr(full, series), getattr(vector, series), err_msg=series)
        np.testing.assert_array_equal(full.signal("s").values, vector.signal("s").values)
        metrics = [json.loads((run.path / "metrics.json").read_text()) for run in (vector, full)]
        assert metrics[0]["rms_error"] == metrics[1]["rms_error"] and metrics[0]["rms_input"] == metrics[1]["rms_input"]


def test_a_full_matrix_lambda_couples_the_dofs_in_s(tmp_path: Path):
    """An off-diagonal Lambda: s = e' + Lambda e with the matrix product, as recorded."""
    lam = 5.0 * np.eye(DOFS)
    lam[3, 4] = lam[4, 3] = 1.0
    run, _ = stored(tmp_path, "ctc_smc", {"controllers.ctc_smc.lambda": lam.tolist()})
    e, de = received(run, 0)
    np.testing.assert_allclose(run.signal("s").values, de + e @ lam.T, rtol=1e-12, atol=1e-15)


def test_the_built_in_law_with_no_signals_asked_writes_none(paper_robot):
    """A call with an empty signals array (a benchmark of the law alone) gives the same F."""
    cfg = CTCSMCConfig(period=1e-3, gain=1.0, **{"lambda": 5.0})
    ctl = CTC_SMC.build("ctc_smc", cfg, paper_robot)
    rng = np.random.default_rng(7)
    q = np.zeros(DOFS)
    dq, ddq_d, e, de = (rng.normal(size=DOFS) for _ in range(4))
    model, data = paper_robot.kernel_model, paper_robot.data
    args = (ctl.params, ctl.new_memory(), model, data, 0.0, 1e-3, q, dq, q, dq, ddq_d, e, de)
    full = np.full((2, DOFS), np.nan)
    F = ctl.law(*args, full)
    np.testing.assert_array_equal(ctl.law(*args, np.zeros((0, DOFS))), F)
    np.testing.assert_array_equal(full[0], de + 5.0 * e)


BAD_LAMBDA = {
    "not_pd": ("[[1.0, 2.0], [2.0, 1.0]]", "a matrix must be positive definite: its smallest eigenvalue is -1"),
    "not_symmetric": ("[[1.0, 0.5], [0.0, 1.0]]", "a matrix must be symmetric: entry [0][1] is 0.5, [1][0] is 0.0"),
    "ragged": ("[[1.0, 0.0], [0.0]]", "a matrix must be square: 2 rows of 2 numbers each"),
    "wrong_size": ("[[2.0, 0.0], [0.0, 2.0]]", "needs a 9 x 9 matrix"),
}


def test_a_bad_matrix_lambda_is_located_one_line_exit_2_in_a_real_process(cli: Cli, tmp_path: Path):
    paths = {}
    for case, (matrix, _) in BAD_LAMBDA.items():
        paths[case] = tmp_path / f"{case}.yaml"
        paths[case].write_text(
            f"name: {case}\nextends: {CASE_C}\ncontrollers:\n  ctc_smc:\n    lambda: {matrix}\n"
        )  # fmt: skip
    result = cli.process("validate", *paths.values())
    assert result.exit_code == 2 and "Traceback" not in result.output and result.stdout == ""
    lines = result.stderr.splitlines()
    for case, (_, message) in BAD_LAMBDA.items():
        said = [line for line in lines if line.startswith(f"{paths[case]}:")]
        assert len(said) == 1, said
        assert said[0].startswith(f"{paths[case]}:5:") and "controllers.ctc_smc.lambda" in said[0], said
        assert message in said[0], said
    assert not (tmp_path / "runs").exists()


def test_signals_read_back_from_the_store_as_simulated(tmp_path: Path):
    run, scenario = stored(tmp_path, "tde_smc")
    again = spacectl.simulate(scenario, "tde_smc")
    assert [s.name for s in run.signals] == ["s", "in_layer", "N_hat"]
    assert again.to_frame().equals(run.to_frame())
    assert run.to_frame().attrs["spacectl"]["signals"][2] == {
        "name": "N_hat",
        "unit": {"linear": "N", "rotational": "N m"},
    }


def test_compare_tabulates_a_signals_rms_and_refuses_one_no_run_has(cli: Cli, tmp_path: Path):
    """compare --metric sig.s: the RMS of the stored s per DOF, of the runs that have it (CTC has none)."""
    for controller in ("ctc", "ctc_smc", "tde_smc"):
        stored(tmp_path, controller)
    result = cli("compare", tmp_path / "runs", "--metric", "sig.s", "--format", "json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    rows = {row["controller"]: row for row in doc["runs"]}
    assert doc["units"]["base_x"] == "m/s" and doc["units"]["arm1_j1"] == "rad/s"
    assert set(rows) == {"ctc_smc", "tde_smc"}
    for controller, row in rows.items():
        s = load_run(tmp_path / "runs" / "case_c" / controller).signal("s").values
        expected = np.sqrt(np.mean(s * s, axis=0))
        np.testing.assert_allclose([row["values"][d] for d in doc["dofs"]], expected, rtol=1e-14)
    bad = cli.process("compare", tmp_path / "runs", "--metric", "sig.nope")
    assert bad.exit_code == 2 and bad.stdout == "" and "Traceback" not in bad.output
    assert bad.stderr.strip() == "error: no run has the law signal 'nope' (sig.nope.<dof>)"
