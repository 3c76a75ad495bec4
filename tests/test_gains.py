"""Gains relative to the inertia: ``{per_inertia: k}`` on a force-level gain (CTC's kp, kd, the TDE-SMC's h_bar)
is k H_ii(q0), H the controllers' model at the initial state, resolved where the scenario is resolved; the
numbers are what a run uses, ``show`` prints, the run store keeps and a sweep sample gets."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli

import spacectl
from spacectl.control import FieldError
from spacectl.control.ctc import TYPE as CTC
from spacectl.control.ctc import CTCConfig
from spacectl.files.yamlio import dump_yaml, load_yaml, parse_yaml
from spacectl.model.payload import RigidBody
from spacectl.model.spatial import rot_rpy, rot_to_quat
from spacectl.run.expand import load_sweep
from spacectl.scenario.load import ScenarioSource, load_scenario, resolved_document
from spacectl.scenario.units import path_unit
from spacectl.store.provenance import scenario_digest
from spacectl.store.runs import read_timeseries

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
ROBOTS = REPO / "scenarios" / "robots"
SPATIAL = REPO / "scenarios" / "spatial" / "three_arm_capture.yaml"

RELATIVE = """\
controllers:
  ctc: {{kp: {{per_inertia: {kp}}}, kd: {{per_inertia: 300.0}}}}
  tde_smc: {{h_bar: {{per_inertia: 0.05}}}}
"""


def relative(tmp_path: Path, extra: str = "", kp: object = 3000.0, name: str = "rel") -> Path:
    """Case C over 0.05 s with CTC's kp, kd and the TDE-SMC's h_bar given relative to the inertia."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"name: {name}\nextends: {PAPER / 'case_c.yaml'}\nsimulation: {{duration: 0.05}}\n"
        + RELATIVE.format(kp=json.dumps(kp))
        + extra
    )
    return path


def initial_q(robot: spacectl.Robot, scenario_file: Path) -> np.ndarray:
    """q0 from the file's initial state (extends applied), built here from the robot, not by the resolver."""
    initial = resolved_document(scenario_file)["initial"]
    base = initial["base"]
    if robot.kind == "planar":
        attitude = math.radians(base["yaw_deg"])
    else:
        attitude = rot_to_quat(rot_rpy(*np.radians(base["rpy_deg"])))
    joints = {arm: np.radians(angles) for arm, angles in initial["joints_deg"].items()}
    return robot.configuration(list(base["position"]), attitude, joints)


# -- the numbers ------------------------------------------------------------------------------------------


def test_the_shipped_spatial_gains_are_the_factors_times_the_diagonal_of_h_at_q0() -> None:
    scenario = load_scenario(SPATIAL)
    robot = spacectl.load_robot(ROBOTS / "spatial_three_arm.yaml")
    h = np.diag(robot.mass_matrix(initial_q(robot, SPATIAL)))
    expected = {("ctc", "kp"): 400.0 * h, ("ctc", "kd"): 40.0 * h, ("tde_smc", "h_bar"): 0.05 * h}
    for (name, key), gains in expected.items():
        controller = scenario.controllers[name]
        assert controller.config[key] == gains.tolist()
        np.testing.assert_array_equal(getattr(controller.params, key), gains)
        assert scenario.document["controllers"][name][key] == gains.tolist()  # what is stored and hashed
    assert scenario.controllers["ctc"].per_inertia == {"kp": 400.0, "kd": 40.0}
    assert scenario.controllers["ctc_smc"].per_inertia == {}  # its gains are numbers in the file


def test_a_factor_per_dof_scales_each_dof(tmp_path: Path) -> None:
    factors = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0, 9000.0]
    path = relative(tmp_path, kp=factors)
    robot = spacectl.load_robot(ROBOTS / "paper_dual_arm.yaml")
    h = np.diag(robot.mass_matrix(initial_q(robot, PAPER / "case_c.yaml")))
    assert load_scenario(path).controllers["ctc"].config["kp"] == (np.array(factors) * h).tolist()


