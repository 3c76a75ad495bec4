"""sensors: and actuators: in the loop (spacectl.sim.sensors, spacectl.sim.actuators), through the real loop on
short runs of the paper's Case C robot: neutral sections are the loop without them, bit for bit; each element
does what it says in the stored series; bad settings are one located line.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.refusals import refused

import spacectl
from spacectl.control import Controller
from spacectl.model.kinematics import configuration_error
from spacectl.scenario.load import load_scenario
from spacectl.sim.actuators import ActuatorModel, peak_at_rest
from spacectl.sim.metrics import metrics
from spacectl.sim.sensors import SensorModel, noise_tables

REPO = Path(__file__).resolve().parents[1]
CASE_C = REPO / "scenarios" / "paper" / "case_c.yaml"
SHORT = {"simulation.duration": 0.2}


def case_c(**sections) -> spacectl.Scenario:
    return load_scenario(CASE_C, overrides={**SHORT, **sections})


NEUTRAL = {
    "sensors": {
        "q_noise": 0.0, "dq_noise": 0.0, "seed": 7, "counts_per_rev": None, "resolution": None,
        "velocity": "measured", "velocity_filter_hz": None, "delay": 0.0,
    },
    "actuators": {"f_max": math.inf, "rate": math.inf, "tau": 0.0, "delay": 0.0},
}  # fmt: skip


def test_neutral_sections_are_no_sections_bit_for_bit() -> None:
    """Every field at its neutral value resolves to no pipeline: the same metrics and the same stored columns,
    to the bit, as the scenario without the sections."""
    plain, neutral = case_c(), case_c(**NEUTRAL)
    assert neutral.spec.sensors is not None and neutral.spec.actuators is not None
    assert neutral.sensors is None and neutral.actuators is None
    for name in plain.controllers:
        a, b = spacectl.simulate(plain, name), spacectl.simulate(neutral, name)
        ma, mb = metrics(a), metrics(b)
        assert (ma.rms_error, ma.rms_input, ma.peak_error) == (mb.rms_error, mb.rms_input, mb.peak_error), name
        fa, fb = a.to_frame(), b.to_frame()
        assert list(fa.columns) == list(fb.columns)
        assert fa.equals(fb), name


def test_the_pipelines_at_neutral_values_are_the_identity() -> None:
    """Forced to run at neutral values, both pipelines hand on exactly what they receive: the same run to the
    bit, q_m = q, dq_m = dq, F_cmd = F."""
    plain = case_c()
    nv, nq = plain.robot.nv, plain.robot.nq
    sensors = SensorModel(np.zeros(nv), np.zeros(nv), 0, np.zeros(nq), False, None, 0.0)
    actuators = ActuatorModel(np.full(nv, math.inf), np.full(nv, math.inf), np.zeros(nv), 0.0)
    forced = dataclasses.replace(plain, sensors=sensors, actuators=actuators)
    for name in ("ctc", "tde_smc"):
        a, b = spacectl.simulate(plain, name), spacectl.simulate(forced, name)
        for series in ("q", "dq", "F", "e"):
            np.testing.assert_array_equal(getattr(a, series), getattr(b, series))
        np.testing.assert_array_equal(b.q_m, b.q)
        np.testing.assert_array_equal(b.dq_m, b.dq)
        np.testing.assert_array_equal(b.F_cmd, b.F)
        assert a.F_cmd is None and a.q_m is None


def test_saturation_holds_exactly_in_the_stored_input() -> None:
    """A limit on the DOFs where the law's input exceeds the disturbance's peak at rest well (the others free)."""
    scenario = case_c()
    free = spacectl.simulate(scenario, "tde_smc")
    peak = np.abs(free.F).max(axis=0)
    rest = peak_at_rest(scenario.robot.model.kind, scenario.disturbance, scenario.q0, 9, 0.2, 0.001)
    limited = 0.6 * peak > 1.01 * rest
    assert limited.sum() >= 3
    limit = {name: float(0.6 * peak[i]) for i, name in enumerate(free.dof_names) if limited[i]}
    run = spacectl.simulate(case_c(actuators={"f_max": limit}), "tde_smc")
    bounds = np.where(limited, 0.6 * peak, math.inf)
    assert (np.abs(run.F) <= bounds).all()
    assert (np.abs(run.F) == bounds).any(axis=0)[limited].all()  # the limit acts on every limited DOF
    assert (np.abs(run.F_cmd) > bounds).any()  # the law asked for more
    frame = run.to_frame()
    assert "F_cmd.arm1_j1" in frame and "q_m.base_x" not in frame


def test_a_rate_limit_bounds_the_stored_increments() -> None:
    free = spacectl.simulate(case_c(), "ctc_smc")
    rate = 0.3 * float(np.abs(np.diff(free.F, axis=0)).max()) / free.period  # N/s and N m/s alike
    run = spacectl.simulate(case_c(actuators={"rate": rate}), "ctc_smc")
    steps = np.abs(np.diff(np.vstack([np.zeros(run.F.shape[1]), run.F]), axis=0))  # from F_-1 = 0
    bound = rate * run.period
    assert (steps <= bound * (1 + 1e-12)).all()
    assert (steps > bound * (1 - 1e-9)).any()  # the limit acts


def test_the_lag_is_its_exact_discretisation() -> None:
    """A first-order lag on an open-loop input: the plant receives the lag's mean over each period of the held
    command (spacectl.sim.actuators), checked against the closed form of tau y' = u - y."""
    tau, period = 0.004, 0.001
    scenario = probe_scenario(case_c(actuators={"tau": tau}), period)
    run = spacectl.simulate(scenario, "probe")
    u = run.F_cmd
    y, expected = np.zeros(u.shape[1]), []
    for k in range(len(run.t)):
        expected.append(u[k] + (y - u[k]) * tau / period * (1 - math.exp(-period / tau)))
        y = u[k] + (y - u[k]) * math.exp(-period / tau)
    np.testing.assert_allclose(run.F, np.array(expected), rtol=1e-12, atol=1e-15)


