"""The command line by the conventions of typer/rich CLIs: --version, -h, -q, one -o/--out, flags shown as
flags, show --defaults, and a list of every scenario section."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest
from typer.testing import CliRunner

from spacectl import cli
from spacectl.files.yamlio import parse_yaml
from spacectl.scenario.load import load_scenario
from spacectl.schema.scenario import ScenarioFile

REPO = Path(__file__).resolve().parents[1]
CASE_D = REPO / "scenarios" / "paper" / "case_d.yaml"
COMMANDS = sorted(c.name or c.callback.__name__ for c in cli.app.registered_commands)
WRITERS = ("show", "urdf", "mjcf", "baseline", "report", "run", "sweep")  # every command that writes a file or store


def invoke(*args: str):
    return CliRunner().invoke(cli.app, list(args), env={"COLUMNS": "100"})


def test_version_comes_from_the_package_metadata() -> None:
    result = invoke("--version")
    assert (result.exit_code, result.stdout) == (0, f"spacectl {metadata.version('spacectl')}\n")


@pytest.mark.parametrize("command", ["", *COMMANDS])
def test_dash_h_and_flags_shown_as_flags(command: str) -> None:
    result = invoke(*([command] if command else []), "-h")
    assert result.exit_code == 0, result.output
    assert "Usage: spacectl" in result.stdout
    assert "<bool>" not in result.stdout and "<list" not in result.stdout, result.stdout


@pytest.mark.parametrize("command", WRITERS)
def test_one_meaning_for_dash_o(command: str) -> None:
    text = invoke(command, "-h").stdout
    line = next(line for line in text.splitlines() if line.lstrip("│ *").startswith("--out "))
    assert " -o " in line, line
    assert "--output" not in text


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_dash_q(command: str) -> None:
    assert any("--quiet" in line and " -q " in line for line in invoke(command, "-h").stdout.splitlines())


def test_show_defaults_writes_every_field_and_still_validates(tmp_path: Path) -> None:
    out = tmp_path / "full.yaml"
    assert invoke("show", str(CASE_D), "--defaults", "-o", str(out)).exit_code == 0
    full = parse_yaml(out.read_text()).data
    assert full["simulation"]["max_error"] == 1.0 and full["simulation"]["limits"]["steps"] == 10_000_000
    assert full["controllers"]["tde_smc_2ms"]["boundary_layer"] == 0.05  # a controller's own default
    assert set(full) >= set(ScenarioFile.model_fields) - {"extends"}
    again = load_scenario(out)  # the written-out document runs, and is the same scenario
    original = load_scenario(CASE_D)
    assert again.controllers.keys() == original.controllers.keys()
    assert (again.q0 == original.q0).all() and (again.reference.q_goal == original.reference.q_goal).all()


def test_list_covers_every_section() -> None:
    text = invoke("list").stdout
    for section in ("plant.links.<arm>.<link>", "payload.<arm>", "initial.base", "trajectory.goals.<arm>",
                    "simulation.limits", "sines:", "noise:"):  # fmt: skip
        assert section in text, section
    for field in ScenarioFile.model_fields:
        assert f"\n    {field} " in text or field in ("robot", "controllers", "disturbances"), field
