"""The robot file's kinematic trees: links named and hung from earlier links, placed by origins, named tips;
every problem located (``spacectl validate``, exit 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli

from spacectl import load_robot
from spacectl.formats.robot_yaml import dh_step, load_robot_file
from spacectl.model.description import rot_rpy

DATA = Path(__file__).parent / "data" / "robots"

TREE = """\
name: tree
base:
  kind: spatial
  mass: 100.0
  inertia: {xx: 10.0, yy: 10.0, zz: 10.0}
arms:
  hand:
    links:
      - {name: palm, origin: {xyz: [0.0, 0.0, 0.1]}, mass: 2.0, inertia: {xx: 0.1, yy: 0.1, zz: 0.1}}
      - {name: left, parent: palm, origin: {xyz: [0.05, 0.0, 0.1]}, mass: 0.5, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}}
      - {name: right, parent: palm, origin: {xyz: [-0.05, 0.0, 0.1]}, mass: 0.5, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}}
    tips:
      left_tip: {link: left, origin: {xyz: [0.0, 0.0, 0.05]}}
      right_tip: {link: right}
  other:
    links:
      - {a: 0.5, mass: 5.0, inertia: {xx: 0.5, yy: 0.5, zz: 0.5}}
"""  # noqa: E501


def test_a_tree_file_loads_as_its_tree(tmp_path):
    path = tmp_path / "tree.yaml"
    path.write_text(TREE)
    robot = load_robot(path)
    assert robot.model.parent.tolist() == [-1, 0, 1, 1, 0]
    assert robot.dof_names[6:] == ("palm", "left", "right", "other_j1")
    assert robot.tip_names == ("left_tip", "right_tip", "other")
    assert robot.model.tip_body.tolist() == [2, 3, 4]
    np.testing.assert_array_equal(robot.model.tip_p[0], [0.0, 0.0, 0.05])


def test_the_branched_file_places_each_frame_as_written():
    spec = load_robot_file(DATA / "branched_spatial.yaml")
    hand = load_robot(DATA / "branched_spatial.yaml").description.arm("hand")
    assert hand.parents == (-1, 0, 1, 2, 2)
    np.testing.assert_array_equal(hand.mount[:3, :3], rot_rpy(0.3, -0.2, 0.5))
    np.testing.assert_array_equal(hand.links[1].placement[:3, :3], rot_rpy(*np.radians([0.0, 30.0, 10.0])))
    np.testing.assert_array_equal(hand.links[2].placement[:3, :3], spec.arms["hand"].links[2].origin.matrix)
    np.testing.assert_allclose(hand.links[1].axis, np.array([1.0, 0.0, 1.0]) / np.sqrt(2.0), rtol=1e-15)
    assert [t.link for t in hand.tips] == [3, 4]


def test_an_origin_without_rotation_is_the_dh_step_of_a_translation(tmp_path):
    """``origin: {xyz: [0, 0, d]}`` and ``d`` place a frame identically."""
    spec = load_robot_file(DATA / "branched_spatial.yaml")
    link = spec.arms["hand"].links[0]
    np.testing.assert_array_equal(dh_step(link), dh_step(link.model_copy(update={"origin": None, "d": 0.1})))


PLANAR = [("kind: spatial\n", "kind: planar\n")]

# (edits, then the problems as 'line:column: field: message')
TREE_CASES = [
    pytest.param(
        [("parent: palm, origin: {xyz: [0.05", "parent: palmm, origin: {xyz: [0.05")],
        ["10:30: arms.hand.links.1.parent: no link 'palmm' in arm 'hand' (a parent is an earlier link's name: "
         "mount, palm)"],
        id="unknown parent",
    ),
    pytest.param(
        [("{name: palm, origin", "{name: palm, parent: left, origin")],
        ["9:30: arms.hand.links.0.parent: link 'left' is not listed before this one (links are listed parents "
         "first)"],
        id="parent listed later",
    ),
    pytest.param(
        [("{name: right, parent", "{name: left, parent"), ("right_tip: {link: right}", "right_tip: {link: left}")],
        ["11:16: arms.hand.links.2.name: joint name 'left' is given twice in the robot (first at "
         "arms.hand.links.1.name)"],
        id="duplicate joint name",
    ),
    pytest.param(
        [("  other:\n    links:\n      - {a: 0.5", "  other:\n    links:\n      - {name: palm, a: 0.5")],
        ["17:16: arms.other.links.0.name: joint name 'palm' is given twice in the robot (first at "
         "arms.hand.links.0.name)"],
        id="duplicate joint name across arms",
    ),
    pytest.param(
        [("{name: palm, origin: {xyz: [0.0, 0.0, 0.1]}", "{name: palm, a: 0.2, origin: {xyz: [0.0, 0.0, 0.1]}")],
        ["9:38: arms.hand.links.0.origin: give the DH fields or an origin, not both (also given: a)"],
        id="dh and origin",
    ),
    pytest.param(
        [("right_tip: {link: right}", "right_tip: {link: thumb}")],
        ["14:25: arms.hand.tips.right_tip.link: no link 'thumb' in arm 'hand' (links: palm, left, right)"],
        id="tip on an unknown link",
    ),
    pytest.param(
        [("right_tip: {link: right}", "other: {link: right}")],
        ["14:14: arms.hand.tips.other: a tip may not be named after another arm ('other': its name is its tip's)"],
        id="tip named after another arm",
    ),
    pytest.param(
        [("    tips:\n", "    tip: {d: 0.1}\n    tips:\n")],
        ["14:7: arms.hand.tips: give tip (one end effector) or tips (named ones), not both"],
        id="tip and tips",
    ),
    pytest.param(
        [("origin: {xyz: [0.05, 0.0, 0.1]}", "origin: {xyz: [0.05, 0.0, 0.1], rpy: [0, 0, 1], rpy_deg: [0, 0, 1]}")],
        ["10:44: arms.hand.links.1.origin: give one rotation, not rpy and rpy_deg"],
        id="two rotations",
    ),
    pytest.param(
        [("origin: {xyz: [0.05, 0.0, 0.1]}",
          "origin: {xyz: [0.05, 0.0, 0.1], matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}")],
        ["10:44: arms.hand.links.1.origin: matrix is not a rotation (|R R^T - 1| = 3, det 2)"],
        id="matrix not a rotation",
    ),
    pytest.param(
        [("{name: left, parent: palm", "{name: base_z, parent: palm"), ("{link: left,", "{link: base_z,")],
        ["10:16: arms.hand.links.1.name: 'base_z' names a base coordinate; a joint may not"],
        id="joint named like the base",
    ),
    pytest.param(
        [("{name: left, parent: palm", "{name: mount, parent: palm"), ("{link: left,", "{link: mount,")],
        ["10:16: arms.hand.links.1.name: 'mount' names an arm's mount frame (a parent), not a link"],
        id="link named mount",
    ),
    pytest.param(
        [("{name: left, parent: palm", "{name: le.ft, parent: palm")],
        ["10:16: arms.hand.links.1.name: must match the pattern '^[A-Za-z_][A-Za-z0-9_-]*$' (got 'le.ft')"],
        id="joint name with a dot",
    ),
    pytest.param(
        [("mass: 0.5, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}}\n      - {name: right",
          "mass: 0.0, inertia: {zz: 0.0}}\n      - {name: right")],
        ["10:75: arms.hand.links.1.mass: must be greater than 0 on a link nothing hangs from (only a link between "
         "two joints may be massless)"],
        id="massless leaf",
    ),
    pytest.param(
        [*PLANAR, ("origin: {xyz: [0.05, 0.0, 0.1]}", "origin: {xyz: [0.05, 0.0, 0.1], rpy: [0.1, 0.0, 0.0]}")],
        ["10:44: arms.hand.links.1.origin: a planar robot's frames may only rotate about z (or turn over about x "
         "or y by 180 deg)"],
        id="planar origin that tilts",
    ),
    pytest.param(
        [*PLANAR, ("  other:\n", "  other:\n    mount: {origin: {rpy: [0.0, 0.5, 0.0]}}\n")],
        ["16:21: arms.other.mount.origin: a planar robot's arm mount may only rotate about z"],
        id="planar mount origin that tilts",
    ),
    pytest.param(
        [*PLANAR, ("right_tip: {link: right}", "right_tip: {link: right, origin: {rpy_deg: [0.0, 90.0, 0.0]}}")],
        ["14:40: arms.hand.tips.right_tip.origin: a planar robot's frames may only rotate about z (or turn over "
         "about x or y by 180 deg)"],
        id="planar tip that tilts",
    ),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("edits", "expected"), TREE_CASES)
def test_tree_problems_are_located(cli: Cli, tmp_path: Path, edits, expected) -> None:
    text = TREE
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    result = cli("validate", path)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and result.stdout == ""
    assert result.stderr.splitlines() == [f"{path}:{e}" for e in expected]


@pytest.mark.parametrize(
    "edit",
    [("origin: {xyz: [0.05, 0.0, 0.1]}", "origin: {xyz: [0.05, 0.0, 0.1], rpy_deg: [180.0, 0.0, 30.0]}"),
     ("{name: palm, origin: {xyz: [0.0, 0.0, 0.1]}, mass: 2.0, inertia: {xx: 0.1, yy: 0.1, zz: 0.1}}",
      "{name: palm, origin: {xyz: [0.0, 0.0, 0.1]}, mass: 0.0, inertia: {zz: 0.0}}")],
    ids=["planar frame turned over", "massless link with children"],
)  # fmt: skip
def test_tree_files_that_are_sound(tmp_path: Path, edit) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text(TREE.replace(*PLANAR[0]).replace(*edit))
    load_robot_file(path)


@pytest.mark.slow
def test_a_scenario_on_a_branched_robot_runs_and_shows(cli: Cli, tmp_path: Path) -> None:
    """tests/data/branched_hold.yaml: a payload on a named tip, DOFs named by the robot file, a prismatic
    finger compared in m; its fully written-out document (``show --defaults``) validates on its own."""
    scenario = DATA.parent / "branched_hold.yaml"
    full = tmp_path / "full.yaml"
    assert cli("show", "--defaults", scenario, "-o", full).exit_code == 0
    shown = cli("validate", full)
    assert shown.exit_code == 0, shown.output
    ran = cli.process("run", scenario, "--out", tmp_path / "store", "--quiet")
    assert ran.exit_code == 0, ran.output
    compared = cli("compare", tmp_path / "store", "--format", "markdown")
    assert compared.exit_code == 0, compared.output
    header = next(line for line in compared.stdout.splitlines() if line.startswith("| scenario"))
    assert "finger_right [m]" in header and "finger_left [rad]" in header and "probe_j2 [m]" in header


@pytest.mark.slow
def test_a_sweep_on_a_branched_robot_names_its_prismatic_dofs(cli: Cli, tmp_path: Path) -> None:
    """A sweep of a payload on a named tip; its summary names the DOFs that are lengths (the box plots'
    groups in m)."""
    from spacectl.store.sweep_summary import summary_frame

    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"name: tiny_tree\nscenario: {DATA.parent / 'branched_hold.yaml'}\ncontrollers: [ctc]\nsamples: 2\n"
        "seed: 3\ndraws:\n  payload.left_tip.plant.mass: {uniform: [0.1, 0.3]}\n"
    )
    result = cli.process("sweep", sweep, "--out", tmp_path / "out", "-q")
    assert result.exit_code == 0, result.output
    frame = summary_frame(tmp_path / "out" / "tiny_tree")
    assert frame["status"].tolist() == ["ok", "ok"]
    assert frame.attrs["prismatic"] == ["finger_right", "probe_j2"]
