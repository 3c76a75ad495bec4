"""`spacectl validate` / `show` / `schema scenario` / `list` on scenario files: exact problem locations."""

from __future__ import annotations

import json
import shutil
import textwrap
from pathlib import Path

import pytest
from support.cli import Cli, Ran

from spacectl.control import controller_types
from spacectl.files.yamlio import MAX_NODES, load_yaml
from spacectl.scenario.resolve import scenario_json_schema
from spacectl.schema.scenario import ScenarioFile

REPO = Path(__file__).resolve().parents[1]
PAPER = sorted((REPO / "scenarios" / "paper").glob("*.yaml"))

# A valid scenario (base.yaml) and one extending it from a subdirectory (sub/child.yaml); tests swap
# single lines for bad ones (line numbers are noted for the assertions).
BASE = """\
name: base
robot: robots/robot.yaml
initial:
  base: {position: [0.8, 1.5], yaw_deg: -15.0}
  joints_deg: {arm1: [30.0, -120.0, 45.0], arm2: [0.0, 120.0, -75.0]}
trajectory:
  duration: 10.0
  goals:
    arm1: {tip: [3.2, 1.4], attitude_deg: -60.0}
    arm2: {tip: [3.04471, 0.82044], attitude_deg: 30.0}
simulation: {duration: 10.0}
controllers:
  ctc:
    type: ctc
    period: 0.00025
    kp: [1.5e6, 1.6e6, 8.0e6, 8.0e4, 4.0e4, 1.0e4, 8.0e4, 4.0e4, 1.0e4]
    kd: 1000.0
"""
CHILD = """\
name: child
extends: ../base.yaml
disturbances:
  - dofs: [base_x, arm1_j1]
    sines: [{amplitude: 0.2, omega: 1.0}]
"""


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    """base.yaml, sub/child.yaml (extends ../base.yaml) and robots/robot.yaml, all valid."""
    robot = tmp_path / "robots" / "robot.yaml"
    robot.parent.mkdir()
    shutil.copy(REPO / "scenarios" / "robots" / "paper_dual_arm.yaml", robot)
    return {"base": write(tmp_path / "base.yaml", BASE), "child": write(tmp_path / "sub" / "child.yaml", CHILD)}


