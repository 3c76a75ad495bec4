"""URDF import against Pinocchio: H, C and forward dynamics of the robot spacectl imports from a vendored URDF
file equal Pinocchio's (free-flyer root) to 1e-9 relative at random states, joints matched by name; the
coordinate map is derived in tests/support/pinocchio_import.py."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from support.pinocchio_frames import assert_close
from support.pinocchio_import import PinImport

from spacectl.files.errors import SpacectlFileError
from spacectl.formats.tree_import import base_frame, description_from_tree
from spacectl.formats.urdf_read import read_urdf
from spacectl.model.robot import Robot

VENDOR = Path(__file__).resolve().parents[1] / "scenarios" / "robots" / "vendor"
UR5 = VENDOR / "ur_description" / "ur5_robot.urdf"
PANDA = VENDOR / "panda_description" / "panda.urdf"
BAXTER = VENDOR / "baxter_description" / "baxter.urdf"
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
BAXTER_MIMICS = ("l_gripper_r_finger_joint", "r_gripper_r_finger_joint")
N_STATES = 10

pytestmark = pytest.mark.filterwarnings("ignore::spacectl.formats.file_tree.RobotFileWarning")


def without_mimic(path: Path, tmp_path: Path) -> Path:
    """The file with its <mimic> elements removed: each gripper finger moves on its own (a branching arm)."""
    out = tmp_path / path.name
    out.write_text(re.sub(r"<mimic[^>]*/>", "", path.read_text()))
    return out


def imported(path: Path, lock: tuple[str, ...] = ()) -> tuple[Robot, PinImport]:
    tree = read_urdf(path)
    robot = Robot(description_from_tree(tree, lock=lock))
    link, T = base_frame(tree, lock=lock)
    assert link == tree.roots[0]
    return robot, PinImport(path, robot, T[:3, 3], lock)


def states(robot: Robot, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat), rng.uniform(-np.pi, np.pi, robot.nv - 6)])
        yield q, rng.normal(size=robot.nv), 10.0 * rng.normal(size=robot.nv)


CASES = {
    "ur5": (UR5, ()),
    "panda_fingers_locked": (PANDA, PANDA_FINGERS),
    "panda_branching_gripper": (PANDA, "no mimic"),
    "baxter_mimics_locked": (BAXTER, BAXTER_MIMICS),
}


@pytest.fixture(params=sorted(CASES))
def case(request, tmp_path) -> tuple[Robot, PinImport]:
    path, lock = CASES[request.param]
    if lock == "no mimic":
        return imported(without_mimic(path, tmp_path))
    return imported(path, lock)


def test_h_c_forward_dynamics_equal_pinocchios(case) -> None:
    robot, pin_import = case
    for q, dq, F in states(robot):
        H, C = pin_import.h_c(q, dq)
        assert_close(robot.mass_matrix(q), H)
        assert_close(robot.bias_forces(q, dq), C)
        assert_close(robot.forward_dynamics(q, dq, F), pin_import.forward_dynamics(q, dq, F))


def test_structure_of_the_imported_robots(tmp_path) -> None:
    """What the importer makes of each file: the arms (one per joint leaving the base), DOF names = joint
    names, tips at the tool frames, a branching gripper."""
    ur5 = description_from_tree(read_urdf(UR5))
    assert ur5.kind == "spatial" and ur5.arm_names == ("shoulder_pan_joint",)
    assert ur5.joint_names[-1] == "wrist_3_joint" and ur5.tip_names == ("shoulder_pan_joint",)
    tool0 = np.array([[1, 0, 0, 0], [0, 0, 1, 0.0823], [0, -1, 0, 0], [0, 0, 0, 1]])  # wrist_3_link -> tool0
    np.testing.assert_allclose(ur5.arms[0].tip, tool0, atol=1e-11)
    panda = description_from_tree(read_urdf(without_mimic(PANDA, tmp_path)))
    (arm,) = panda.arms
    assert arm.parents == (-1, 0, 1, 2, 3, 4, 5, 6, 6)  # both fingers hang from the hand (on link 7)
    assert [link.joint for link in arm.links[-2:]] == ["prismatic", "prismatic"]
    assert arm.tip_names == ("panda_leftfinger", "panda_rightfinger")
    locked = description_from_tree(read_urdf(PANDA), lock=PANDA_FINGERS)
    np.testing.assert_allclose(locked.arms[0].tip[:3, 3], [0, 0, 0.107 + 0.1034], atol=1e-12)  # panda_hand_tcp
    baxter = description_from_tree(read_urdf(BAXTER), lock=BAXTER_MIMICS)
    assert baxter.arm_names == ("head_pan", "left_s0", "right_s0") and len(baxter.joint_names) == 17


def test_panda_with_its_mimic_refused() -> None:
    with pytest.raises(SpacectlFileError) as info:
        description_from_tree(read_urdf(PANDA))
    (problem,) = info.value.problems
    assert (problem.line, problem.field) == (342, "joint[panda_finger_joint2].mimic")
    assert "mimic joints are not supported; lock it with --lock panda_finger_joint2" in problem.message


def test_a_lock_naming_no_joint_refused() -> None:
    with pytest.raises(SpacectlFileError, match="lock: no joint named 'gripper'"):
        description_from_tree(read_urdf(UR5), lock=("gripper",))