def test_the_inertia_is_the_controllers_model_with_its_payload_never_the_plant(tmp_path: Path) -> None:
    """A payload the controllers know of (``model:``) is in their H; one only in the plant is not."""
    robot = spacectl.load_robot(ROBOTS / "paper_dual_arm.yaml")
    q0 = initial_q(robot, PAPER / "case_c.yaml")
    plant_only = "payload:\n  arm1: {plant: {mass: 6.0}}\n"
    known = "payload:\n  arm1: {plant: {mass: 6.0}, model: {mass: 3.0, com: [-0.3, 0.0, 0.0]}}\n"
    h = np.diag(robot.mass_matrix(q0))
    held = robot.with_payloads({"arm1": RigidBody(3.0, np.array([-0.3, 0.0, 0.0]), np.zeros((3, 3)))})
    h_known = np.diag(held.mass_matrix(q0))
    assert not np.array_equal(h, h_known)
    for extra, diagonal in ((plant_only, h), (known, h_known)):
        scenario = load_scenario(relative(tmp_path, extra))
        assert scenario.controllers["tde_smc"].config["h_bar"] == (0.05 * diagonal).tolist()


def test_a_run_with_the_form_is_bit_for_bit_the_run_with_its_numbers(tmp_path: Path) -> None:
    given = load_scenario(relative(tmp_path))
    written = tmp_path / "numbers.yaml"
    written.write_text(dump_yaml(given.document))
    assert "per_inertia" not in written.read_text()
    numbers = load_scenario(written)
    assert numbers.document == given.document
    for name in ("ctc", "tde_smc"):
        a, b = spacectl.simulate(given, name), spacectl.simulate(numbers, name)
        for series in ("q", "dq", "F", "e"):
            np.testing.assert_array_equal(getattr(a, series), getattr(b, series), err_msg=f"{name} {series}")


def test_resolved_document_holds_the_numbers_and_leaves_the_cached_merge_as_written(tmp_path: Path) -> None:
    """The document (and so the hash) has the numbers; loading twice from one source resolves twice."""
    path = relative(tmp_path)
    document = resolved_document(path)
    assert isinstance(document["controllers"]["ctc"]["kp"], list)
    assert scenario_digest(document) == scenario_digest(load_scenario(path).document)
    source = ScenarioSource(path)
    first = source.load().controllers["ctc"].config["kp"]
    doubled = source.load({"controllers.ctc.kp.per_inertia": 6000.0}).controllers["ctc"].config["kp"]
    np.testing.assert_allclose(doubled, 2.0 * np.array(first), rtol=1e-15)
    assert source.load().controllers["ctc"].config["kp"] == first


# -- show, list, schema ------------------------------------------------------------------------------------


def test_show_prints_the_numbers_with_a_note_naming_the_factor(cli: Cli, tmp_path: Path) -> None:
    result = cli("show", SPATIAL)
    assert result.exit_code == 0, result.output
    text = result.stdout
    shown = parse_yaml(text).data["controllers"]
    scenario = load_scenario(SPATIAL)
    for name, key in (("ctc", "kp"), ("ctc", "kd"), ("tde_smc", "h_bar")):
        assert shown[name][key] == scenario.controllers[name].config[key]
    lines = text.splitlines()
    for note, key in (("{per_inertia: 400.0}: k x H_ii(q0), k in 1/s^2", "kp"), ("k dimensionless", "h_bar")):
        at = next(i for i, line in enumerate(lines) if note in line)
        assert lines[at].lstrip().startswith(f"# {key} = ")
        assert lines[at + 1].lstrip().startswith(f"{key}: [")  # the note sits above the numbers it explains
        assert lines[at].index("#") == lines[at + 1].index(key)
    assert not [line for line in lines if "per_inertia" in line and not line.lstrip().startswith("#")]
    out = tmp_path / "shown.yaml"
    assert cli("show", SPATIAL, "-o", out).exit_code == 0
    assert load_scenario(out).document == scenario.document


