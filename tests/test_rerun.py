"""A run folder is self-contained: its scenario.yaml, run anywhere, redoes the run to the same numbers."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from typer.testing import CliRunner

from spacectl import cli
from spacectl.scenario_loader import dump_yaml, resolved_document

REPO = Path(__file__).resolve().parents[1]
ROBOT = REPO / "scenarios" / "robots" / "paper_dual_arm.yaml"


def _short_case_b(tmp_path: Path) -> Path:
    """Case B (disturbed) cut to 50 ms: every code path of a run, in a fraction of a second."""
    doc = resolved_document(REPO / "scenarios" / "paper" / "case_b.yaml")
    doc["simulation"]["duration"] = 0.05
    doc["controllers"] = {"tde_smc": doc["controllers"]["tde_smc"]}
    path = tmp_path / "short_b.yaml"
    path.write_text(dump_yaml(doc), encoding="utf-8")
    return path


def _run(*args: str | Path) -> None:
    result = CliRunner().invoke(cli.app, ["run", "--quiet", *map(str, args)])
    assert result.exit_code == 0, result.output


def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def test_a_run_folder_copied_elsewhere_reruns_to_the_same_metrics(tmp_path: Path) -> None:
    _run(_short_case_b(tmp_path), "--out", tmp_path / "first")
    first = tmp_path / "first" / "case_b" / "tde_smc"
    moved = tmp_path / "another" / "folder" / "run"
    shutil.copytree(first, moved)
    shutil.rmtree(tmp_path / "first")
    _run(moved / "scenario.yaml", "--out", tmp_path / "again")
    again = tmp_path / "again" / "case_b" / "tde_smc"
    assert _json(again / "metrics.json") == _json(moved / "metrics.json")
    before, after = _json(moved / "provenance.json"), _json(again / "provenance.json")
    assert after["scenario_sha256"] == before["scenario_sha256"]
    assert after["robot_sha256"] == before["robot_sha256"]
    assert after["robot_file"] is None  # the second run read its robot inline


def test_provenance_names_the_robot_file_it_was_read_from(tmp_path: Path) -> None:
    scenario = _short_case_b(tmp_path)
    text = scenario.read_text(encoding="utf-8")
    shutil.copy(ROBOT, tmp_path / "robot.yaml")
    start = text.index("robot:")
    end = text.index("\ninitial:")
    (tmp_path / "by_path.yaml").write_text(text[:start] + "robot: robot.yaml" + text[end:], encoding="utf-8")
    _run(tmp_path / "by_path.yaml", "--out", tmp_path / "store")
    _run(scenario, "--out", tmp_path / "inline")
    by_path = _json(tmp_path / "store" / "case_b" / "tde_smc" / "provenance.json")
    inline = _json(tmp_path / "inline" / "case_b" / "tde_smc" / "provenance.json")
    assert by_path["robot_file"] == str(tmp_path / "robot.yaml")
    assert by_path["scenario_sha256"] == inline["scenario_sha256"]  # same content, however the robot is given
    assert by_path["robot_sha256"] == inline["robot_sha256"]