def open_loop(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
    """An input of time only, so that a delayed run's command is the undelayed one's."""
    return np.array([0.1 * math.sin(30.0 * t + i) for i in range(dq.shape[0])])


def probe_scenario(scenario: spacectl.Scenario, period: float, law=open_loop) -> spacectl.Scenario:
    return dataclasses.replace(scenario, controllers={"probe": Controller("probe", "probe", period, law, ())})


def test_a_computation_delay_shifts_the_applied_input_by_whole_samples() -> None:
    """Applied F_k = the undelayed run's commanded F_k-3 (0 before); in a closed loop, F_k = F_cmd,k-3."""
    k_d, period = 3, 0.001
    undelayed = spacectl.simulate(probe_scenario(case_c(), period), "probe")
    delayed = spacectl.simulate(probe_scenario(case_c(actuators={"delay": k_d * period}), period), "probe")
    np.testing.assert_array_equal(delayed.F[k_d:], undelayed.F[:-k_d])
    assert not delayed.F[:k_d].any()
    closed = spacectl.simulate(case_c(actuators={"delay": 0.002}), "tde_smc")
    np.testing.assert_array_equal(closed.F[2:], closed.F_cmd[:-2])


def test_quantised_measurements_lie_on_the_grid_and_the_law_reads_them() -> None:
    seen = []

    def probe(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
        seen.append((q.copy(), dq.copy(), e.copy()))
        return np.zeros(dq.shape[0])

    counts, metres = 4096, 1e-3
    sensors = {"counts_per_rev": counts, "resolution": {"base_x": metres, "base_y": metres}, "q_noise": 1e-4}
    scenario = probe_scenario(case_c(sensors=sensors), 0.001, probe)
    run = spacectl.simulate(scenario, "probe")
    quantum = np.array([metres, metres] + [2 * math.pi / counts] * 7)
    steps = run.q_m / quantum
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    assert (run.q_m != run.q).any()
    np.testing.assert_array_equal(np.array([s[0] for s in seen]), run.q_m)
    np.testing.assert_array_equal(np.array([s[1] for s in seen]), run.dq_m)
    np.testing.assert_array_equal(np.array([s[2] for s in seen]), run.q_d - run.q_m)  # e against q_m
    np.testing.assert_array_equal(run.e, run.q_d - run.q)  # the indicators stay against the true state


def test_velocity_by_difference_filtered_and_a_measurement_delay() -> None:
    k_d, period, f_c = 2, 0.001, 50.0
    diff = spacectl.simulate(case_c(sensors={"velocity": "difference"}), "tde_smc")
    np.testing.assert_array_equal(diff.dq_m[1:], (diff.q_m[1:] - diff.q_m[:-1]) / period)
    assert not diff.dq_m[0].any()
    filt = spacectl.simulate(case_c(sensors={"velocity": "difference", "velocity_filter_hz": f_c}), "tde_smc")
    a, v = math.exp(-2 * math.pi * f_c * period), np.zeros(diff.dq.shape[1])
    for k in range(1, len(filt.t)):
        v = a * v + (1 - a) * (filt.q_m[k] - filt.q_m[k - 1]) / period
        np.testing.assert_allclose(filt.dq_m[k], v, rtol=1e-12, atol=1e-15)
    late = spacectl.simulate(case_c(sensors={"delay": k_d * period}), "tde_smc")
    np.testing.assert_array_equal(late.q_m[k_d:], late.q[:-k_d])
    np.testing.assert_array_equal(late.dq_m[:k_d], np.repeat(late.dq[:1], k_d, axis=0))


NOISY = {"q_noise": {"arm1": 1e-4, "base_x": 1e-3}, "dq_noise": 1e-3, "seed": 11}


def noise_of(controller: str) -> np.ndarray:
    run = spacectl.simulate(case_c(sensors=NOISY), controller)
    return np.hstack([run.q_m - run.q, run.dq_m - run.dq])


def test_the_same_seed_gives_the_same_noise_on_any_thread() -> None:
    alone = noise_of("tde_smc")
    assert alone[:, 0].std() == pytest.approx(1e-3, rel=0.2) and not alone[:, 1].any()
    with ThreadPoolExecutor(2) as pool:
        both = list(pool.map(noise_of, ["tde_smc", "ctc_smc"]))
    np.testing.assert_array_equal(both[0], alone)
    # the same period and seed: the same draws for another law (recovered from its own, other, state)
    np.testing.assert_allclose(both[1], alone, rtol=0, atol=1e-15)
    other = spacectl.simulate(case_c(sensors={**NOISY, "seed": 12}), "tde_smc")
    assert (other.q_m - other.q != alone[:, :9]).any()


@pytest.mark.slow
def test_the_same_seed_gives_the_same_noise_in_a_process_pool() -> None:
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        far = list(pool.map(noise_of, ["tde_smc", "tde_smc"]))
    near = noise_of("tde_smc")
    for noise in far:
        np.testing.assert_array_equal(noise, near)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(f"extends: {CASE_C}\nname: bad\n{text}")
    return path


@pytest.mark.parametrize(
    ("text", "located"),
    [
        ("sensors:\n  q_noise: -1.0e-3\n", "4:12: sensors.q_noise"),
        ("sensors:\n  q_noise: {arm1_j1: -1.0}\n", "4:22: sensors.q_noise.arm1_j1: must be at least 0"),
        ("sensors:\n  counts_per_rev: 0\n", "4:19: sensors.counts_per_rev"),
        ("sensors:\n  counts_per_rev: {base_x: 1024}\n", "4:28: sensors.counts_per_rev.base_x: does not apply"),
        ("sensors:\n  q_noise: {arm3: 1.0e-3}\n", "4:19: sensors.q_noise.arm3: unknown DOF or arm 'arm3'"),
        (
            "sensors:\n  delay: 0.0015\n",
            "4:10: sensors.delay: 0.0015 s is 1.5 periods of ctc_smc (0.001 s), 1.5 periods of tde_smc",
        ),
        ("actuators:\n  delay: 0.0001\n", "4:10: actuators.delay: 0.0001 s is 0.4 periods of ctc (0.00025 s)"),
        ("actuators:\n  f_max: 0.0\n", "4:10: actuators.f_max"),
        (
            "actuators:\n  f_max: {arm1_j2: 0.09}\n",
            "4:20: actuators.f_max.arm1_j2: 0.09 N m on arm1_j2 is below ",
        ),
        (
            "actuators:\n  f_max: 0.3\n",
            "4:10: actuators.f_max: 0.3 N on base_x is below ",
        ),
    ],
)
def test_bad_settings_are_one_located_line(cli: Cli, tmp_path: Path, text: str, located: str) -> None:
    path = write(tmp_path, text)
    problem = refused(cli("validate", path), path)
    assert problem.text.startswith(f"{path}:{located}"), problem


def test_list_shows_the_sections(cli: Cli) -> None:
    done = cli("list")
    assert done.exit_code == 0
    for line in ("  sensors: What the controllers read", "  actuators: What the plant receives"):
        assert line in done.output
    for field in ("counts_per_rev", "velocity_filter_hz", "f_max", "rate"):
        assert f"  {field} " in done.output


def test_a_spatial_base_attitude_noise_is_a_rotation_vector() -> None:
    """On a spatial base, q_noise on base_rx is the rotation vector of R_m R^T (inertial, as e is taken): the
    quaternion stays a unit one and the other axes get no noise."""
    path = REPO / "scenarios" / "spatial" / "three_arm_capture.yaml"
    over = {"simulation.duration": 0.05, "sensors": {"q_noise": {"base_rx": 1e-3}, "seed": 3}}
    scenario = load_scenario(path, overrides=over)
    run = spacectl.simulate(scenario, "tde_smc")
    kind = scenario.robot.model.kind
    n = np.array([configuration_error(kind, q_m, q) for q_m, q in zip(run.q_m, run.q, strict=True)])
    drawn = noise_tables(3, np.eye(scenario.robot.nv)[3] * 1e-3, np.zeros(scenario.robot.nv), len(run.t))[0]
    np.testing.assert_allclose(n[:, 3], drawn[:, 3], rtol=0, atol=1e-11)  # acos near 1: 1e-16 / angle
    assert np.abs(n[:, [0, 1, 2, 4, 5]]).max() < 1e-15
    np.testing.assert_allclose(np.linalg.norm(run.q_m[:, 3:7], axis=1), 1.0, rtol=0, atol=1e-15)


def test_the_store_keeps_what_the_law_read_and_asked_for(tmp_path: Path) -> None:
    """timeseries.parquet holds q_m, dq_m, F_cmd beside F (the applied input), with units, and load_run reads
    them back as they were."""
    scenario = case_c(sensors={"counts_per_rev": 4096}, actuators={"f_max": 1.0})
    made = spacectl.simulate(scenario, "ctc_smc")
    (outcome,) = spacectl.run_scenarios(scenario, tmp_path, controllers=["ctc_smc"])
    stored = spacectl.load_run(outcome.path)
    for series in ("q_m", "dq_m", "F_cmd", "F"):
        np.testing.assert_array_equal(getattr(stored, series), getattr(made, series))
    units = stored.to_frame().attrs["spacectl"]["units"]
    assert (units["F_cmd.base_x"], units["F_cmd.arm1_j1"], units["q_m.base_x"], units["dq_m.arm2_j3"]) == (
        "N", "N m", "m", "rad/s",
    )  # fmt: skip


def test_band_limited_noise_is_white_noise_through_a_first_order_low_pass() -> None:
    f_n, std, period = 20.0, 1e-3, 0.001
    run = spacectl.simulate(case_c(sensors={"q_noise": {"base_x": std}, "noise_bandwidth_hz": f_n}), "tde_smc")
    white = noise_tables(0, np.eye(9)[0] * std, np.zeros(9), len(run.t))[0][:, 0]
    b, x, expected = math.exp(-2 * math.pi * f_n * period), white[0], [white[0]]
    for w in white[1:]:
        x = b * x + math.sqrt(1 - b * b) * w
        expected.append(x)
    np.testing.assert_allclose(run.q_m[:, 0] - run.q[:, 0], expected, rtol=0, atol=1e-15)
    assert not (run.q_m[:, 1:] - run.q[:, 1:]).any()


def test_the_resolved_document_names_each_dof_of_an_actuator_setting() -> None:
    """An arm's key in actuators: is stored as its joints (a DOF's own entry kept), so that the stored document
    gives every DOF's bound without the robot; sensors: keep what was written."""
    scenario = case_c(
        actuators={"f_max": {"arm1": 2.0, "arm1_j2": 3.0, "base_x": 5.0}}, sensors={"q_noise": {"arm2": 1e-4}}
    )
    f_max = scenario.document["actuators"]["f_max"]
    assert f_max == {"base_x": 5.0, "arm1_j1": 2.0, "arm1_j2": 3.0, "arm1_j3": 2.0}
    np.testing.assert_array_equal(scenario.actuators.f_max, [5.0, math.inf, math.inf, 2.0, 3.0, 2.0, *[math.inf] * 3])
    assert scenario.document["sensors"]["q_noise"] == {"arm2": 1e-4}