def test_list_schema_and_path_unit_state_the_factors_unit(cli: Cli) -> None:
    listed = cli("list").stdout
    rows = {line.split()[0]: line for line in listed.splitlines() if line.strip()}
    assert "(per_inertia: 1/s^2)" in rows["kp"] and "(per_inertia: 1/s)" in rows["kd"]
    assert "(per_inertia: 1)" in rows["h_bar"] and "per_inertia" not in rows["lambda"]
    schema = json.loads(cli("schema", "scenario").stdout)["$defs"]
    assert schema["controller_ctc"]["properties"]["kp"]["per_inertia_unit"] == "1/s^2"
    assert "per_inertia_unit" not in schema["controller_tde_smc"]["properties"]["lambda"]
    for document in (load_yaml(SPATIAL).data, load_scenario(SPATIAL).document):  # the form, then its numbers
        assert path_unit("controllers.ctc.kp.per_inertia", document) == "1/s^2"
        assert path_unit("controllers.ctc.kd.per_inertia", document) == "1/s"
        assert path_unit("controllers.ctc.kp", document) is None  # N/m or N m/rad: the path does not say which
        assert path_unit("controllers.ctc_smc.lambda.per_inertia", document) is None


# -- what cannot be resolved ------------------------------------------------------------------------------


def test_a_massless_dof_and_a_missing_initial_state_are_refused_by_name(paper_robot) -> None:
    config = CTCConfig(period=1e-3, kp={"per_inertia": 3000.0}, kd=1.0)
    q0 = initial_q(paper_robot, PAPER / "case_c.yaml")
    on_axis = {"mass": 1.0, "com": np.zeros(3), "inertia": np.zeros((3, 3))}  # a point mass on its joint's axis
    massless = paper_robot.with_links({("arm1", 3): on_axis})
    with pytest.raises(FieldError) as raised:
        CTC.build("ctc", config, massless, q0)
    assert raised.value.field == "kp" and "not positive for arm1_j3 (0)" in raised.value.message
    with pytest.raises(FieldError) as raised:
        CTC.build("ctc", config, paper_robot)  # no initial state: nothing to scale
    assert raised.value.field == "kp" and "initial state" in raised.value.message
    built = CTC.build("ctc", config, paper_robot, q0)
    np.testing.assert_array_equal(built.params.kp, 3000.0 * np.diag(paper_robot.mass_matrix(q0)))


BAD = {
    "lambda": ("tde_smc", "{lambda: {per_inertia: 5.0}}", "controllers.tde_smc.lambda: takes numbers only"),
    "negative": ("ctc", "{kp: {per_inertia: -400.0}}", "controllers.ctc.kp.per_inertia: must be greater than 0"),
    "nan": ("ctc", "{kd: {per_inertia: .nan}}", "controllers.ctc.kd.per_inertia: must be finite"),
    "length": ("ctc", "{kp: {per_inertia: [1.0, 2.0]}}", "controllers.ctc.kp: per_inertia needs 1 or 9 factors"),
    "overflow": ("ctc", "{kp: {per_inertia: 1.0e308}}", "controllers.ctc.kp: per_inertia 1e+308 x H_ii(q0) is not"),
    "typo": ("tde_smc", "{h_bar: {per_intertia: 0.05}}", "controllers.tde_smc.h_bar.per_intertia: unknown field"),
}


def test_bad_forms_are_located_one_line_each_exit_2_in_a_real_process(cli: Cli, tmp_path: Path) -> None:
    paths = {}
    for case, (name, setting, _) in BAD.items():
        paths[case] = tmp_path / f"{case}.yaml"
        paths[case].write_text(f"name: {case}\nextends: {PAPER / 'case_c.yaml'}\ncontrollers:\n  {name}: {setting}\n")
    result = cli.process("validate", *paths.values())
    assert result.exit_code == 2 and "Traceback" not in result.output and result.stdout == ""
    lines = result.stderr.splitlines()
    for case, (_, _, message) in BAD.items():
        said = [line for line in lines if line.startswith(f"{paths[case]}:")]
        assert len(said) == 1 + (case == "typo"), said  # the typo: the missing factor too
        assert any(line.startswith(f"{paths[case]}:4:") and message in line for line in said), (case, said)
    assert len(lines) == len(BAD) + 1


