"""Overrides of scenario fields by path: the Python API (load_scenario overrides=) and `spacectl run --set`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli

import spacectl
from spacectl.files.errors import SpacectlFileError
from spacectl.scenario.load import dump_yaml
from spacectl.scenario.overrides import parse_assignment

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper"
CASE_A, CASE_C = PAPER / "case_a.yaml", PAPER / "case_c.yaml"


def problems(path: Path, overrides) -> list[str]:
    with pytest.raises(SpacectlFileError) as info:
        spacectl.load_scenario(path, overrides=overrides)
    return [str(p) for p in info.value.problems]


def test_an_override_equals_the_same_change_written_in_a_file(tmp_path: Path) -> None:
    edited = tmp_path / "edited.yaml"
    edited.write_text(
        f"name: case_c\nextends: {CASE_C}\ncontrollers:\n  tde_smc: {{period: 0.002}}\n"
        "plant:\n  links:\n    arm1.3: {mass: 14.5}\n    arm2.2: {mass: 9.0}\n"
    )
    by_file = spacectl.load_scenario(edited)
    overrides = {"controllers.tde_smc.period": 0.002, "plant.links.arm1.3.mass": 14.5, "plant.links.arm2.2.mass": 9.0}
    by_override = spacectl.load_scenario(CASE_C, overrides=overrides)
    assert by_override.document == by_file.document
    assert by_override.controllers["tde_smc"].period == 0.002
    assert by_override.document["plant"]["links"]["arm1.3"] == {"mass": 14.5}  # Case C's payload is apart
    H = by_override.plant.mass_matrix(by_override.q0)  # the plant itself changed, as the file changes it
    assert np.array_equal(H, by_file.plant.mass_matrix(by_file.q0))
    case_c = spacectl.load_scenario(CASE_C)
    assert not np.allclose(H, case_c.plant.mass_matrix(case_c.q0))


def test_dotted_keys_are_created_where_the_file_has_none() -> None:
    scenario = spacectl.load_scenario(
        CASE_A, overrides={"plant.links.arm1.3.mass": 13.0, "initial.joints_deg.arm1.0": 31}
    )
    assert scenario.document["plant"] == {"links": {"arm1.3": {"mass": 13.0}}}
    assert scenario.document["initial"]["joints_deg"]["arm1"] == [31, -120.0, 45.0]


def test_null_removes_a_field_as_in_an_extending_file() -> None:
    scenario = spacectl.load_scenario(CASE_C, overrides={"controllers.ctc": None, "controllers.ctc_smc": None})
    assert list(scenario.controllers) == ["tde_smc"]


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (
            {"controllers.tde_smc.period": "abc"},
            "override 'controllers.tde_smc.period': controllers.tde_smc.period: must be a number, not text (got 'abc')",
        ),
        ({"controllers.tde_smc.perod": 1e-3}, "override 'controllers.tde_smc.perod': controllers.tde_smc.perod: "),
        ({"plant.lnks.arm1.3.mass": 1.0}, "unknown field 'lnks' in plant (fields: links)"),
        ({"plant.links.arm1.3.mas": 1.0}, "unknown field 'mas' in plant.links.arm1.3 (fields: com, inertia, mass)"),
        ({"simulation.duration.x": 1}, "simulation.duration is a value (the number 10.0), it has no field 'x'"),
        ({"disturbances.7.constant": 1}, "disturbances is a list of 2 items: '7' is not an index of it"),
        ({"plant.links.arm3.3.mass": 12.0}, "plant.links.arm3.3: robot 'paper_dual_arm' has no link arm3.3"),
        ({"extends": "x.yaml"}, "extends cannot be overridden"),
    ],
)
def test_problems_name_the_override(overrides: dict, expected: str) -> None:
    found = problems(CASE_C, overrides)
    assert len(found) == 1
    assert found[0].startswith(f"override {next(iter(overrides))!r}: ")
    assert expected in found[0]


def test_set_values_are_yaml() -> None:
    assert parse_assignment("a.b=0.002").value == 0.002
    assert parse_assignment("a.b=[1, 2.5]").value == [1, 2.5]
    assert parse_assignment("a.b={mass: 13}").value == {"mass": 13}
    assert parse_assignment("a.b=abc").value == "abc"
    assert parse_assignment("a.b=null").value is None
    for bad in ("novalue", "=3", "a.b=[1"):
        with pytest.raises(SpacectlFileError, match=r"^--set "):
            parse_assignment(bad)


def short(tmp_path: Path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(f"name: short\nextends: {CASE_C}\nsimulation: {{duration: 0.2}}\ntrajectory: {{duration: 0.2}}\n")
    return path


@pytest.mark.slow
def test_run_set_stores_the_overridden_scenario(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "runs"
    args = ["run", str(short(tmp_path)), "-c", "tde_smc", "--out", str(out), "--quiet"]
    result = cli(*args, "--set", "controllers.tde_smc.period=0.002")
    assert result.exit_code == 0, result.output
    stored = spacectl.load_scenario(out / "short" / "tde_smc" / "scenario.yaml")
    assert stored.controllers["tde_smc"].period == 0.002
    assert stored.document["controllers"]["tde_smc"]["period"] == 0.002


def test_run_set_with_a_bad_value_exits_2_and_writes_nothing(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "runs"
    bad = ["--set", "controllers.tde_smc.period=abc", "--set", "plant.links.arm1.3.mass=12"]
    result = cli("run", short(tmp_path), "--out", out, *bad)
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "--set controllers.tde_smc.period=abc: controllers.tde_smc.period: must be a number, not text (got 'abc')"
    ]
    assert not out.exists()


def test_the_overridden_document_round_trips() -> None:
    scenario = spacectl.load_scenario(CASE_C, overrides={"controllers.tde_smc.gain": [0.4] * 9})
    assert "gain: [0.4, 0.4" in dump_yaml(scenario.document)


def test_show_set_prints_the_overridden_document(cli: Cli, tmp_path: Path) -> None:
    result = cli("show", CASE_C, "--set", "plant.links.arm1.2.mass=8")
    assert result.exit_code == 0, result.output
    shown = tmp_path / "shown.yaml"
    shown.write_text(result.stdout)
    assert spacectl.load_scenario(shown).document["plant"]["links"]["arm1.2"] == {"mass": 8}


def test_a_later_override_never_changes_the_callers_value() -> None:
    extra = {**spacectl.load_scenario(CASE_C).document["controllers"]["tde_smc"], "period": 0.001}
    scenario = spacectl.load_scenario(CASE_C, overrides={"controllers.extra": extra, "controllers.extra.period": 0.002})
    assert scenario.controllers["extra"].period == 0.002
    assert extra["period"] == 0.001


@pytest.mark.parametrize("path", ["controllers.tde\nsmc.period", "controllers.tde\x1b[2Jsmc.period", "a\rb\x07"])
def test_an_override_with_control_characters_is_named_on_one_line(cli: Cli, path: str) -> None:
    result = cli("show", CASE_C, "--set", f"{path}=1")
    assert result.exit_code == 2
    assert len(result.stderr.splitlines()) == 1, result.stderr
    assert not any(c in result.stderr.rstrip("\n") for c in "\n\r\x1b\x07"), repr(result.stderr)
    assert path.encode("unicode_escape").decode() in result.stderr
