"""End-effector goals through the real command line: a goal that cannot be reached is explained before any run
(`spacectl validate`, `spacectl run`: exit 2, one located line per goal, nothing written), with the joints of
its path, the task coordinates it asks for, the closest pose found and the alternatives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.refusals import refused

from spacectl import load_scenario

REPO = Path(__file__).resolve().parents[1]
ROBOT = REPO / "scenarios" / "robots" / "spatial_three_arm.yaml"

# The shipped spatial capture's goals on the 7-, 6- and 4-joint arms (lines 11, 12 and 13).
SCENARIO = f"""\
name: goals
robot: {ROBOT}
initial:
  joints_deg:
    left: [0.0, -30.0, 0.0, 60.0, 0.0, 40.0, 0.0]
    right: [0.0, -20.0, 40.0, 0.0, 30.0, 0.0]
    short: [0.0, 30.0, -60.0, 30.0]
trajectory:
  duration: 1.0
  goals:
    left: {{tip: [1.59489, 0.79927, -0.01053], rpy_deg: [146.8773, 21.3745, 165.5393]}}
    right: {{tip: [1.08741, -0.27862, -0.27034], rpy_deg: [164.6474, 38.2752, -1.4098]}}
    short: {{tip: [0.74978, 0.525, 0.86707]}}
simulation: {{duration: 0.01}}
controllers:
  ctc: {{type: ctc, period: 0.001, kp: 100.0, kd: 20.0}}
"""

# A spatial base with one arm of two joints (line 16: its goal, a point in space).
TWO_JOINTS = """\
name: two_joints
robot:
  name: two_joints
  base: {kind: spatial, mass: 100.0, inertia: {xx: 10.0, yy: 10.0, zz: 10.0}}
  arms:
    two:
      mount: {position: [0.5, 0.0, 0.0], rpy_deg: [0.0, 90.0, 0.0]}
      links:
        - {alpha_deg: 0, a: 0.0, d: 0.1, mass: 2.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}}
        - {alpha_deg: 90, a: 0.0, d: 0.0, mass: 2.0, inertia: {xx: 0.01, yy: 0.02, zz: 0.02}}
      tip: {a: 0.5}
initial: {joints_deg: {two: [0.0, 30.0]}}
trajectory:
  duration: 1.0
  goals:
    two: {tip: [0.9, 0.2, 0.3]}
simulation: {duration: 0.01}
controllers:
  ctc: {type: ctc, period: 0.001, kp: 100.0, kd: 20.0}
