"""URDF files through the command line and the loaders: `spacectl import` and `validate`, a scenario whose robot
is a URDF file (inlined, re-runnable from its run folder alone), the round trip through `spacectl urdf`, and a
corpus of bad files (tests/data/robots/bad/*.urdf), each refused with one located line, exit 2, nothing
written."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.pinocchio_frames import assert_close
from support.refusals import refused

from spacectl import load_robot
from spacectl.files.errors import Problem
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
        problem = refused(cli.process(*args), BAD / name, out)
        assert (problem.line, problem.field) == (line, field) and words in problem.message, problem


def test_bad_files_in_process(cli: Cli, tmp_path: Path) -> None:
    """The same corpus through the command in this process (fast): exit 2, one located line each."""
    for name, (line, field, _) in BAD_FILES.items():
        problem = refused(cli("import", BAD / name, "-o", tmp_path / "robot.yaml"), BAD / name, tmp_path / "robot.yaml")
        assert (problem.line, problem.field) == (line, field), problem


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
    branching = tmp_path / "panda_fingers.urdf"  # the Panda's mimic removed: two prismatic fingers on the hand
    branching.write_text(re.sub(r"<mimic[^>]*/>", "", PANDA.read_text()))
    baxter = ("--lock", "l_gripper_r_finger_joint", "--lock", "r_gripper_r_finger_joint")
    for source, lock in (
        (UR5, ()),
        (PANDA, FINGERS),
        (branching, ()),
        (VENDOR / "baxter_description" / "baxter.urdf", baxter),
    ):
        yaml = tmp_path / f"{source.stem}.yaml"
        urdf = tmp_path / f"{source.stem}_again.urdf"
        assert cli("import", source, *lock, "-o", yaml).exit_code == 0
        assert cli("urdf", yaml, "-o", urdf).exit_code == 0
        first, again = load_robot(yaml), Robot(description_from_tree(read_urdf(urdf)))
        assert (again.kind, again.dof_names, len(again.tip_names)) == (
            first.kind,
            first.dof_names,
            len(first.tip_names),
        )
        assert_same_dynamics(again, first)


def assert_same_dynamics(actual: Robot, expected: Robot, seed: int = 1) -> None:
    """H and C of two robots agree at random states (DOFs in the same order)."""
    rng = np.random.default_rng(seed)
    for _ in range(5):
        attitude = rng.uniform(-3, 3) if expected.kind == "planar" else rng.normal(size=4)
        joints = {arm: rng.uniform(-3, 3, len(expected.description.arm(arm).links)) for arm in expected.arm_names}
        q, dq = expected.configuration(rng.normal(size=3), attitude, joints), rng.normal(size=expected.nv)
        assert_close(actual.mass_matrix(q), expected.mass_matrix(q))
        assert_close(actual.bias_forces(q, dq), expected.bias_forces(q, dq))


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


COMPOSED = """\
name: two_arms
base:
  kind: spatial
  mass: 500.0
  inertia: {{xx: 80.0, yy: 70.0, zz: 60.0, xy: 1.0}}
arms:
  ur5:
    file: {ur5}
    mount: {{position: [0.6, 0.3, 0.5], rpy_deg: [10.0, -20.0, 30.0]}}
  panda:
    file: {panda}
    lock: [panda_finger_joint1, panda_finger_joint2]
    mount: {{position: [0.6, -0.3, 0.5]}}
