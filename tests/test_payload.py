"""payload: rigid bodies fixed to an arm's end-effector frame, folded exactly into its last link.

Physics: the combined body has the kinetic energy of its parts; the robot holding a payload has the
dynamics Pinocchio computes with the payload as a separate link (fixed to the URDF's ``<arm>_tip``).
Scenarios: Case C written with ``payload:`` gives the metrics of its old link-override form.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from support.cli import Cli
from support.golden import assert_matches_recorded
from support.pinocchio_frames import assert_close, load, pin_forward_dynamics, pin_h_c, states
from support.robots import packed
from support.trees import random_inertial

import spacectl
from spacectl.formats.urdf import robot_to_urdf
from spacectl.model.payload import RigidBody, combine
from spacectl.model.spatial import rot_rpy
from spacectl.scenario.load import load_scenario
from spacectl.sim.metrics import metrics

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"
PAPER = REPO / "scenarios" / "paper"


def random_body(rng: np.random.Generator) -> RigidBody:
    """A physical rigid body (:func:`support.trees.random_inertial`) as a payload."""
    body = random_inertial(rng)
    return RigidBody(body.mass, body.com, body.inertia)


def kinetic_energy(body: RigidBody, v_origin: np.ndarray, omega: np.ndarray) -> float:
    """T of a body whose frame origin moves at v_origin and turns at omega (both in the body's frame)."""
    v_com = v_origin + np.cross(omega, body.com)
    return 0.5 * body.mass * v_com @ v_com + 0.5 * omega @ body.inertia @ omega


def test_combined_body_has_the_kinetic_energy_of_its_parts() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = random_body(rng), random_body(rng)
        both = combine(a, b)
        v, w = rng.normal(size=3), rng.normal(size=3)
        assert kinetic_energy(both, v, w) == pytest.approx(kinetic_energy(a, v, w) + kinetic_energy(b, v, w), rel=1e-12)
        assert both.mass == a.mass + b.mass
        np.testing.assert_allclose(both.inertia, both.inertia.T, atol=1e-15)


def test_moving_a_body_to_another_frame_keeps_its_kinetic_energy() -> None:
    """One rigid motion described in the body's frame and in a frame where the body's frame has pose (R, p)."""
    rng = np.random.default_rng(2)
    body = random_body(rng)
    R, p = rot_rpy(*rng.uniform(-np.pi, np.pi, 3)), rng.normal(size=3)
    moved = body.moved(R, p)
    w_new, v_new = rng.normal(size=3), rng.normal(size=3)  # motion of the new frame's origin, new axes
    w_old = R.T @ w_new
    v_old = R.T @ (v_new + np.cross(w_new, p))  # velocity of the old frame's origin, old axes
    assert kinetic_energy(moved, v_new, w_new) == pytest.approx(kinetic_energy(body, v_old, w_old), rel=1e-12)


# -- against Pinocchio, the payload a separate link ---------------------------------------------------------
def urdf_with_payloads(robot, payloads: dict[str, RigidBody]) -> str:
    """Our URDF export of the bare robot plus one link per payload, fixed to ``<arm>_tip`` (identity origin)."""
    root = ET.fromstring(robot_to_urdf(robot.description, robot.overrides))
    names = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    for arm, body in payloads.items():
        link = ET.SubElement(root, "link", name=f"{arm}_payload")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=" ".join(map(repr, body.com.tolist())), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(body.mass))
        ET.SubElement(inertial, "inertia", {k: repr(float(body.inertia[i, j])) for k, (i, j) in names.items()})
        joint = ET.SubElement(root, "joint", name=f"{arm}_payload_joint", type="fixed")
        ET.SubElement(joint, "parent", link=f"{arm}_tip")
        ET.SubElement(joint, "child", link=f"{arm}_payload")
    return ET.tostring(root, encoding="unicode")


@pytest.fixture(params=["paper_dual_arm", "spatial_three_arm"])
def held(request, tmp_path):
    """(robot with payloads on every arm, Pinocchio model and data with the payloads as separate links)."""
    bare = load(request.param)
    rng = np.random.default_rng(3)
    payloads = {arm: random_body(rng) for arm in bare.arm_names}
    path = tmp_path / "held.urdf"
    path.write_text(urdf_with_payloads(bare, payloads))
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    robot = bare.with_payloads(payloads)
    assert robot.nv == bare.nv and not np.array_equal(packed(robot.model), packed(bare.model))
    return robot, model, model.createData()


