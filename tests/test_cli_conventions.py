"""The command line by the conventions of typer/rich CLIs: --version, every command's help (its usage, an
example, -h as --help, flags shown as flags), -q, one -o/--out, show --defaults, and a list of every scenario
section."""

from __future__ import annotations

import os
import signal
import subprocess
from importlib import metadata
from pathlib import Path

import pytest
from support.cli import COMMANDS, SPACECTL, Cli

from spacectl.files.yamlio import parse_yaml
from spacectl.scenario.load import load_scenario
from spacectl.schema.scenario import ScenarioFile

REPO = Path(__file__).resolve().parents[1]
CASE_D = REPO / "scenarios" / "paper" / "case_d.yaml"
WRITERS = ("show", "urdf", "mjcf", "baseline", "report", "run", "sweep")  # every command that writes a file or store
WIDTH = {"COLUMNS": "100"}  # the help as a 100-column terminal shows it


def test_version_comes_from_the_package_metadata(cli: Cli) -> None:
    result = cli("--version")
    assert (result.exit_code, result.stdout) == (0, f"spacectl {metadata.version('spacectl')}\n")


@pytest.mark.parametrize("command", ["", *COMMANDS])
def test_help(cli: Cli, command: str) -> None:
    """Every command's help (and spacectl's own), as -h or --help: its usage, an example of the command as
    typed, and flags shown as flags (no typer placeholders such as <bool>)."""
    args = [command] if command else []
    result = cli(*args, "--help", env=WIDTH)
    assert result.exit_code == 0, result.output
    assert cli(*args, "-h", env=WIDTH).stdout == result.stdout
    assert "Usage: spacectl" in result.stdout
    assert "<bool>" not in result.stdout and "<list" not in result.stdout, result.stdout
    if command:
        assert "Example" in result.stdout and f"spacectl {command} " in result.stdout, result.stdout


@pytest.mark.parametrize("command", WRITERS)
def test_one_meaning_for_dash_o(cli: Cli, command: str) -> None:
    text = cli(command, "-h", env=WIDTH).stdout
    line = next(line for line in text.splitlines() if line.lstrip("│ *").startswith("--out "))
    assert " -o " in line, line
    assert "--output" not in text


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_dash_q(cli: Cli, command: str) -> None:
    assert any("--quiet" in line and " -q " in line for line in cli(command, "-h", env=WIDTH).stdout.splitlines())


def test_show_defaults_writes_every_field_and_still_validates(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "full.yaml"
    assert cli("show", CASE_D, "--defaults", "-o", out, env=WIDTH).exit_code == 0
    full = parse_yaml(out.read_text()).data
    assert full["simulation"]["max_error"] == 1.0 and full["simulation"]["limits"]["steps"] == 10_000_000
    assert full["controllers"]["tde_smc_2ms"]["boundary_layer"] == 0.05  # a controller's own default
    assert set(full) >= set(ScenarioFile.model_fields) - {"extends"}
    again = load_scenario(out)  # the written-out document runs, and is the same scenario
    original = load_scenario(CASE_D)
    assert again.controllers.keys() == original.controllers.keys()
    assert (again.q0 == original.q0).all() and (again.reference.q_goal == original.reference.q_goal).all()


def test_list_covers_every_section(cli: Cli) -> None:
    text = cli("list", env=WIDTH).stdout
    for section in ("plant.links.<arm>.<link>", "payload.<arm>", "initial.base", "trajectory.goals.<arm>",
                    "simulation.limits", "sines:", "noise:"):  # fmt: skip
        assert section in text, section
    for field in ScenarioFile.model_fields:
        assert f"\n    {field} " in text or field in ("robot", "controllers", "disturbances"), field


@pytest.mark.slow
def test_a_reader_that_leaves_stops_the_command_quietly(cli: Cli) -> None:
    """``spacectl examples | head -1`` once head has gone: the pipe is closed under the command, which stops
    without an error line, 128 + SIGPIPE as the shell's own tools do."""
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first write: every write meets a closed pipe
    try:
        done = subprocess.run([str(SPACECTL), "examples"], stdout=write, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write)
    assert done.returncode == 128 + signal.SIGPIPE
    assert done.stderr == ""