"""


def _satellite_urdf(tmp_path: Path) -> Path:
    """The UR5 and the Panda fixed to one satellite link, as one URDF file: what the composed robot file says."""
    from spacectl.formats.urdf import urdf_rpy
    from spacectl.model.description import rot_rpy

    def body(path: Path, prefix: str) -> str:
        text = path.read_text().split("?>", 1)[1]
        text = re.sub(r"<robot [^>]*>|</robot>", "", text)
        return re.sub(r' (link|name)="([^"]+)"', lambda m: f' {m.group(1)}="{prefix}{m.group(2)}"', text)

    rpy = " ".join(repr(float(x)) for x in urdf_rpy(rot_rpy(*np.radians([10.0, -20.0, 30.0]))))
    text = f"""<robot name="sat">
      <link name="sat"><inertial><mass value="500"/>
        <inertia ixx="80" iyy="70" izz="60" ixy="1" ixz="0" iyz="0"/></inertial></link>
      <joint name="m1" type="fixed"><parent link="sat"/><child link="u_world"/>
        <origin xyz="0.6 0.3 0.5" rpy="{rpy}"/></joint>
      <joint name="m2" type="fixed"><parent link="sat"/><child link="p_panda_link0"/>
        <origin xyz="0.6 -0.3 0.5"/></joint>
      {body(UR5, "u_")}{body(PANDA, "p_")}
    </robot>"""
    out = tmp_path / "satellite.urdf"
    out.write_text(text)
    return out


@pytest.mark.filterwarnings("ignore::spacectl.formats.file_tree.RobotFileWarning")
def test_arms_composed_from_files_onto_a_base(tmp_path: Path) -> None:
    """A robot file whose arms come from URDF files is the robot the same bodies make in one URDF file: the
    root links join the base, the base frame moves to the combined CoM, the DOFs are prefixed by the key."""
    robot_file = tmp_path / "two_arms.yaml"
    robot_file.write_text(COMPOSED.format(ur5=os.path.relpath(UR5, tmp_path), panda=os.path.relpath(PANDA, tmp_path)))
    composed = load_robot(robot_file)
    assert composed.dof_names[6:9] == ("ur5_shoulder_pan_joint", "ur5_shoulder_lift_joint", "ur5_elbow_joint")
    assert composed.dof_names[12] == "panda_joint1" and composed.tip_names == ("ur5", "panda")
    lock = ("p_panda_finger_joint1", "p_panda_finger_joint2")
    one = Robot(description_from_tree(read_urdf(_satellite_urdf(tmp_path)), lock=lock))
    assert composed.description.base.mass == pytest.approx(one.description.base.mass, rel=1e-15)
    assert_same_dynamics(composed, one, seed=2)


@pytest.mark.parametrize(
    ("old", "new", "where", "words"),
    [
        ("panda_finger_joint2]", "panda_finger_joint3]", "two_arms.yaml:12:11: arms.panda.lock", "no joint named"),
        ("ur5_robot.urdf", "ur5_gone.urdf", "two_arms.yaml:8:11: arms.ur5.file", "no such file"),
        ("lock: [", "lokc: [", "two_arms.yaml:12:5: arms.panda.lokc", "unknown field"),
        ("kind: spatial", "kind: planar", "ur5_robot.urdf:83:3: arms.ur5.links.1.joint.axis", "turn about z"),
    ],
)
def test_composed_arms_problems_located(cli: Cli, tmp_path: Path, old: str, new: str, where: str, words: str) -> None:
    robot_file = tmp_path / "two_arms.yaml"
    robot_file.write_text(COMPOSED.format(ur5=UR5, panda=PANDA).replace(old, new))
    ran = cli("validate", robot_file)
    assert ran.exit_code == 2
    assert any(f"{where}:" in line and words in line for line in ran.stderr.splitlines()), ran.stderr


@pytest.mark.parametrize("name", ["paper_dual_arm", "spatial_three_arm"])
def test_shipped_robots_read_back_from_their_urdf_export(tmp_path: Path, name: str) -> None:
    """`spacectl urdf` of a shipped robot reads back to the same dynamics: the planar base through its prismatic
    x, prismatic y, revolute z chain of massless links, the spatial one through its floating joint."""
    from spacectl.formats.urdf import robot_to_urdf

    robot = load_robot(REPO / "scenarios" / "robots" / f"{name}.yaml")
    path = tmp_path / f"{name}.urdf"
    path.write_text(robot_to_urdf(robot.description))
    again = Robot(description_from_tree(read_urdf(path)))
    assert (again.kind, again.nv, again.description.base) == (robot.kind, robot.nv, robot.description.base)
    assert_same_dynamics(again, robot, seed=0)


def test_a_joint_name_made_a_dof_name_is_warned(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from spacectl.formats import tree_import

    warned: list[Problem] = []
    monkeypatch.setattr(tree_import, "warn_leniency", warned.append)  # the warning itself, not the global filters
    urdf = tmp_path / "ur5.urdf"
    urdf.write_text(UR5.read_text().replace('"shoulder_pan_joint"', '"arm/shoulder pan"'))
    robot = description_from_tree(read_urdf(urdf))
    assert robot.arm_names == ("arm_shoulder_pan",) and robot.joint_names[0] == "arm_shoulder_pan"
    (problem,) = warned
    assert (problem.path, problem.line, problem.field) == (str(urdf), 58, "joint[arm/shoulder pan].name")
    assert problem.message.startswith("the DOF is named 'arm_shoulder_pan'")


def test_a_planar_joint_makes_a_planar_base(tmp_path: Path) -> None:
    """A URDF ``planar`` joint (normal 0 0 1) from a massless root: the same planar robot as the slider chain."""
    import xml.etree.ElementTree as ET

    from spacectl.formats.urdf import robot_to_urdf

    robot = load_robot(REPO / "scenarios" / "robots" / "paper_dual_arm.yaml")
    root = ET.fromstring(robot_to_urdf(robot.description))
    for element in list(root):
        if element.get("name") in ("base_x", "base_y", "base_yaw", "base_x_link", "base_y_link"):
            root.remove(element)
    planar = ET.SubElement(root, "joint", name="base_plane", type="planar")
    ET.SubElement(planar, "parent", link="world")
    ET.SubElement(planar, "child", link="base")
    ET.SubElement(planar, "axis", xyz="0 0 1")
    path = tmp_path / "planar.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"))
    again = Robot(description_from_tree(read_urdf(path)))
    assert (again.kind, again.nv, again.description.base) == ("planar", robot.nv, robot.description.base)
    assert_same_dynamics(again, robot)
