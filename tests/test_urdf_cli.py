"""URDF files through the command line and the loaders: `spacectl import` and `validate`, a scenario whose robot
is a URDF file (inlined, re-runnable from its run folder alone), the round trip through `spacectl urdf`, and a
corpus of bad files (tests/data/robots/bad/*.urdf), each refused with one located line, exit 2, nothing
written."""

from __future__ import annotations

import hashlib
import re
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.pinocchio_frames import assert_close

from spacectl import load_robot
from spacectl.files.yamlio import load_yaml
from spacectl.formats.robot_import import import_robot
from spacectl.formats.tree_import import description_from_tree
from spacectl.formats.urdf_read import read_urdf
from spacectl.model.robot import Robot

REPO = Path(__file__).resolve().parents[1]
VENDOR = REPO / "scenarios" / "robots" / "vendor"
UR5 = VENDOR / "ur_description" / "ur5_robot.urdf"
PANDA = VENDOR / "panda_description" / "panda.urdf"
BAD = REPO / "tests" / "data" / "robots" / "bad"
FINGERS = ("--lock", "panda_finger_joint1", "--lock", "panda_finger_joint2")

# file -> (line, field, words of the message) of its one problem
BAD_FILES = {
    "unknown_joint_type.urdf": (18, "joint[j1].type", "unknown joint type (got 'hinge'"),
    "loop.urdf": (39, "joint[j3].child", "closed loops are not supported"),
    "missing_parent.urdf": (19, "joint[j1].parent.link", "no link named 'bsae'"),
    "not_positive_definite.urdf": (11, "link[l1].inertial", "not positive definite"),
    "triangle_inequality.urdf": (11, "link[l1].inertial", "violate the triangle inequality"),
    "zero_mass.urdf": (12, "joint[j1]", "has no mass"),
    "mimic.urdf": (32, "joint[j2].mimic", "mimic joints are not supported; lock it with --lock j2"),
    "two_roots.urdf": (18, "link[l2]", "a second root link"),
    "not_xml.urdf": (19, "<root>", "not well-formed XML: mismatched tag"),
}


def test_the_bad_corpus_is_what_is_tested() -> None:
    assert sorted(p.name for p in BAD.glob("*.urdf")) == sorted(BAD_FILES)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_file_refused_located_nothing_written(cli: Cli, tmp_path: Path, name: str) -> None:
    line, field, words = BAD_FILES[name]
    out = tmp_path / "robot.yaml"
    for args in (("import", BAD / name, "-o", out), ("validate", BAD / name)):
        ran = cli.process(*args)
        assert ran.exit_code == 2, ran.output
        (problem,) = ran.stderr.splitlines()
        assert problem.startswith(f"{BAD / name}:{line}:") and f": {field}: " in problem and words in problem
        assert "Traceback" not in ran.output and not out.exists()


def test_bad_files_in_process(cli: Cli, tmp_path: Path) -> None:
    """The same corpus through the command in this process (fast): exit 2, one located line each."""
    for name, (line, field, _) in BAD_FILES.items():
        ran = cli("import", BAD / name, "-o", tmp_path / "robot.yaml")
        assert ran.exit_code == 2 and re.match(
            rf"{re.escape(str(BAD / name))}:{line}:\d+: {re.escape(field)}: ", ran.stderr
        )
    assert not (tmp_path / "robot.yaml").exists()


