"""`spacectl validate` / `schema` / `urdf` and the error layer behind them (spacectl.files.errors)."""

from __future__ import annotations

import json
import os
import textwrap
from pathlib import Path
from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field
from support.cli import Cli, Ran

from spacectl.cli import files as cli_files
from spacectl.files.errors import SpacectlFileError, validate_model
from spacectl.files.yamlio import MAX_NODES, parse_yaml
from spacectl.formats.robot_yaml import load_robot_file
from spacectl.schema.robot import RobotFile, RobotFileOnDisk

REPO = Path(__file__).resolve().parents[1]
SHIPPED_ROBOTS = sorted((REPO / "scenarios" / "robots").glob("*.yaml"))

# A valid planar robot; tests swap single lines for bad ones (line numbers are noted for the assertions).
GOOD = """\
name: tiny
base:
  kind: planar
  mass: 100.0
  inertia: {zz: 10.0}
arms:
  arm1:
    links:
      - {a: 0.5, mass: 5.0, inertia: {zz: 0.5}}
      - {a: 0.5, mass: 4.0, inertia: {zz: 0.4}}
"""


def robot(tmp_path: Path, text: str, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def bad_robot(tmp_path: Path, old: str, new: str) -> Path:
    assert old in GOOD
    return robot(tmp_path, GOOD.replace(old, new, 1))


def assert_problems(result: Ran, path: Path, *expected: str) -> None:
    """Exit 2, nothing on stdout, and exactly these 'line:column: field: message' problems on stderr."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stdout == ""
    assert result.stderr.splitlines() == [f"{path}:{e}" for e in expected]


# -- good files ---------------------------------------------------------------------------------------


def test_good_robot_validates(cli: Cli, tmp_path: Path) -> None:
    path = robot(tmp_path, GOOD)
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{path}: ok\n"


@pytest.mark.parametrize("path", SHIPPED_ROBOTS, ids=lambda p: p.name)
def test_shipped_robots_validate(cli: Cli, path: Path) -> None:
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{path}: ok\n"


def test_shipped_robots_exist() -> None:
    assert {p.name for p in SHIPPED_ROBOTS} >= {"paper_dual_arm.yaml", "spatial_three_arm.yaml"}


def test_load_robot_file_returns_the_model() -> None:
    spec = load_robot_file(REPO / "scenarios" / "robots" / "paper_dual_arm.yaml")
    assert isinstance(spec, RobotFile)
    assert set(spec.arms) == {"arm1", "arm2"}


# -- bad robot files: the exact place and field of each problem ------------------------------------------


# (old line, new line, the problems as 'line:column: field: message'): GOOD with one edit each
ROBOT_CASES = [
    pytest.param(
        "  mass: 100.0\n", "  mass: 100.0\n  colour: red\n", ["5:3: base.colour: unknown field"], id="unknown field"
    ),
    pytest.param(
        "mass: 5.0",
        "mass: -5.0",
        ["9:24: arms.arm1.links.0.mass: must be at least 0 (got -5.0)"],
        id="negative mass",
    ),
    *(
        pytest.param(
            "  mass: 100.0", f"  mass: {value}", ["4:9: base.mass: must be a finite number"], id=f"mass {value}"
        )
        for value in (".nan", ".inf", "-.inf", ".NaN")
    ),
    pytest.param(
        "inertia: {zz: 10.0}",
        "inertia: {xx: 1.0, yy: 1.0, zz: 1.0, xy: 5.0}",
        ["5:12: base.inertia: inertia is not positive definite (principal moments [-4.0, 1.0, 6.0])"],
        id="inertia not positive definite",
    ),
    pytest.param(
        GOOD[GOOD.index("    links:\n") :],
        "    links: []\n",
        ["8:12: arms.arm1.links: must have at least one item"],
        id="arm with no links",
    ),
    pytest.param(
        "inertia: {zz: 10.0}",
        "inertia: {zz: 10.0",
        ["6:5: <root>: invalid YAML: expected ',' or '}', but got ':' (while parsing a flow mapping at line 5)"],
        id="yaml that does not parse",
    ),
    pytest.param(
        "  kind: planar\n",
        "  kind: planar\n  kind: spatial\n",
        ["4:3: base.kind: duplicate key (first defined at line 3)"],
        id="duplicate key",
    ),
    pytest.param(
        "name: tiny",
        "name: !!python/object/apply:os.system ['touch pwned']",
        ["1:7: name: explicit YAML tags are not allowed (found !!python/object/apply:os.system)"],
        id="python object tag",
    ),
    pytest.param(
        "{a: 0.5, mass: 4.0",
        "{a: 0.5, alpha_deg: 90, mass: 4.0",
        ["10:29: arms.arm1.links.1.alpha_deg: a planar robot needs alpha in {0, 180} deg"],
        id="planar robot with alpha 90",
    ),
    pytest.param(
        "  arm1:\n",
        "  arm1:\n    tip: {alpha_deg: 90}\n    mount: {rpy_deg: [90, 0, 0]}\n",
        [
            "8:22: arms.arm1.tip.alpha_deg: a planar robot needs alpha in {0, 180} deg",
            "9:22: arms.arm1.mount.rpy_deg: a planar robot's arm mount may only rotate about z",
        ],
        id="semantic problems in tip and mount",
    ),
]


@pytest.mark.parametrize(("old", "new", "expected"), ROBOT_CASES)
def test_bad_robot_file_problem_located(cli: Cli, tmp_path: Path, old: str, new: str, expected: list[str]) -> None:
    path = bad_robot(tmp_path, old, new)
    assert_problems(cli("validate", path), path, *expected)
    assert not (Path.cwd() / "pwned").exists()  # a tag never runs anything


_LAUGHS = [
    "lol: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]",
    *(f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]" for p, n in zip("abcdefgh", "bcdefghi", strict=True)),
]

# (the whole file, the problems as 'line:column: field: message')
WHOLE_FILE_CASES = [
    pytest.param(  # `e` (line 15) is the smallest node that alone expands past the limit: 111,111 nodes (d 11,111)
        GOOD + "\n".join(_LAUGHS) + "\n",
        [f"15:4: e: alias expansion too large (more than {MAX_NODES} nodes)"],
        id="billion laughs",
    ),
    pytest.param(
        "# a robot\nname: x\nbase: {kind: planar, mass: 1, inertia: {zz: 1}}\n",
        ["2:1: arms: missing required field"],
        id="missing top-level field points at the document",
    ),
    pytest.param(
        "foo: 1\n",
        [
            "1:1: <root>: unrecognised file (a sweep file has draws, grid, scenario; "
            "a scenario file has controllers, extends, trajectory; "
            "a robot file has arms, base)"
        ],
        id="unrecognised file",
    ),
]


@pytest.mark.parametrize(("text", "expected"), WHOLE_FILE_CASES)
def test_bad_file_problem_located(cli: Cli, tmp_path: Path, text: str, expected: list[str]) -> None:
    path = robot(tmp_path, text)
    assert_problems(cli("validate", path), path, *expected)


def test_missing_file(cli: Cli, tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    assert_problems(cli("validate", path), path, "1:1: <root>: file not found")


def test_directory(cli: Cli, tmp_path: Path) -> None:
    assert_problems(cli("validate", tmp_path), tmp_path, "1:1: <root>: file not found (it is a directory)")


def test_every_problem_in_a_file_is_reported(cli: Cli, tmp_path: Path) -> None:
    path = robot(
        tmp_path,
        """\
        name: ""
        colour: red
        base:
          kind: circular
          mass: 0
          inertia: {zz: .nan}
        arms:
          bad-name:
            links:
              - {a: 0.5, inertia: {zz: 0.5}, com: [1, 2]}
          arm2:
            links: []
        """,
    )
    assert_problems(
        cli("validate", path),
        path,
        "1:7: name: must match the pattern '^[A-Za-z0-9][A-Za-z0-9_.-]*$' (got '')",
        "2:1: colour: unknown field",
        "4:9: base.kind: must be one of 'planar' or 'spatial' (got 'circular')",
        "5:9: base.mass: must be greater than 0 (got 0)",
        "6:17: base.inertia.zz: must be a finite number",
        "8:3: arms.bad-name: invalid key: must match the pattern '^[A-Za-z][A-Za-z0-9_]*$' (got 'bad-name')",
        "10:9: arms.bad-name.links.0.mass: missing required field",
        "10:43: arms.bad-name.links.0.com: must have at least 3 items (got 2)",
        "12:12: arms.arm2.links: must have at least one item",
    )


def test_several_files_good_and_bad(cli: Cli, tmp_path: Path) -> None:
    good = robot(tmp_path, GOOD, "good.yaml")
    bad = robot(tmp_path, GOOD.replace("mass: 4.0", "mass: -4.0"), "bad.yaml")
    result = cli("validate", bad, good, tmp_path / "gone.yaml")
    assert result.exit_code == 2
    assert result.stdout == f"{good}: ok\n"
    assert result.stderr.splitlines() == [
        f"{bad}:10:24: arms.arm1.links.1.mass: must be at least 0 (got -4.0)",
        f"{tmp_path / 'gone.yaml'}:1:1: <root>: file not found",
    ]


# -- unexpected errors ---------------------------------------------------------------------------------


def _boom(path: Path) -> None:
    raise RuntimeError("something\nbroke")


def test_unexpected_error_is_one_line_and_exit_1(cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli_files, "_validate_file", _boom)
    result = cli("validate", robot(tmp_path, GOOD), env={"SPACECTL_DEBUG": ""})
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    assert result.stderr == "error: RuntimeError: something broke (SPACECTL_DEBUG=1 shows a traceback)\n"


def test_unexpected_error_propagates_with_debug(cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli_files, "_validate_file", _boom)
    result = cli("validate", robot(tmp_path, GOOD), env={"SPACECTL_DEBUG": "1"})
    assert isinstance(result.exception, RuntimeError)


# -- schema, urdf -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("args", [("schema", "robot"), ("schema",)])
def test_schema_prints_json_schema(cli: Cli, args: tuple[str, ...]) -> None:
    result = cli(*args)
    assert result.exit_code == 0, result.output
    schema = json.loads(result.stdout)
    assert schema == RobotFileOnDisk.model_json_schema()  # the robot file as written: arms from files too
    assert schema["additionalProperties"] is False
    assert {"name", "base", "arms"} <= set(schema["properties"])


def test_schema_rejects_unknown_kind(cli: Cli) -> None:
    result = cli("schema", "spaceship")
    assert result.exit_code == 2
    assert "Traceback" not in result.output


def test_urdf_of_invalid_robot_exits_2(cli: Cli, tmp_path: Path) -> None:
    path = bad_robot(tmp_path, "mass: 5.0", "mass: -5.0")
    out = tmp_path / "out.urdf"
    assert_problems(cli("urdf", path, "-o", out), path, "9:24: arms.arm1.links.0.mass: must be at least 0 (got -5.0)")
    assert not out.exists()


def test_urdf_writes_the_file_atomically(cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    urdf = pytest.importorskip("spacectl.formats.urdf")
    monkeypatch.setattr(urdf, "robot_to_urdf", lambda spec: f"<robot name='{spec.name}'/>\n")
    out = tmp_path / "out.urdf"
    out.write_text("old")
    result = cli("urdf", robot(tmp_path, GOOD), "-o", out)
    assert result.exit_code == 0, result.output
    assert out.read_text() == "<robot name='tiny'/>\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.urdf", "robot.yaml"]  # no temp file left


@pytest.mark.slow
def test_module_entry_point_never_shows_a_traceback(cli: Cli, tmp_path: Path) -> None:
    path = bad_robot(tmp_path, "name: tiny", "name: !!python/object/apply:os.system ['echo pwned']")
    env = {**os.environ, "PYTHONPATH": str(REPO), "SPACECTL_DEBUG": ""}
    proc = cli.process("validate", path, env=env, cwd=tmp_path, timeout=120, module=True)
    assert proc.exit_code == 2
    assert "Traceback" not in proc.stderr
    assert "pwned" not in proc.stdout
    assert proc.stderr.startswith(f"{path}:1:7: name: explicit YAML tags are not allowed")


# -- validate_model: pydantic's own path entries are dropped ---------------------------------------------


class _Circle(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["circle"]
    radius: float = Field(gt=0)


class _Square(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["square"]
    side: float = Field(gt=0)


class _Drawing(BaseModel):
    model_config = ConfigDict(extra="forbid")
    shapes: list[_Circle | _Square] = Field(default_factory=list)
    tagged: list[Annotated[_Circle | _Square, Field(discriminator="kind")]] = Field(default_factory=list)
    size: int | float | None = None


def test_union_and_tag_noise_is_dropped_from_the_field_path() -> None:
    text = "shapes:\n  - {kind: circle, radius: -1}\ntagged:\n  - {kind: square, side: 0}\nsize: big\n"
    with pytest.raises(SpacectlFileError) as info:
        validate_model(_Drawing, parse_yaml(text, "d.yaml"), "d.yaml")
    fields = {(p.line, p.column, p.field) for p in info.value.problems}
    assert (2, 28, "shapes.0.radius") in fields
    assert (4, 26, "tagged.0.side") in fields
    assert {f for _, _, f in fields} <= {
        "shapes.0.radius",
        "shapes.0.side",
        "shapes.0.kind",
        "tagged.0.side",
        "size",
    }
    assert all("[" not in p.field and "circle" not in p.field for p in info.value.problems)


def test_bad_or_missing_union_tag_points_at_the_tag_field() -> None:
    text = "tagged:\n  - {kind: hexagon}\n  - {side: 3}\n"
    with pytest.raises(SpacectlFileError) as info:
        validate_model(_Drawing, parse_yaml(text, "d.yaml"), "d.yaml")
    assert str(info.value).splitlines() == [
        "d.yaml:2:12: tagged.0.kind: must be one of 'circle', 'square' (got 'hexagon')",
        "d.yaml:3:5: tagged.1.kind: missing required field",
    ]
