"""The command line by the conventions of typer/rich CLIs: --version, every command's help (its usage, an
example, -h as --help, flags shown as flags), -q, one -o/--out, show --defaults, and a list of every scenario
section."""

from __future__ import annotations

import os
import re
import signal
import subprocess
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path
from typing import get_args

import pytest
from pydantic import BaseModel
from support.cli import COMMANDS, SPACECTL, Cli

from spacectl.cli.files import SchemaKind
from spacectl.control import controller_types
from spacectl.files.yamlio import parse_yaml
from spacectl.scenario.load import load_scenario
from spacectl.schema.robot import RobotFile
from spacectl.schema.scenario import DisturbanceSpec, ScenarioFile
from spacectl.schema.units import field_unit

REPO = Path(__file__).resolve().parents[1]
CASE_D = REPO / "scenarios" / "paper" / "case_d.yaml"
WRITERS = (
    "show",
    "urdf",
    "mjcf",
    "baseline",
    "report",
    "run",
    "sweep",
    "bench-law",
)  # every command that writes a file or store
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


def _models_in(annotation: object) -> Iterator[type[BaseModel]]:
    """Every pydantic model a field's type holds (list[SineSpec] | None -> SineSpec)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation
    for arg in get_args(annotation):
        yield from _models_in(arg)


def _sections_of(model: type[BaseModel], found: dict[type[BaseModel], None]) -> dict[type[BaseModel], None]:
    """``model`` and every model under it, in the order met (the schema walked, not spacectl list)."""
    found[model] = None
    for info in model.model_fields.values():
        for nested in _models_in(info.annotation):
            if nested not in found:
                _sections_of(nested, found)
    return found


def _listed(text: str) -> dict[str, list[list[str]]]:
    """spacectl list's scenario sections: header (``initial.base``) -> its rows, each split into columns."""
    sections: dict[str, list[list[str]]] = {}
    header = ""
    for line in text.split("Controller types")[0].splitlines():
        if line.startswith("    "):
            sections[header].append(re.split(r"\s{2,}", line.strip()))
        elif line.startswith("  "):
            header = line.strip().split(":")[0]
            sections[header] = []
    return sections


def test_list_covers_every_section_of_the_schema_with_units(cli: Cli) -> None:
    """Every section a scenario can have, found by walking the schema (so that a new one is caught), is listed
    with every one of its fields, each with its unit where the field has one; so is the top level, robot,
    controllers and disturbances included, and every controller type's settings."""
    text = cli("list", env={"COLUMNS": "250"}).stdout
    sections = _listed(text)
    assert [row[0] for row in sections["(top level)"]] == list(ScenarioFile.model_fields), sections["(top level)"]
    assert {"robot", "disturbances[]", "controllers.<name>", "initial.base", "disturbances[].noise"} <= set(sections)
    tables = {tuple(row[0] for row in rows): rows for rows in sections.values() if rows}
    models = _sections_of(ScenarioFile, {})
    assert RobotFile in models and DisturbanceSpec in models
    for model in models:
        names = tuple(info.alias or name for name, info in model.model_fields.items())
        assert names in tables, f"{model.__name__} is not listed: {names}"
        for name, row in zip(model.model_fields, tables[names], strict=True):
            unit = field_unit(model, name)
            assert unit is None or unit in row, (model.__name__, name, unit, row)
    for name, ctype in controller_types().items():
        block = text.split(f"\n{name}: ", 1)[1].split("\n\n")[0]
        for field, info in ctype.config.model_fields.items():
            row = next(line for line in block.splitlines()[1:] if line.split()[0] == (info.alias or field))
            assert (unit := field_unit(ctype.config, field)) is None or unit in row, (name, field, row)


def test_schema_help_lists_every_kind(cli: Cli) -> None:
    text = " ".join(cli("schema", "-h", env=WIDTH).stdout.split())
    assert f"Which file's schema: {', '.join(kind.value for kind in SchemaKind)}." in text, text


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


def test_the_refusal_helper_fails_on_each_breach_of_the_bad_input_contract(tmp_path: Path) -> None:
    """support.refusals.refused, the contract many tests assert: each breach of it fails, the kept one passes."""
    from support.cli import Ran
    from support.refusals import refused

    path, line = tmp_path / "bad.yaml", f"{tmp_path / 'bad.yaml'}:4:16: sensors.noise_scale: must be at least 0"
    kept = refused(Ran(2, "", line + "\n", line + "\n"), path)
    assert (kept.place, kept.field, kept.message) == ("4:16", "sensors.noise_scale", "must be at least 0")
    (tmp_path / "written").write_text("")
    breaches = {
        "exit 1": (Ran(1, "", line + "\n", ""), ()),
        "a traceback": (Ran(2, "", "Traceback (most recent call last):\n", ""), ()),
        "stdout": (Ran(2, "ok\n", line + "\n", ""), ()),
        "two lines": (Ran(2, "", f"{line}\n{line}\n", ""), ()),
        "not located": (Ran(2, "", "error: something\n", ""), ()),
        "another file": (Ran(2, "", line.replace("bad.yaml", "other.yaml") + "\n", ""), ()),
        "a file written": (Ran(2, "", line + "\n", ""), (tmp_path / "written",)),
    }
    for what, (ran, unwritten) in breaches.items():
        with pytest.raises(AssertionError):
            refused(ran, path, *unwritten)
            pytest.fail(f"refused() let {what} through")
