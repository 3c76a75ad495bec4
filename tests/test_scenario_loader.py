"""spacectl.scenario.load: extends chains, merging, the paper scenarios, the resolved document."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

import spacectl
from spacectl.files.errors import SpacectlFileError
from spacectl.files.yamlio import load_yaml, parse_yaml
from spacectl.formats.robot_yaml import robot_description
from spacectl.scenario.load import dump_yaml, load_scenario, resolved_document
from spacectl.scenario.resolve import Scenario
from spacectl.store.provenance import scenario_digest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
ROBOT = REPO / "scenarios" / "robots" / "paper_dual_arm.yaml"


@pytest.fixture(scope="module")
def paper() -> dict[str, Scenario]:
    return {p.stem: load_scenario(p) for p in sorted(PAPER.glob("*.yaml"))}


def test_every_paper_scenario_loads(paper: dict[str, Scenario]) -> None:
    assert set(paper) >= {"case_a", "case_a_ctc_1ms", "case_b", "case_c", "case_d"}
    for name, scenario in paper.items():
        assert scenario.name == name
        assert scenario.source == PAPER / f"{name}.yaml"
        assert scenario.documents[0] == scenario.source


def test_case_b_has_the_disturbances_and_case_a_controllers(paper: dict[str, Scenario]) -> None:
    a, b = paper["case_a"], paper["case_b"]
    assert [d.dofs for d in b.spec.disturbances] == [
        ["base_x", "base_y", "base_yaw"],
        ["arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3"],
    ]
    assert b.disturbance[0].shape[0] == 3 * 2 + 6 * 2  # one row per sine per DOF
    assert b.spec.controllers == a.spec.controllers
    assert b.documents == (PAPER / "case_b.yaml", PAPER / "case_a.yaml")


def test_case_c_plant_differs_from_its_nominal_robot(paper: dict[str, Scenario]) -> None:
    c = paper["case_c"]
    nominal, plant = c.robot.model.mass, c.plant.model.mass
    assert nominal[[3, 6]].tolist() == [10.0, 10.0]
    assert plant[[3, 6]].tolist() == [13.0, 13.0]
    np.testing.assert_array_equal(np.delete(plant, [3, 6]), np.delete(nominal, [3, 6]))
    assert c.robot.description.arm("arm1").links[2].inertial.mass == 10.0
    mine, theirs = c.controllers["ctc"].params, paper["case_a"].controllers["ctc"].params
    assert all(np.array_equal(a, b) for a, b in zip(mine, theirs, strict=True))


def test_case_d_has_exactly_the_four_tde_controllers(paper: dict[str, Scenario]) -> None:
    d = paper["case_d"]
    assert list(d.controllers) == ["tde_smc_0p5ms", "tde_smc_1ms", "tde_smc_2ms", "tde_smc_4ms"]
    assert [c.period for c in d.controllers.values()] == [0.0005, 0.001, 0.002, 0.004]
    assert {c.type for c in d.controllers.values()} == {"tde_smc"}
    assert len(d.documents) == 4


def test_ctc_1ms_keeps_the_parent_gains(paper: dict[str, Scenario]) -> None:
    s = paper["case_a_ctc_1ms"]
    assert list(s.controllers) == ["ctc"]
    assert s.controllers["ctc"].period == 0.001
    assert s.spec.controllers["ctc"]["kp"] == paper["case_a"].spec.controllers["ctc"]["kp"]


@pytest.mark.parametrize("name", ["case_a", "case_d"])
def test_resolved_document_is_self_contained(name: str, tmp_path: Path) -> None:
    doc = resolved_document(PAPER / f"{name}.yaml")
    assert "extends" not in doc
    assert doc["robot"] == load_yaml(ROBOT).data  # the robot inline, not a path
    out = tmp_path / f"{name}.yaml"
    out.write_text(dump_yaml(doc), encoding="utf-8")
    assert parse_yaml(out.read_text()).data == doc
    again, original = load_scenario(out), load_scenario(PAPER / f"{name}.yaml")
    assert again.spec.model_dump(exclude={"robot", "extends"}) == original.spec.model_dump(exclude={"robot", "extends"})
    assert robot_description(again.spec.robot) == again.robot.description == original.robot.description
    assert again.documents == (out,)
    assert again.robot_file is None and original.robot_file == ROBOT
    assert resolved_document(out) == doc  # resolving a resolved document changes nothing


def test_resolved_document_and_its_hash_do_not_depend_on_where_the_files_are(tmp_path: Path) -> None:
    shutil.copytree(REPO / "scenarios", tmp_path / "elsewhere")
    moved = resolved_document(tmp_path / "elsewhere" / "paper" / "case_b.yaml")
    here = resolved_document(PAPER / "case_b.yaml")
    assert moved == here
    assert scenario_digest(moved) == scenario_digest(here)


def test_an_inline_robot_is_validated_in_the_scenario_file(tmp_path: Path) -> None:
    robot = textwrap.indent((REPO / "scenarios" / "robots" / "paper_dual_arm.yaml").read_text(), "  ")
    text = (PAPER / "case_a.yaml").read_text().replace("robot: ../robots/paper_dual_arm.yaml", "robot:\n" + robot)
    good = _write(tmp_path / "inline.yaml", text)
    assert load_scenario(good).robot.description == load_scenario(PAPER / "case_a.yaml").robot.description
    bad = _write(tmp_path / "bad.yaml", text.replace("mass: 400.0", "mass: -400.0", 1))
    line = next(i for i, ln in enumerate(bad.read_text().splitlines(), 1) if "mass: -400.0" in ln)
    with pytest.raises(SpacectlFileError) as caught:
        load_scenario(bad)
    assert [str(p) for p in caught.value.problems] == [
        f"{bad}:{line}:11: robot.base.mass: must be greater than 0 (got -400.0)"
    ]
    tilted = _write(tmp_path / "tilted.yaml", text.replace("rpy_deg: [0.0, 0.0, 45.0]", "rpy_deg: [30.0, 0.0, 45.0]"))
    line = next(i for i, ln in enumerate(tilted.read_text().splitlines(), 1) if "[30.0, 0.0, 45.0]" in ln)
    with pytest.raises(SpacectlFileError) as caught:
        load_scenario(tilted)
    assert [str(p) for p in caught.value.problems] == [
        f"{tilted}:{line}:24: robot.arms.arm1.mount.rpy_deg: a planar robot's arm mount may only rotate about z"
    ]


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_merge_rules_and_robot_relative_to_its_defining_file(tmp_path: Path) -> None:
    base = (PAPER / "case_a.yaml").read_text().replace("../robots/paper_dual_arm.yaml", str(ROBOT))
    _write(tmp_path / "base.yaml", base)
    child = _write(
        tmp_path / "deeper" / "child.yaml",
        """\
        name: child
        extends: ../base.yaml
        description: null
        initial: {joints_deg: {arm2: [0.0, 110.0, -75.0]}}
        trajectory: {goals: {arm2: {tip: [3.0, 0.8]}}}
        controllers: {ctc: {kp: 2.0e6}, ctc_smc: null, tde_smc: null}
        """,
    )
    doc = resolved_document(child)
    assert "description" not in doc  # null removes
    assert doc["initial"]["joints_deg"] == {"arm1": [30.0, -120.0, 45.0], "arm2": [0.0, 110.0, -75.0]}
    assert doc["initial"]["base"] == {"position": [0.8, 1.5], "yaw_deg": -15.0}
    assert doc["trajectory"]["goals"]["arm2"] == {"tip": [3.0, 0.8], "attitude_deg": 30.0}
    assert doc["controllers"]["ctc"]["kp"] == 2.0e6  # a scalar replaces a list
    assert list(doc["controllers"]) == ["ctc"]


def test_simulate_refuses_a_controller_the_scenario_lacks(paper: dict[str, Scenario]) -> None:
    """The scenario does not run itself: spacectl.simulate (the run layer's) runs it, and names what it has."""
    with pytest.raises(KeyError, match=r"scenario 'case_a' has no controller 'pd' \(it has: ctc, ctc_smc, tde_smc\)"):
        spacectl.simulate(paper["case_a"], "pd")
    assert not hasattr(paper["case_a"], "simulate")
    assert spacectl.load_scenario is load_scenario