def test_an_invalid_robot_leaves_the_form_checked_for_its_own_values_only(cli: Cli, tmp_path: Path) -> None:
    """The robot is unknown: its problems and the factor's, no line saying the gain cannot be resolved."""
    robot = tmp_path / "robot.yaml"
    robot.write_text((ROBOTS / "paper_dual_arm.yaml").read_text().replace("mass: 400.0", "mass: -400.0"))
    path = tmp_path / "s.yaml"
    path.write_text(
        f"name: s\nextends: {PAPER / 'case_c.yaml'}\nrobot: {robot}\n"
        "controllers:\n  ctc: {kp: {per_inertia: 3000.0}, kd: {per_inertia: -1.0}}\n"
    )
    result = cli.process("validate", path)
    assert result.exit_code == 2 and "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert lines == [
        f"{path}:5:54: controllers.ctc.kd.per_inertia: must be greater than 0 (got -1.0)",
        f"{robot}:10:9: base.mass: must be greater than 0 (got -400.0)",
    ]


# -- the run store and sweeps ---------------------------------------------------------------------------


@pytest.mark.slow
def test_a_stored_run_holds_the_numbers_and_reruns_bit_for_bit_from_its_folder(cli: Cli, tmp_path: Path) -> None:
    path = relative(tmp_path)
    first = cli.process("run", path, "-c", "tde_smc", "-o", tmp_path / "a", "-q")
    assert first.exit_code == 0, first.output
    run = tmp_path / "a" / "rel" / "tde_smc"
    stored = load_yaml(run / "scenario.yaml").data
    assert "per_inertia" not in (run / "scenario.yaml").read_text()
    assert stored == resolved_document(path) == load_scenario(path).document
    provenance = json.loads((run / "provenance.json").read_text())
    assert provenance["scenario_sha256"] == scenario_digest(stored)
    again = cli.process("run", run / "scenario.yaml", "-c", "tde_smc", "-o", tmp_path / "b", "-q")
    assert again.exit_code == 0, again.output
    a, b = read_timeseries(run), read_timeseries(tmp_path / "b" / "rel" / "tde_smc")
    assert a.equals(b)


def sweep_over_the_factor(tmp_path: Path) -> Path:
    path = tmp_path / "factor.yaml"
    relative(tmp_path, name="base")
    path.write_text(
        "name: factor\nscenario: base.yaml\ncontrollers: [ctc]\n"
        "grid:\n  controllers.ctc.kp.per_inertia: [1000.0, 4000.0]\n"
    )
    return path


def test_a_sweep_axis_over_the_factor_resolves_each_sample(tmp_path: Path) -> None:
    sweep, source = load_sweep(sweep_over_the_factor(tmp_path))
    robot = spacectl.load_robot(ROBOTS / "paper_dual_arm.yaml")
    h = np.diag(robot.mass_matrix(initial_q(robot, PAPER / "case_c.yaml")))
    for sample, k in zip(sweep.samples, (1000.0, 4000.0), strict=True):
        scenario = source.load(sweep.overrides(sample))
        assert scenario.controllers["ctc"].config["kp"] == (k * h).tolist()
        assert scenario.document["controllers"]["ctc"]["kp"] == (k * h).tolist()


@pytest.mark.slow
def test_a_swept_factor_is_stored_as_each_samples_numbers(cli: Cli, tmp_path: Path) -> None:
    path = sweep_over_the_factor(tmp_path)
    # the samples' folders kept (a metrics sweep stores rows alone): each holds its resolved scenario
    result = cli.process("sweep", path, "--out", tmp_path / "out", "--workers", "1", "--keep", "s0000,s0001")
    assert result.exit_code == 0, result.output
    stored = [load_yaml(tmp_path / "out" / "factor" / s / "ctc" / "scenario.yaml").data for s in ("s0000", "s0001")]
    kp = [np.array(doc["controllers"]["ctc"]["kp"]) for doc in stored]
    np.testing.assert_allclose(kp[1], 4.0 * kp[0], rtol=1e-15)
    report = tmp_path / "report.md"
    assert cli("report", tmp_path / "out" / "factor", "-o", report).exit_code == 0
    axis = (tmp_path / "report_figures" / "rms_vs_0.svg").read_text()
    assert ">controllers.ctc.kp.per_inertia [1/s^2]<" in axis  # the factor's unit, from the stored numbers