def test_import_writes_the_robot_file_with_its_source(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "panda.yaml"
    ran = cli("import", PANDA, *FINGERS, "-o", out)
    assert ran.exit_code == 0, ran.output
    header = out.read_text().splitlines()[0]
    sha = hashlib.sha256(PANDA.read_bytes()).hexdigest()
    assert (
        header
        == f"# spacectl import of {PANDA} (sha256 {sha}), locked at zero: panda_finger_joint1, panda_finger_joint2"
    )
    assert "1 arm [panda_joint1 (7)], 7 joints (13 DOFs with the base)" in ran.stdout
    # the file reads back to the model the URDF gives, array by array
    expected = description_from_tree(read_urdf(PANDA), lock=("panda_finger_joint1", "panda_finger_joint2"))
    assert load_robot(out).description == expected
    assert load_robot(out).description == load_robot(out).description
    ran = cli("validate", UR5)
    assert ran.exit_code == 0 and "tips shoulder_pan_joint" in ran.stdout


def test_import_warns_once_per_leniency(cli: Cli, tmp_path: Path) -> None:
    text = UR5.read_text()
    unlimited = re.sub(r"<limit[^>]*/>", "", text)
    (tmp_path / "ur5.urdf").write_text(unlimited)
    ran = cli.process("import", tmp_path / "ur5.urdf", "-o", tmp_path / "ur5.yaml")
    assert ran.exit_code == 0, ran.output
    (warning,) = [line for line in ran.stderr.splitlines() if line.startswith("warning:")]
    assert re.match(
        rf"warning: {re.escape(str(tmp_path / 'ur5.urdf'))}:\d+:\d+: joint\[shoulder_pan_joint\]\.limit:", warning
    )
    assert "without <limit>" in warning and "(and 5 more like it in this file)" in warning


def test_round_trip_through_spacectl_urdf(cli: Cli, tmp_path: Path) -> None:
    """An imported robot exported by `spacectl urdf` reads back (through the URDF reader) to the same dynamics."""
    for source, lock in ((UR5, ()), (PANDA, FINGERS)):
        yaml = tmp_path / f"{source.stem}.yaml"
        urdf = tmp_path / f"{source.stem}_again.urdf"
        assert cli("import", source, *lock, "-o", yaml).exit_code == 0
        assert cli("urdf", yaml, "-o", urdf).exit_code == 0
        first, again = load_robot(yaml), Robot(description_from_tree(read_urdf(urdf)))
        assert (again.kind, again.nv) == (first.kind, first.nv)
        rng = np.random.default_rng(1)
        for _ in range(5):
            quat = rng.normal(size=4)
            q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat), rng.uniform(-3, 3, first.nv - 6)])
            dq = rng.normal(size=first.nv)
            assert_close(again.mass_matrix(q), first.mass_matrix(q))
            assert_close(again.bias_forces(q, dq), first.bias_forces(q, dq))


SCENARIO = """\
name: ur5_free
robot: {robot}
initial:
  base: {{position: [0.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 0.0]}}
  joints_deg:
    shoulder_pan_joint: [0.0, -30.0, 60.0, 0.0, 30.0, 0.0]
trajectory:
  kind: quintic
  duration: 0.05
  base: hold
  goals:
    shoulder_pan_joint: {{joints_deg: [5.0, -25.0, 55.0, 5.0, 25.0, 5.0]}}
simulation: {{duration: 0.05, integrator: rk4, max_step: 0.001, max_error: 1.0}}
controllers:
  ctc:
    type: ctc
    period: 0.001
    kp: [84.0, 84.0, 84.0, 4.5, 14.7, 13.5, 13.5, 13.1, 3.3, 0.96, 1.0, 0.07]
    kd: [42.0, 42.0, 42.0, 2.3, 7.3, 6.8, 6.8, 6.5, 1.7, 0.48, 0.5, 0.034]
"""


@pytest.mark.slow
def test_a_scenario_on_a_urdf_robot_reruns_from_its_run_folder(cli: Cli, tmp_path: Path) -> None:
    """The stored scenario inlines the robot the URDF converts to: the run folder alone makes the run again,
    bit for bit, with no URDF file at hand."""
    robot = tmp_path / "vendor" / "ur5_robot.urdf"
    robot.parent.mkdir()
    shutil.copy(UR5, robot)
    scenario = tmp_path / "ur5_free.yaml"
    scenario.write_text(SCENARIO.format(robot="vendor/ur5_robot.urdf"))
    ran = cli.process("run", scenario, "--out", tmp_path / "runs")
    assert ran.exit_code == 0, ran.output
    stored = tmp_path / "runs" / "ur5_free" / "ctc"
    inline = load_yaml(stored / "scenario.yaml").data["robot"]
    assert inline == import_robot(robot).data
    shutil.rmtree(robot.parent)  # the URDF is gone: the run folder is enough
    again = tmp_path / "again"
    again.mkdir()
    shutil.copy(stored / "scenario.yaml", again / "scenario.yaml")
    ran = cli.process("run", again / "scenario.yaml", "--out", again / "runs")
    assert ran.exit_code == 0, ran.output
    import pyarrow.parquet as pq

    first = pq.read_table(stored / "timeseries.parquet")
    second = pq.read_table(again / "runs" / "ur5_free" / "ctc" / "timeseries.parquet")
    assert first.equals(second)


@pytest.mark.filterwarnings("ignore::spacectl.formats.file_tree.RobotFileWarning")
def test_a_joint_named_like_a_base_coordinate_is_located(tmp_path: Path) -> None:
    urdf = tmp_path / "bad_name.urdf"
    urdf.write_text(
        textwrap.dedent(
            """\
            <robot name="r">
              <link name="base"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
              <link name="l1"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
              <joint name="base_x" type="revolute">
                <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/>
              </joint>
            </robot>
            """
        )
    )
    from spacectl.files.errors import SpacectlFileError

    with pytest.raises(SpacectlFileError) as info:
        import_robot(urdf)
    (problem,) = info.value.problems
    assert (problem.path, problem.line, problem.field) == (str(urdf), 4, "joint[base_x].name")
    assert "named like a base coordinate" in problem.message
