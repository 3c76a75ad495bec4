"""robot_document: any robot description as a robot file that reads back to the same Model, bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.robots import ROBOTS
from support.trees import gripper, random_tree

from spacectl import load_robot
from spacectl.files.yamlio import dump_yaml, parse_yaml
from spacectl.formats.robot_document import origin_document, robot_document
from spacectl.formats.robot_yaml import robot_description, robot_from_located
from spacectl.model.description import RobotDescription, rot_rpy
from spacectl.model.tree import pack

DATA = Path(__file__).parent / "data" / "robots"


def read_back(description: RobotDescription) -> RobotDescription:
    """The description, written as a robot file's YAML text and read through the production reader."""
    text = dump_yaml(robot_document(description))
    return robot_description(robot_from_located(parse_yaml(text, "robot.yaml"), "robot.yaml"))


def assert_same_model(a: RobotDescription, b: RobotDescription) -> None:
    ma, mb = pack(a), pack(b)
    for field in ma._fields:
        x, y = np.asarray(getattr(ma, field)), np.asarray(getattr(mb, field))
        assert x.dtype == y.dtype and x.shape == y.shape, field
        assert x.tobytes() == y.tobytes(), field


@pytest.mark.parametrize("seed", range(12))
def test_random_trees_read_back_bit_for_bit(seed):
    d = random_tree(np.random.default_rng(seed), arms=1 + seed % 3, links=2 + seed % 6)
    back = read_back(d)
    assert_same_model(d, back)
    assert back.joint_names == d.joint_names and back.tip_names == d.tip_names


@pytest.mark.parametrize("path", [*sorted(ROBOTS.glob("*.yaml")), *sorted(DATA.glob("*.yaml"))], ids=lambda p: p.name)
def test_robot_files_read_back_bit_for_bit(path):
    d = load_robot(path).description
    assert_same_model(d, read_back(d))


def test_the_old_forms_are_kept_where_they_are_the_defaults():
    """A sole tip named after its arm is ``tip``; default names, parents and DH joints are left out."""
    doc = robot_document(gripper())
    other = doc["arms"]["other"]
    assert set(other) == {"mount", "links", "tip"} or set(other) == {"links", "tip"}
    assert all(set(link) == {"origin", "mass", "inertia", "com"} for link in other["links"])
    hand = doc["arms"]["hand"]
    assert [link.get("parent") for link in hand["links"]] == [None, None, None, "elbow"]
    assert hand["tips"]["right_tip"]["link"] == "right"


def test_a_rotation_is_rpy_only_where_it_reads_back_exactly():
    rng = np.random.default_rng(4)
    for _ in range(50):
        T = np.eye(4)
        T[:3, :3] = rot_rpy(*rng.uniform(-np.pi, np.pi, 3))
        T[:3, 3] = rng.normal(size=3)
        doc = origin_document(T)
        if "rpy" in doc:
            np.testing.assert_array_equal(rot_rpy(*doc["rpy"]), T[:3, :3])
        else:
            assert doc["matrix"] == T[:3, :3].tolist()
    assert origin_document(np.eye(4)) == {"xyz": [0.0, 0.0, 0.0]}


def test_a_mounted_link_is_written_from_the_mount(tmp_path):
    """A later link hanging from the mount frame is written ``parent: mount``."""
    d = random_tree(np.random.default_rng(3), arms=1, links=6)
    parents = d.arms[0].parents
    doc = robot_document(d)["arms"]["arm0"]["links"]
    assert [link.get("parent") == "mount" for link in doc[1:]] == [p == -1 for p in parents[1:]]
    assert any(p == -1 for p in parents[1:])
