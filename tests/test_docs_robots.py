"""docs/robots.md, the robot file reference, cannot go stale: its field table is the robot file's schema, field by
field and unit by unit; the conventions it states against Pinocchio and MuJoCo (tests/support/conventions.py,
which the page shows whole) turn both libraries' H and C into spacectl's; its figure of the frames is the one
docs/figures/frames.py draws.
"""

from __future__ import annotations

import re
import runpy
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from support.conventions import ours, to_mujoco, to_mujoco_planar, to_pinocchio, to_pinocchio_planar
from support.pinocchio_frames import pin_mass_matrix
from support.robots import random_state

from spacectl import Robot, load_robot
from spacectl.formats.mjcf import robot_to_mjcf
from spacectl.formats.urdf import robot_to_urdf, xml_vector
from spacectl.schema.robot import RobotFileOnDisk

REPO = Path(__file__).resolve().parents[1]
PAGE = REPO / "docs" / "robots.md"
FIGURE = REPO / "docs" / "figures" / "frames.svg"
ROW = re.compile(r"^\| `([^`]+)` \| [^|]* \| ([^|]*) \|", re.M)


# -- every field of the schema, documented --------------------------------------------------------------
def schema_fields() -> dict[str, str]:
    """Every field of the robot file's JSON Schema as a path (`arms.<arm>.links[i].mass`) and its unit ("-" if
    none). An object the schema uses in more than one place (an inertia, an origin: the same fields with the
    same units) is listed once, under its own name (`<inertia>.xx`)."""
    schema = RobotFileOnDisk.model_json_schema()
    defs = schema.get("$defs", {})

    def shape(name: str) -> tuple:
        return tuple(sorted((k, str(v.get("unit"))) for k, v in defs[name].get("properties", {}).items()))

    refs = re.findall(r"'#/\$defs/(\w+)'", str(schema))
    uses = {name: sum(shape(r) == shape(name) for r in refs) for name in defs}
    alike = {name: min((n for n in defs if shape(n) == shape(name)), key=len) for name in defs}
    out: dict[str, str] = {}
    walked: set[str] = set()

    def walk(node: dict, path: str) -> None:
        if "$ref" in node:
            name = node["$ref"].rsplit("/", 1)[1]
            if uses[name] < 2:
                walk(defs[name], path)
            elif alike[name] not in walked:
                walked.add(alike[name])
                walk(defs[name], f"<{alike[name].removesuffix('Spec').lower()}>")
            return
        for member in node.get("anyOf", []):
            walk(member, path)
        if node.get("type") == "array":
            walk(node["items"], f"{path}[i]")
        values = [v for v in [node.get("additionalProperties"), *node.get("patternProperties", {}).values()]
                  if isinstance(v, dict)]  # fmt: skip
        for value in values:  # a mapping by name: arms.<arm>
            walk(value, f"{path}.<{path.rsplit('.', 1)[-1].removesuffix('s')}>")
        for key, sub in node.get("properties", {}).items():
            field = f"{path}.{key}" if path else key
            out[field] = str(sub.get("unit", "-"))
            walk(sub, field)

    walk(schema, "")
    return out


def documented_fields() -> dict[str, str]:
    """The page's field table: path and unit of each row."""
    section = PAGE.read_text().split("\n## Fields\n", 1)[1].split("\n## ", 1)[0]
    return {path: unit.strip() for path, unit in ROW.findall(section)}


def test_every_field_of_the_schema_is_documented() -> None:
    schema, page = schema_fields(), documented_fields()
    assert len(schema) > 30  # the walk reached the nested sections
    assert sorted(set(schema) - set(page)) == [], "fields the page does not document"
    assert sorted(set(page) - set(schema)) == [], "documented fields the schema does not have"
    wrong = {path: (page[path], unit) for path, unit in schema.items() if page[path] != unit}
    assert wrong == {}, "units on the page (left) other than the schema's (right)"


# -- the conventions against Pinocchio and MuJoCo ------------------------------------------------------------
ROBOTS = [
    REPO / "scenarios" / "robots" / "spatial_three_arm.yaml",
    REPO / "tests" / "data" / "robots" / "spatial_joints.yaml",
    REPO / "scenarios" / "robots" / "paper_dual_arm.yaml",
    REPO / "tests" / "data" / "robots" / "planar_prismatic.yaml",
]
OFFSETS = [np.zeros(3), np.array([0.13, -0.27, 0.41])]
"""The base CoM in the root frame: 0 as spacectl exports, and a root frame away from the CoM, as a URDF's."""