def assert_problems(result: Ran, *expected: str) -> None:
    """Exit 2, nothing on stdout, and exactly these 'file:line:column: field: message' lines on stderr."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stdout == ""
    assert result.stderr.splitlines() == list(expected)


# -- good files -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.name)
def test_paper_scenarios_validate(cli: Cli, path: Path) -> None:
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{path}: ok\n"


def test_a_chain_validates(cli: Cli, files: dict[str, Path]) -> None:
    result = cli("validate", files["child"], files["base"])
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{files['child']}: ok\n{files['base']}: ok\n"


@pytest.mark.parametrize("name", ["case_d.yaml", "case_a_ctc_1ms.yaml"])
def test_show_output_validates_on_its_own(cli: Cli, name: str, tmp_path: Path) -> None:
    shown = cli("show", REPO / "scenarios" / "paper" / name)
    assert shown.exit_code == 0, shown.output
    saved = write(tmp_path / "elsewhere" / name, shown.stdout)
    assert "extends" not in load_yaml(saved).data
    result = cli("validate", saved)
    assert result.exit_code == 0, result.output


def test_show_to_a_file_carries_the_robot_inline(cli: Cli, files: dict[str, Path]) -> None:
    out = files["base"].parent / "out" / "resolved.yaml"
    out.parent.mkdir()
    result = cli("show", files["child"], "-o", out)
    assert result.exit_code == 0, result.output
    data = load_yaml(out).data
    assert data["robot"] == load_yaml(files["base"].parent / "robots" / "robot.yaml").data
    assert data["name"] == "child" and len(data["disturbances"]) == 1 and "ctc" in data["controllers"]
    assert cli("validate", out).exit_code == 0


def test_schema_scenario(cli: Cli) -> None:
    result = cli("schema", "scenario")
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document == scenario_json_schema()
    assert document["properties"].keys() == ScenarioFile.model_json_schema()["properties"].keys()


def test_list_names_every_controller_type_and_disturbance_kind(cli: Cli) -> None:
    result = cli("list")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    for name, ctype in controller_types().items():
        assert any(line.startswith(f"{name}: ") for line in lines)
        for field, info in ctype.config.model_fields.items():
            assert any(line.split()[:1] == [info.alias or field] for line in lines)
    for section in ("disturbances[].sines[]", "disturbances[].steps[]", "disturbances[].noise"):  # the terms
        assert f"  {section}" in lines
    assert any(line.split()[:3] == ["constant", "float", "0.0"] for line in lines)
    assert any(line.split()[:3] == ["period", "float", "(>"] and "sampling period" in line for line in lines)
    assert any(line.split()[:3] == ["omega", "float", "required"] for line in lines)


# -- bad files: the exact file, line, column and field of each problem ----------------------------------


_BOMB = [
    "lol: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]",
    *(f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]" for p, n in zip("abcdefgh", "bcdefghi", strict=True)),
]
_DOFS = ("base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3")
APPEND = None  # an edit with this as the old text appends the new text to the file

# (edits, problems): each edit (file, old text or APPEND, new text) applied to the valid files; each problem
# 'file:line:column: field: message' with {base}, {child}, {robot} and {dir} for the files and their folder.
SCENARIO_CASES = [
    pytest.param(
        [("base", "yaw_deg: -15.0}", "yaw_deg: -15.0")],
        [
            "{base}:5:13: <root>: invalid YAML: expected ',' or '}}', but got ':' "
            "(while parsing a flow mapping at line 4)"
        ],
        id="yaml syntax error in the parent",
    ),
    pytest.param(
        [("child", APPEND, "name: again\n")],
        ["{child}:6:1: name: duplicate key (first defined at line 1)"],
        id="duplicate key",
    ),
    pytest.param(
        [("base", "name: base", "name: !!python/object/apply:os.system ['touch pwned']")],
        ["{base}:1:7: name: explicit YAML tags are not allowed (found !!python/object/apply:os.system)"],
        id="python object tag in the parent",
    ),
    pytest.param(  # `e` (line 10) is the smallest node that alone expands past the limit
        [("child", APPEND, "\n".join(_BOMB) + "\n")],
        [f"{{child}}:10:4: e: alias expansion too large (more than {MAX_NODES} nodes)"],
        id="alias bomb",
    ),
    pytest.param(
        [("child", "../base.yaml", "../nope.yaml")],
        ["{child}:2:10: extends: scenario file '../nope.yaml' not found (looked for {dir}/nope.yaml)"],
        id="missing extends target",
    ),
    pytest.param(
        [("base", "name: base\n", "name: base\nextends: sub/child.yaml\n")],
        ["{base}:2:10: extends: circular extends: child.yaml -> base.yaml -> child.yaml"],
        id="circular extends",
    ),
    pytest.param(
        [("child", APPEND, "controllers:\n  ctc: {type: pid}\n")],
        ["{child}:7:15: controllers.ctc.type: unknown controller type 'pid' (known: ctc, ctc_smc, tde_smc)"],
        id="unknown controller type",
    ),
    pytest.param(
        [("child", APPEND, "controllers:\n  ctc:\n    kp: [1, 2, 3, 4, 5, 6, 7, 8]\n")],
        ["{child}:8:9: controllers.ctc.kp: needs 1 or 9 values (one per DOF of the robot), got 8"],
        id="gain vector of the wrong length",
    ),
    pytest.param(
        [("base", "period: 0.00025", "period: 0")],
        ["{base}:15:13: controllers.ctc.period: must be greater than 0 (got 0)"],
        id="non-positive period in the parent",
    ),
    pytest.param(
        [("child", APPEND, "simulation: {duration: .inf}\n")],
        ["{child}:6:24: simulation.duration: must be a finite number"],
        id="non-finite number",
    ),
    pytest.param(
        [("child", "arm1_j1]", "arm9_j1]")],
        [f"{{child}}:4:20: disturbances.0.dofs.1: unknown DOF 'arm9_j1' (DOFs: {', '.join(_DOFS)})"],
        id="unknown DOF in disturbances",
    ),
    pytest.param(
        [("base", "robots/robot.yaml", "robots/nope.yaml")],
        ["{base}:2:8: robot: robot file not found (looked for {dir}/robots/nope.yaml)"],
        id="missing robot file",
    ),
    pytest.param(
        [("robot", "mass: 400.0", "mass: -400.0")],
        ["{robot}:10:9: base.mass: must be greater than 0 (got -400.0)"],
        id="problem inside the robot file",
    ),
    pytest.param(
        [("base", "simulation: {duration: 10.0}\n", ""), ("child", APPEND, "initial: null\n")],
        ["{child}:1:1: simulation: missing required field", "{child}:6:10: initial: missing required field"],
        id="missing field reported in the top file",
    ),
    pytest.param(
        [
            ("base", "period: 0.00025", "period: 0"),
            ("child", "arm1_j1]", "arm9_j1]"),
            (
                "child",
                APPEND,
                "controllers:\n  ctc2: {type: ctc, period: 0.001, kp: [1, 2, 3, 4, 5, 6, 7, 8], kd: 1}\n",
            ),
        ],
        [
            f"{{child}}:4:20: disturbances.0.dofs.1: unknown DOF 'arm9_j1' (DOFs: {', '.join(_DOFS)})",
            "{child}:7:40: controllers.ctc2.kp: needs 1 or 9 values (one per DOF of the robot), got 8",
            "{base}:15:13: controllers.ctc.period: must be greater than 0 (got 0)",
        ],
        id="every problem at once in both files",
    ),
]


def apply_edits(files: dict[str, Path], edits: list[tuple[str, str | None, str]]) -> dict[str, Path]:
    """Apply the edits to the valid files; the paths by name, with the robot's and the folder's too."""
    paths = {**files, "robot": files["base"].parent / "robots" / "robot.yaml", "dir": files["base"].parent}
    for name, old, new in edits:
        text = paths[name].read_text()
        paths[name].write_text(text + new if old is APPEND else edit(text, old, new))
    return paths


@pytest.mark.parametrize(("edits", "expected"), SCENARIO_CASES)
def test_scenario_problem_located(cli: Cli, files: dict[str, Path], edits: list, expected: list[str]) -> None:
    paths = apply_edits(files, edits)
    assert_problems(cli("validate", files["child"]), *(e.format(**paths) for e in expected))
    assert not (Path.cwd() / "pwned").exists()  # a tag never runs anything


def test_unreachable_grasp_target(cli: Cli, files: dict[str, Path]) -> None:
    write(files["child"], CHILD + "trajectory:\n  goals:\n    arm1: {tip: [30.0, 1.4]}\n")
    result = cli("validate", files["child"])
    assert result.exit_code == 2
    [line] = result.stderr.splitlines()  # the message goes on with distances
    assert line.startswith(f"{files['child']}:8:11: trajectory.goals.arm1: target out of reach: wrist 28.")


def test_missing_scenario_file(cli: Cli, tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    assert_problems(cli("validate", path), f"{path}:1:1: <root>: file not found")
    assert_problems(cli("show", path), f"{path}:1:1: <root>: file not found")


def test_show_reports_problems_like_validate(cli: Cli, files: dict[str, Path]) -> None:
    write(files["child"], CHILD + "simulation: {duration: .inf}\n")
    assert_problems(cli("show", files["child"]), f"{files['child']}:6:24: simulation.duration: must be a finite number")


@pytest.mark.parametrize("name", ["case_a", "case_b", "case_c", "case_d", "case_a_ctc_1ms"])
def test_json_schema_validates_the_resolved_paper_scenarios(cli: Cli, name: str) -> None:
    """`spacectl schema scenario` accepts every paper scenario after extends, controllers included."""
    import jsonschema

    from spacectl.scenario.load import resolved_document

    result = cli("schema", "scenario")
    schema = json.loads(result.stdout)
    document = resolved_document(REPO / "scenarios" / "paper" / f"{name}.yaml")
    jsonschema.validate(document, schema)
    broken = {**document, "controllers": {"ctc": {**document["controllers"].get("ctc", {}), "type": "lqr"}}}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schema)


def test_json_schema_validates_the_robot_files(cli: Cli) -> None:
    import jsonschema

    schema = json.loads(cli("schema", "robot").stdout)
    for path in (REPO / "scenarios" / "robots").glob("*.yaml"):
        jsonschema.validate(load_yaml(path).data, schema)