def test_payload_dynamics_equal_pinocchio_with_a_separate_body(held) -> None:
    robot, model, data = held
    for q, dq, F in states(robot):
        H, C = pin_h_c(model, data, robot, q, dq)
        assert_close(robot.mass_matrix(q), H)
        assert_close(robot.bias_forces(q, dq), C)
        assert_close(robot.forward_dynamics(q, dq, F), pin_forward_dynamics(model, data, robot, q, dq, F))


# -- scenarios ---------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_case_c_payload_is_the_old_link_override() -> None:
    """Same bodies to 1e-15, same metrics to 1e-9 for every controller; the old form still gives the metrics
    recorded in baselines/paper.json (to 1e-9 relative or 1e-12 absolute, support/golden.py)."""
    new, old = load_scenario(PAPER / "case_c.yaml"), load_scenario(DATA / "case_c_link_override.yaml")
    assert new.spec.payload and not new.spec.plant.links and old.spec.plant.links and not old.spec.payload
    np.testing.assert_array_equal(packed(new.robot.model), packed(old.robot.model))  # the controllers' model
    np.testing.assert_allclose(packed(new.plant.model), packed(old.plant.model), rtol=0, atol=1e-15)
    for name in new.controllers:
        a, b = metrics(spacectl.simulate(new, name)), metrics(spacectl.simulate(old, name))
        assert_matches_recorded(b, f"case_c/{name}")
        for field in ("rms_error", "rms_input"):
            for dof, value in getattr(b, field).items():
                assert getattr(a, field)[dof] == pytest.approx(value, rel=1e-9), (name, field, dof)


def write_scenario(tmp_path: Path, payload: str) -> Path:
    path = tmp_path / "held.yaml"
    path.write_text(f"name: held\nextends: {PAPER / 'case_b.yaml'}\npayload:\n{payload}")
    return path


def test_plant_and_model_payloads_go_to_the_plant_and_to_the_controllers_model(tmp_path: Path) -> None:
    path = write_scenario(
        tmp_path,
        "  arm1:\n    plant: {mass: 3.0, com: [0.1, 0.0, 0.0]}\n    model: {mass: 2.0, inertia: {zz: 0.2}}\n"
        "  arm2:\n    model: {mass: 1.0}\n",
    )
    s = load_scenario(path)
    bare = load_scenario(PAPER / "case_b.yaml")
    # bodies 3 and 6 are the arms' last links
    assert s.plant.model.mass[[3, 6]].tolist() == [13.0, 10.0]
    assert s.robot.model.mass[[3, 6]].tolist() == [12.0, 11.0]
    expected = bare.robot.with_payloads({"arm1": RigidBody(2.0, np.zeros(3), np.diag([0.1, 0.1, 0.2]))})
    np.testing.assert_array_equal(packed(s.robot.model)[:6], packed(expected.model)[:6])
    assert s.robot.description == bare.robot.description  # the robot file itself is untouched
    run = spacectl.simulate(s, "tde_smc")  # the controllers run on the model that holds the believed payloads
    assert run.status == "ok"


def test_payload_adds_to_a_link_override(tmp_path: Path) -> None:
    path = tmp_path / "both.yaml"
    path.write_text(
        f"name: both\nextends: {PAPER / 'case_b.yaml'}\n"
        "plant: {links: {arm1.3: {mass: 12.0}}}\npayload: {arm1: {plant: {mass: 3.0, com: [-0.3, 0, 0]}}}\n"
    )
    assert load_scenario(path).plant.model.mass[3] == 15.0


@pytest.mark.parametrize(
    ("payload", "expected"),
    [
        (
            "  arm3: {plant: {mass: 1.0}}\n",
            "4:9: payload.arm3: robot 'paper_dual_arm' has no arm 'arm3' (arms: arm1, arm2)",
        ),
        ("  arm1: {}\n", "4:9: payload.arm1: give plant, model or both"),
        ("  arm1: {plant: {mass: -1.0}}\n", "4:24: payload.arm1.plant.mass: "),
        ("  arm1: {plant: {mass: 1.0, inertia: {izz: 0.3}}}\n", "4:39: payload.arm1.plant.inertia.izz: unknown field"),
        ("  arm1: {plant: {mass: 1.0, com: [0, 0]}}\n", "4:34: payload.arm1.plant.com: "),
    ],
)
def test_payload_problems_are_located(cli: Cli, tmp_path: Path, payload: str, expected: str) -> None:
    path = write_scenario(tmp_path, payload)
    result = cli("validate", path)
    assert result.exit_code == 2, result.output
    assert len(result.stderr.splitlines()) >= 1
    assert any(line.startswith(f"{path}:{expected}") for line in result.stderr.splitlines()), result.stderr
