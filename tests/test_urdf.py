"""The URDF export: well-formed XML, the expected joints in spacectl's DOF order, Pinocchio's sizes."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spacectl import load_robot
from spacectl.files.yamlio import load_yaml
from spacectl.formats.robot_yaml import load_robot_file
from spacectl.formats.urdf import robot_to_urdf, urdf_rpy
from spacectl.model.spatial import rot_rpy
from spacectl.scenario.load import dump_yaml
from spacectl.schema.robot import RobotFile

ROBOTS = Path(__file__).resolve().parents[1] / "scenarios" / "robots"
NAMES = ["paper_dual_arm", "spatial_three_arm"]


def load_spec(name: str) -> RobotFile:
    """The validated robot file of scenarios/robots, through the production loader."""
    return load_robot_file(ROBOTS / f"{name}.yaml")


def build(text: str, tmp_path: Path, root_joint=None) -> pin.Model:
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return pin.buildModelFromUrdf(str(path)) if root_joint is None else pin.buildModelFromUrdf(str(path), root_joint)


def movable_joints(root: ET.Element) -> list[str]:
    return [j.get("name") for j in root.iter("joint") if j.get("type") != "fixed"]


@pytest.mark.parametrize("name", NAMES)
def test_well_formed_with_expected_joints(name):
    robot = load_robot(ROBOTS / f"{name}.yaml")
    spec = load_spec(name)
    root = ET.fromstring(robot_to_urdf(spec))
    assert root.tag == "robot" and root.get("name") == spec.name
    n_links = sum(len(arm.links) for arm in spec.arms.values())
    n_base = 3 if spec.base.kind == "planar" else 1
    assert len(root.findall("joint")) == n_base + n_links + 2 * len(spec.arms)  # + mount and tip per arm
    base = list(robot.dof_names[:3]) if spec.base.kind == "planar" else ["base_free"]
    assert movable_joints(root) == base + list(robot.dof_names[robot.n_base :])
    links = {link.get("name") for link in root.iter("link")}
    assert {f"{arm}_tip" for arm in spec.arms} <= links
    for joint in root.iter("joint"):
        assert {joint.find("parent").get("link"), joint.find("child").get("link")} <= links


@pytest.mark.parametrize("name", NAMES)
def test_pinocchio_sizes(name, tmp_path):
    robot = load_robot(ROBOTS / f"{name}.yaml")
    spec = load_spec(name)
    model = build(robot_to_urdf(spec), tmp_path)
    assert (model.nq, model.nv) == (robot.nq, robot.nv)
    total = sum(model.inertias[i].mass for i in range(model.njoints))
    assert total == pytest.approx(spec.base.mass + sum(lk.mass for a in spec.arms.values() for lk in a.links))


def test_dof_order_kept_for_unsorted_arm_names(tmp_path):
    """urdfdom sorts a link's children by joint name; the mount joints' indices keep the file's arm order."""
    raw = load_yaml(ROBOTS / "spatial_three_arm.yaml").data
    raw["arms"] = {new: raw["arms"][old] for new, old in [("zeta", "short"), ("beta", "left"), ("alpha", "right")]}
    path = tmp_path / "renamed.yaml"
    path.write_text(dump_yaml(raw))
    robot = load_robot(path)
    model = build(robot_to_urdf(robot.description), tmp_path)
    assert list(model.names)[2:] == list(robot.dof_names[6:])


def test_free_flyer_root_without_world(tmp_path):
    """floating_joint=False plus a JointModelFreeFlyer root joint gives the same model."""
    spec = load_spec("spatial_three_arm")
    a = build(robot_to_urdf(spec), tmp_path)
    b = build(robot_to_urdf(spec, floating_joint=False), tmp_path, pin.JointModelFreeFlyer())
    q = pin.randomConfiguration(a, -np.ones(a.nq), np.ones(a.nq))
    np.testing.assert_allclose(pin.crba(a, a.createData(), q), pin.crba(b, b.createData(), q), atol=1e-12)


def test_overrides(tmp_path):
    spec = load_spec("paper_dual_arm")
    inertia = np.diag([0.2, 0.3, 0.4])
    root = ET.fromstring(robot_to_urdf(spec, {("arm2", 3): {"mass": 25.0, "com": [0.5, 0.1, 0.0], "inertia": inertia}}))
    inertial = next(link for link in root.iter("link") if link.get("name") == "arm2_link3").find("inertial")
    assert float(inertial.find("mass").get("value")) == 25.0
    assert inertial.find("origin").get("xyz") == "0.5 0.1 0.0"
    assert float(inertial.find("inertia").get("izz")) == 0.4


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, 0.3])
def test_urdf_rpy_round_trip(pitch):
    for roll, yaw in np.random.default_rng(1).uniform(-np.pi, np.pi, (10, 2)):
        R = rot_rpy(roll, pitch, yaw)
        np.testing.assert_allclose(rot_rpy(*urdf_rpy(R)), R, rtol=0, atol=1e-15)
