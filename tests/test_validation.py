"""Validation through the CLI: every problem of a file in one pass, file kinds told apart, strict numbers,
and the located semantic checks of the controller settings and the noise seed (issues 10 and 11).

Each case runs `spacectl validate` and `spacectl run`: exit 2, exactly the located lines, nothing written.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from support.cli import Cli
from support.refusals import refused

REPO = Path(__file__).resolve().parents[1]

# A valid scenario; the line numbers in the tables below are those of this text.
SCENARIO = """\
name: probe
robot: robot.yaml
initial:
  base: {position: [0.8, 1.5], yaw_deg: -15.0}
  joints_deg: {arm1: [30.0, -120.0, 45.0], arm2: [0.0, 120.0, -75.0]}
trajectory:
  duration: 10.0
  goals:
    arm1: {tip: [3.2, 1.4], attitude_deg: -60.0}
    arm2: {joints_deg: [10.0, 100.0, -60.0]}
disturbances:
  - dofs: [base_x]
    noise: {std: 0.1, dt: 0.01, seed: 3}
simulation:
  duration: 10.0
  max_step: 0.001
controllers:
  tde_smc:
    type: tde_smc
    period: 0.001
    h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    lambda: 5.0
    gain: 0.3
"""


def edit(text: str, *changes: tuple[str, str]) -> str:
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


@pytest.fixture
def robot(tmp_path: Path) -> Path:
    return Path(shutil.copy(REPO / "scenarios" / "robots" / "paper_dual_arm.yaml", tmp_path / "robot.yaml"))


def assert_refused(cli: Cli, path: Path, expected: list[str], out: Path) -> None:
    """validate and run: exit 2, exactly ``expected`` ('line:column: field: message' in ``path``), nothing written."""
    assert_refused_lines(cli, path, [f"{path}:{line}" for line in expected], out)


def assert_refused_lines(cli: Cli, path: Path, expected: list[str], out: Path) -> None:
    """validate and run: exit 2, exactly the ``expected`` lines on stderr, nothing written."""
    for args in (["validate", path], ["run", path, "--out", out]):
        result = cli(*args)
        assert result.exit_code == 2, result.output
        assert "Traceback" not in result.output
        assert result.stdout == ""
        assert result.stderr.splitlines() == expected
        assert not out.exists()


def test_the_probe_scenario_is_valid(cli: Cli, tmp_path: Path, robot: Path) -> None:
    path = tmp_path / "probe.yaml"
    path.write_text(SCENARIO)
    result = cli("validate", path)
    assert result.exit_code == 0, result.output


# -- every problem in one pass ----------------------------------------------------------------------------


def test_unknown_missing_invalid_and_robot_dependent_problems_in_one_pass(
    cli: Cli, tmp_path: Path, robot: Path
) -> None:
    """Issue 10 item 5: an unknown field used to hide the rest until it was fixed (the shape check stopped
    before the checks against the robot and the controller settings)."""
    text = edit(
        SCENARIO,
        ("name: probe\n", "name: probe\ncolour: red\n"),  # unknown top-level field (line 2)
        ("    arm1: {tip: [3.2, 1.4], attitude_deg: -60.0}", "    arm9: {tip: [3.2, 1.4], attitude_deg: -60.0}"),
        ("  max_step: 0.001", "  max_step: 0.001\n  substep: 4"),  # unknown, in a section that is otherwise fine
        ("  - dofs: [base_x]", "  - dofs: [base_q]"),
        ("    lambda: 5.0", "    lambda: 5.0\n    wibble: 3"),  # unknown controller field
        ("    gain: 0.3", "    gain: nope"),
    )
    path = tmp_path / "probe.yaml"
    path.write_text(text)
    assert_refused(
        cli,
        path,
        [
            "2:1: colour: unknown field",
            "10:11: trajectory.goals.arm9: robot 'paper_dual_arm' has no end effector 'arm9' "
            "(end effectors: arm1, arm2)",
            "13:12: disturbances.0.dofs.0: unknown DOF 'base_q' (DOFs: base_x, base_y, base_yaw, arm1_j1, arm1_j2, "
            "arm1_j3, arm2_j1, arm2_j2, arm2_j3)",
            "18:3: simulation.substep: unknown field",
            "25:5: controllers.tde_smc.wibble: unknown field",
            "26:11: controllers.tde_smc.gain: must be a number or a list, not text (got 'nope')",
        ],
        tmp_path / "runs",
    )


def test_a_broken_section_does_not_hide_the_others(cli: Cli, tmp_path: Path, robot: Path) -> None:
    """A section that fails its shape check is skipped; the other sections are still checked against the robot."""
    text = edit(
        SCENARIO,
        ("  duration: 10.0\n  max_step", "  duration: -1.0\n  max_step"),
        ("    arm1: {tip: [3.2, 1.4], attitude_deg: -60.0}", "    arm9: {tip: [3.2, 1.4], attitude_deg: -60.0}"),
        ("    h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "    h_bar: [10.0, 10.0]"),
    )
    path = tmp_path / "probe.yaml"
    path.write_text(text)
    assert_refused(
        cli,
        path,
        [
            "9:11: trajectory.goals.arm9: robot 'paper_dual_arm' has no end effector 'arm9' "
            "(end effectors: arm1, arm2)",
            "15:13: simulation.duration: must be greater than 0 (got -1.0)",
            "21:12: controllers.tde_smc.h_bar: needs 1 or 9 values (one per DOF of the robot), got 2",
        ],
        tmp_path / "runs",
    )


def test_an_invalid_robot_does_not_hide_the_controller_settings(cli: Cli, tmp_path: Path, robot: Path) -> None:
    """Without a valid robot, the checks against it cannot run; the settings that need no robot still do."""
    robot.write_text(edit(robot.read_text(), ("mass: 400.0", "mass: -400.0")))
    path = tmp_path / "probe.yaml"
    path.write_text(
        edit(SCENARIO, ("    lambda: 5.0", "    lambda: -5.0"), ("name: probe\n", "name: probe\ncolour: red\n"))
    )
    assert_refused_lines(
        cli,
        path,
        [
            f"{path}:2:1: colour: unknown field",
            f"{path}:23:13: controllers.tde_smc.lambda: must be at least 0 (got -5.0)",
            f"{robot}:10:9: base.mass: must be greater than 0 (got -400.0)",
        ],
        tmp_path / "runs",
    )


def test_robot_file_unknown_field_and_semantic_problem_in_one_pass(cli: Cli, tmp_path: Path, robot: Path) -> None:
    """The planar-axis check used to wait until the unknown field was fixed."""
    text = edit(
        robot.read_text(),
        ("name: paper_dual_arm", "name: paper_dual_arm\ncolour: red"),  # line 7
        ("rpy_deg: [0.0, 0.0, 45.0]", "rpy_deg: [90.0, 0.0, 45.0]"),  # line 15
    )
    robot.write_text(text)
    result = cli("validate", robot)
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"{robot}:7:1: colour: unknown field",
        f"{robot}:15:22: arms.arm1.mount.rpy_deg: a planar robot's arm mount may only rotate about z",
    ]


# -- file kinds -------------------------------------------------------------------------------------------


def test_a_robot_file_given_to_run_is_said_to_be_one(cli: Cli, tmp_path: Path, robot: Path) -> None:
    problem = refused(cli("run", robot, "--out", tmp_path / "runs"), robot, tmp_path / "runs")
    line = next(i for i, row in enumerate(robot.read_text().splitlines(), 1) if row.startswith("name:"))
    assert problem.text == (
        f"{robot}:{line}:1: <root>: this is a robot file (it has arms, base), not a scenario file: a scenario "
        "names its robot file in 'robot:'"
    )


@pytest.mark.parametrize("command", ["urdf", "mjcf"])
def test_a_scenario_given_as_a_robot_is_said_to_be_one(cli: Cli, tmp_path: Path, robot: Path, command: str) -> None:
    path = tmp_path / "probe.yaml"
    path.write_text(SCENARIO)
    problem = refused(cli(command, path, "-o", tmp_path / "out.xml"), path, tmp_path / "out.xml")
    assert problem.text == (
        f"{path}:1:1: <root>: this is a scenario file (it has controllers, trajectory), not a robot file: its robot "
        "file is 'robot.yaml'"
    )


def test_extending_a_robot_file_is_said_to_be_wrong(cli: Cli, tmp_path: Path, robot: Path) -> None:
    path = tmp_path / "probe.yaml"
    path.write_text("name: probe\nextends: robot.yaml\n")
    assert_refused(
        cli,
        path,
        ["2:10: extends: 'robot.yaml' is a robot file, not a scenario: a scenario names its robot file in 'robot:'"],
        tmp_path / "runs",
    )


# -- strict numbers and semantic checks of the settings -----------------------------------------------------

NOT_TEXT = "not text (got {}: write numbers without quotes)"

# (old line, new line, the one expected 'line:column: field: message')
SCENARIO_CASES = [
    (
        "  duration: 10.0\n  max_step",
        "  duration: true\n  max_step",
        "15:13: simulation.duration: must be a number, not true or false (got true)",
    ),
    (
        "  max_step: 0.001",
        '  max_step: "0.001"',
        "16:13: simulation.max_step: must be a number, " + NOT_TEXT.format("'0.001'"),
    ),
    (
        "  max_step: 0.001",
        "  max_step: 0.001\n  substeps: true",
        "17:13: simulation.substeps: must be an integer, not true or false (got true)",
    ),
    (
        "    period: 0.001",
        "    period: true",
        "20:13: controllers.tde_smc.period: must be a number, not true or false (got true)",
    ),
    (
        "    period: 0.001",
        '    period: "1e3"',
        "20:13: controllers.tde_smc.period: must be a number, " + NOT_TEXT.format("'1e3'"),
    ),
    (
        "    lambda: 5.0",
        '    lambda: "400"',
        "22:13: controllers.tde_smc.lambda: must be a number or a list, " + NOT_TEXT.format("'400'"),
    ),
    (
        "    h_bar: [10.0, 10.0, 20.0,",
        "    h_bar: [10.0, true, 20.0,",
        "21:19: controllers.tde_smc.h_bar.1: must be a number, not true or false (got true)",
    ),
    ("seed: 3}", 'seed: "3"}', "13:39: disturbances.0.noise.seed: must be an integer, " + NOT_TEXT.format("'3'")),
    (
        "trajectory:\n  duration: 10.0",
        "trajectory:\n  duration: '10'",
        "7:13: trajectory.duration: must be a number, " + NOT_TEXT.format("'10'"),
    ),
    # semantic checks (issue 11 item 3)
    (
        "    h_bar: [10.0, 10.0, 20.0, 1.0,",
        "    h_bar: [10.0, 10.0, 20.0, 0.0,",
        "21:12: controllers.tde_smc.h_bar: must be greater than 0 (entry 3 is 0.0)",
    ),
    (
        "    h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
        "    h_bar: -1",
        "21:12: controllers.tde_smc.h_bar: must be greater than 0 (got -1.0)",
    ),
    ("    lambda: 5.0", "    lambda: -5", "22:13: controllers.tde_smc.lambda: must be at least 0 (got -5.0)"),
    ("    gain: 0.3", "    gain: [0.3, -0.3]", "23:11: controllers.tde_smc.gain: must be at least 0 (entry 1 is -0.3)"),
    ("seed: 3}", "seed: -3}", "13:39: disturbances.0.noise.seed: must be at least 0 (got -3)"),
]


@pytest.mark.parametrize(("old", "new", "expected"), SCENARIO_CASES, ids=[c[1].strip() for c in SCENARIO_CASES])
def test_scenario_values_refused_with_their_location(
    cli: Cli, tmp_path: Path, robot: Path, old: str, new: str, expected: str
) -> None:
    path = tmp_path / "probe.yaml"
    path.write_text(edit(SCENARIO, (old, new)))
    assert_refused(cli, path, [expected], tmp_path / "runs")


ROBOT_CASES = [
    ("mass: 400.0", "mass: true", "base.mass: must be a number, not true or false (got true)"),
    ("mass: 400.0", 'mass: "400"', "base.mass: must be a number, " + NOT_TEXT.format("'400'")),
    ("mass: 400.0", "mass: '1e3'", "base.mass: must be a number, " + NOT_TEXT.format("'1e3'")),
]


@pytest.mark.parametrize(("old", "new", "expected"), ROBOT_CASES, ids=[c[1] for c in ROBOT_CASES])
def test_robot_values_refused_with_their_location(
    cli: Cli, tmp_path: Path, robot: Path, old: str, new: str, expected: str
) -> None:
    text = robot.read_text()
    row = next(i for i, line in enumerate(text.splitlines(), 1) if old in line)
    column = text.splitlines()[row - 1].index(old) + len("mass: ") + 1
    robot.write_text(edit(text, (old, new)))
    out = tmp_path / "out.xml"
    for args in (["validate", robot], ["mjcf", robot, "-o", out]):
        assert refused(cli(*args), robot, out).text == f"{robot}:{row}:{column}: {expected}"


def test_integers_stay_accepted_where_floats_are_expected(cli: Cli, tmp_path: Path, robot: Path) -> None:
    robot.write_text(edit(robot.read_text(), ("mass: 400.0", "mass: 400")))
    path = tmp_path / "probe.yaml"
    path.write_text(
        edit(SCENARIO, ("  duration: 10.0\n  max_step", "  duration: 10\n  max_step"), ("gain: 0.3", "gain: 1"))
    )
    result = cli("validate", path, robot)
    assert result.exit_code == 0, result.output