"""


def scenario(tmp_path: Path, old: str = "", new: str = "", text: str = SCENARIO) -> Path:
    assert old in text
    path = tmp_path / "goals.yaml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def problems(cli: Cli, path: Path) -> list[str]:
    result = cli("validate", path)
    assert result.exit_code == 2, result.output
    assert result.stdout == "" and "Traceback" not in result.output
    return result.stderr.splitlines()


def test_the_shipped_goals_validate(cli: Cli, tmp_path: Path) -> None:
    path = scenario(tmp_path)
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{path}: ok\n"


def test_a_point_in_space_on_two_joints_is_refused_by_run_without_a_run(cli: Cli, tmp_path: Path) -> None:
    """The issue's case: a 3-D tip goal on a 2-joint arm, said up front by `spacectl run` in a process of its
    own; the store is not made."""
    path = scenario(tmp_path, text=TWO_JOINTS)
    out = tmp_path / "runs"
    problem = refused(cli.process("run", path, "--out", out), path, out)
    assert problem.text == (
        f"{path}:16:10: trajectory.goals.two: the path to two has 2 free joints (two_j1, two_j2) and the goal asks "
        "for 3 task coordinates (a position in space): 2 joints cannot reach an arbitrary point in space; give "
        "joints_deg"
    )


def test_a_pose_on_four_joints_is_refused_with_the_position_only_alternative(cli: Cli, tmp_path: Path) -> None:
    path = scenario(
        tmp_path, "short: {tip: [0.74978, 0.525, 0.86707]}", "short: {tip: [0.7, 0.5, 0.9], rpy_deg: [0, 0, 0]}"
    )
    assert problems(cli, path) == [
        f"{path}:13:12: trajectory.goals.short: the path to short has 4 free joints (short_j1, short_j2, short_j3, "
        "short_j4) and the goal asks for 6 task coordinates (a position and an orientation): 4 joints cannot reach "
        "an arbitrary pose in space; give a position-only goal (leave out rpy_deg) or joints_deg"
    ]


def test_an_unreachable_pose_says_the_closest_pose_found(cli: Cli, tmp_path: Path) -> None:
    """A pose 4 m out on the 7-joint arm and a point 4 m above the 4-joint one: each located at its goal, with
    the closest pose the solver found (the arm stretched toward it)."""
    path = scenario(tmp_path, "tip: [1.59489, 0.79927, -0.01053]", "tip: [5.0, 0.8, 0.0]")
    path = scenario(
        tmp_path, "short: {tip: [0.74978, 0.525, 0.86707]}", "short: {tip: [0.0, 0.0, 4.0]}", text=path.read_text()
    )
    left, short = problems(cli, path)
    prefix = f"{path}:11:11: trajectory.goals.left: not reached: the closest pose found is "
    assert left.startswith(prefix)
    position, rest = left.removeprefix(prefix).split(" m from the goal's position and ", 1)
    assert 4.0 - 1.7 < float(position) < 4.0  # the arm reaches less than 1.7 m from its mount
    angle, rest = rest.split(" deg from its attitude ", 1)
    assert 0.0 <= float(angle) <= 180.0
    assert rest == (
        "(left: 7 joints on its path, 6 task coordinates); give a position-only goal (leave out rpy_deg) or "
        "joints_deg instead"
    )
    prefix = f"{path}:13:12: trajectory.goals.short: not reached: the closest pose found is "
    assert short.startswith(prefix)
    position, rest = short.removeprefix(prefix).split(" m from the goal's position ", 1)
    assert float(position) == pytest.approx(4.0 - 0.6 - 1.2, abs=1e-3)  # stretched up: mounted at z = 0.6, 1.2 m long
    assert rest == "(short: 4 joints on its path, 3 task coordinates); give joints_deg instead"


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "tip: [1.59489, 0.79927, -0.01053]",
            "tip: [1.59489, 0.79927]",
            "11:17: trajectory.goals.left.tip: a spatial robot's end effector needs [x, y, z]",
        ),
        (
            "rpy_deg: [146.8773, 21.3745, 165.5393]",
            "attitude_deg: 30.0",
            "11:61: trajectory.goals.left.attitude_deg: a spatial robot's end-effector attitude is rpy_deg",
        ),
        (
            "short: {tip: [0.74978, 0.525, 0.86707]}",
            "short: {joints_deg: [10.0, 20.0, 30.0]}",
            "13:25: trajectory.goals.short.joints_deg: 'short' has 4 joints (short_j1, short_j2, short_j3, "
            "short_j4), got 3",
        ),
        (
            "short: {tip: [0.74978, 0.525, 0.86707]}",
            "gripper: {tip: [0.74978, 0.525, 0.86707]}",
            "13:14: trajectory.goals.gripper: robot 'spatial_three_arm' has no end effector 'gripper' (end "
            "effectors: left, right, short)",
        ),
    ],
)
def test_goal_fields_checked_against_the_robot(cli: Cli, tmp_path: Path, old: str, new: str, expected: str) -> None:
    path = scenario(tmp_path, old, new)
    assert problems(cli, path) == [f"{path}:{expected}"]


def test_joint_goals_and_tip_goals_together(cli: Cli, tmp_path: Path) -> None:
    """joints_deg for one arm beside pose goals for the others."""
    path = scenario(
        tmp_path, "short: {tip: [0.74978, 0.525, 0.86707]}", "short: {joints_deg: [10.0, 20.0, 30.0, 40.0]}"
    )
    result = cli("validate", path)
    assert result.exit_code == 0, result.output


# A torso (waist) carrying two arms, one tip on each (the robot file's kinematic trees, issue 18): the goals'
# paths share the waist (lines 27 and 28: the goals).
TORSO = """\
name: torso
robot:
  name: torso
  base: {kind: spatial, mass: 100.0, inertia: {xx: 10.0, yy: 10.0, zz: 10.0}}
  arms:
    body:
      mount: {position: [0.0, 0.0, 0.5]}
      links:
        - {name: waist, origin: {xyz: [0.0, 0.0, 0.2]}, mass: 5.0, inertia: {xx: 0.1, yy: 0.1, zz: 0.1}}
        - {name: l1, parent: waist, origin: {xyz: [0.3, 0.0, 0.2]}, joint: {axis: [0.0, 1.0, 0.0]},
           mass: 2.0, inertia: {xx: 0.02, yy: 0.02, zz: 0.01}}
        - {name: l2, origin: {xyz: [0.0, 0.0, 0.3]}, joint: {axis: [0.0, 1.0, 0.0]},
           mass: 1.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.005}}
        - {name: r1, parent: waist, origin: {xyz: [-0.3, 0.0, 0.2]}, joint: {axis: [0.0, 1.0, 0.0]},
           mass: 2.0, inertia: {xx: 0.02, yy: 0.02, zz: 0.01}}
        - {name: r2, origin: {xyz: [0.0, 0.0, 0.3]}, joint: {axis: [0.0, 1.0, 0.0]},
           mass: 1.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.005}}
        - {name: r3, origin: {xyz: [0.0, 0.0, 0.3]}, joint: {axis: [1.0, 0.0, 0.0]},
           mass: 0.5, inertia: {xx: 0.005, yy: 0.005, zz: 0.002}}
      tips:
        left_hand: {link: l2, origin: {xyz: [0.0, 0.0, 0.2]}}
        right_hand: {link: r3, origin: {xyz: [0.0, 0.0, 0.2]}}