def shifted(xml: str, c: np.ndarray, root: str) -> str:
    """The exported file with its root body's frame moved to -c from the CoM: the inertial at c and every
    child placed c further (URDF: joints with parent ``base``; MJCF: bodies and sites in body ``base``)."""
    tree = ET.fromstring(xml)
    if root == "urdf":
        tree.find("link[@name='base']/inertial/origin").set("xyz", xml_vector(c))
        children = [j.find("origin") for j in tree.iter("joint") if j.find("parent").get("link") == "base"]
        attribute = "xyz"
    else:
        base = tree.find(".//body[@name='base']")
        base.find("inertial").set("pos", xml_vector(c))
        children, attribute = [*base.findall("body"), *base.findall("site")], "pos"
    for el in children:
        el.set(attribute, xml_vector(np.array(el.get(attribute).split(), dtype=float) + c))
    return ET.tostring(tree, encoding="unicode")


def planar_joint(urdf: str) -> str:
    """The exported planar base's slides and hinge (massless links between) as one URDF ``planar`` joint."""
    tree = ET.fromstring(urdf)
    for el in [*tree.findall("joint"), *tree.findall("link")]:
        if el.get("name") in ("base_x", "base_y", "base_yaw", "base_x_link", "base_y_link"):
            tree.remove(el)
    joint = ET.SubElement(tree, "joint", name="base_planar", type="planar")
    ET.SubElement(joint, "parent", link="world")
    ET.SubElement(joint, "child", link="base")
    ET.SubElement(joint, "axis", xyz="0 0 1")
    return ET.tostring(tree, encoding="unicode")


def close(actual: np.ndarray, expected: np.ndarray) -> None:
    np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


@pytest.fixture(params=ROBOTS, ids=lambda p: p.stem, scope="module")
def robot(request) -> Robot:
    return load_robot(request.param)


@pytest.mark.parametrize("c", OFFSETS, ids=["at_com", "offset"])
def test_pinocchio_h_c_and_accelerations_are_ours_through_t(robot: Robot, c: np.ndarray, tmp_path: Path) -> None:
    """A spatial base as a free flyer, a planar one as a URDF planar joint (not the exported slides)."""
    path = tmp_path / "robot.urdf"
    urdf = shifted(robot_to_urdf(robot.description), c, "urdf")
    path.write_text(urdf if robot.kind == "spatial" else planar_joint(urdf))
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    data = model.createData()
    to_lib = to_pinocchio if robot.kind == "spatial" else to_pinocchio_planar
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, dq = random_state(robot, rng)
        q_pin, v_pin, T, dT_dq = to_lib(q, dq, c)
        H_pin = pin_mass_matrix(model, data, q_pin)
        C_pin = pin.rnea(model, data, q_pin, v_pin, np.zeros(model.nv))
        H, C = ours(H_pin, C_pin, T, dT_dq)
        close(H, robot.mass_matrix(q))
        close(C, robot.bias_forces(q, dq))
        F = rng.normal(size=robot.nv)  # the forces: tau_pin = T^-T F, and ddq_pin = T ddq + dT dq
        ddq_pin = pin.aba(model, data, q_pin, v_pin, np.linalg.solve(T.T, F))
        close(np.linalg.solve(T, ddq_pin - dT_dq), robot.forward_dynamics(q, dq, F))


@pytest.mark.parametrize("c", OFFSETS, ids=["at_com", "offset"])
def test_mujoco_h_c_and_accelerations_are_ours_through_t(robot: Robot, c: np.ndarray) -> None:
    model = mujoco.MjModel.from_xml_string(shifted(robot_to_mjcf(robot.description), c, "mjcf"))
    data = mujoco.MjData(model)
    to_lib = to_mujoco if robot.kind == "spatial" else to_mujoco_planar
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, dq = random_state(robot, rng)
        data.qpos[:], data.qvel[:], T, dT_dq = to_lib(q, dq, c)
        mujoco.mj_forward(model, data)
        H_mj = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, H_mj)
        H, C = ours(H_mj, data.qfrc_bias.copy(), T, dT_dq)
        close(H, robot.mass_matrix(q))
        close(C, robot.bias_forces(q, dq))
        F = rng.normal(size=robot.nv)  # the forces: qfrc_applied = T^-T F, and qacc = T ddq + dT dq
        data.qfrc_applied[:] = np.linalg.solve(T.T, F)
        mujoco.mj_forward(model, data)
        close(np.linalg.solve(T, data.qacc - dT_dq), robot.forward_dynamics(q, dq, F))


# -- the figure of the frames ----------------------------------------------------------------------------
def test_the_figure_is_an_svg_with_every_frame_named() -> None:
    svg = FIGURE.read_text()
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg")
    texts = "".join(root.itertext())
    for label in ("base", "mount", "CoM", "tip", "alpha", "theta"):
        assert label in texts, label
    assert "figures/frames.svg" in PAGE.read_text()


@pytest.mark.slow
def test_the_figure_is_what_the_script_draws(tmp_path: Path) -> None:
    """docs/figures/frames.py redraws the committed SVG byte for byte (no date, fixed ids)."""
    out = tmp_path / "frames.svg"
    runpy.run_path(str(REPO / "docs" / "figures" / "frames.py"), run_name="frames")["main"](out)
    assert out.read_text() == FIGURE.read_text()