initial: {joints_deg: {body: [0.0, 10.0, 20.0, -10.0, 20.0, 30.0]}}
trajectory:
  duration: 1.0
  goals:
    left_hand: {joints_deg: [10.0, 20.0, 30.0]}
    right_hand: {tip: [0.08196834, -0.05500604, 1.54388305]}
simulation: {duration: 0.01}
controllers:
  ctc: {type: ctc, period: 0.001, kp: 100.0, kd: 20.0}
"""


@pytest.fixture
def torso(tmp_path: Path) -> Path:
    from spacectl.model import description

    if not hasattr(description, "TipDescription"):
        pytest.skip("needs the kinematic-tree robot file (links with name, parent, origin; tips)")
    return scenario(tmp_path, text=TORSO)


def test_a_joint_goal_holds_the_joints_a_tip_goal_shares(torso: Path) -> None:
    """left_hand's joints_deg sets the waist; right_hand's position goal moves only r1, r2, r3 to reach it."""
    sc = load_scenario(torso)
    dofs = sc.robot.dof_names
    q_goal = sc.reference.q_goal
    shift = sc.robot.nq - sc.robot.nv
    angles = {name: np.degrees(q_goal[i + shift]) for i, name in enumerate(dofs) if i >= sc.robot.n_base}
    assert [angles[j] for j in ("waist", "l1", "l2")] == pytest.approx([10.0, 20.0, 30.0], abs=1e-12)
    _, p = sc.robot.forward_kinematics(q_goal).tip("right_hand")
    np.testing.assert_allclose(p, [0.08196834, -0.05500604, 1.54388305], atol=1e-10)


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "left_hand: {joints_deg: [10.0, 20.0, 30.0]}",
            "body: {joints_deg: [15.0, 20.0, 30.0, 0.0, 0.0, 0.0]}\n    left_hand: {joints_deg: [10.0, 20.0, 30.0]}",
            "28:29: trajectory.goals.left_hand.joints_deg: joint waist is set by the goal of body too, to another "
            "angle",
        ),
        (
            "left_hand: {joints_deg: [10.0, 20.0, 30.0]}",
            "body: {joints_deg: [15.0, 20.0, 30.0, 0.0, 0.0, 0.0]}",
            "28:17: trajectory.goals.right_hand: the path to right_hand has 0 free joints (none; 4 more set by "
            "joints_deg) and the goal asks for 3 task coordinates (a position in space): 0 joints cannot reach an "
            "arbitrary point in space; give joints_deg",
        ),
    ],
)
def test_joint_goals_on_shared_joints(cli: Cli, torso: Path, old: str, new: str, expected: str) -> None:
    path = scenario(torso.parent, old, new, text=TORSO)
    assert problems(cli, path) == [f"{path}:{expected}"]
