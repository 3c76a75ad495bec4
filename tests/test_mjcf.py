"""The MJCF export, loaded by MuJoCo: the same mass matrix, bias forces and frames as spacectl's.

MuJoCo's velocity coordinates differ from spacectl's for a spatial base: its free joint takes
v_mj = T v with T = blockdiag(I, R^T, I) (linear velocity of the base origin, which is the base CoM, and
the angular velocity in the base frame), where spacectl's v = [v0, w0, dtheta] is inertial. Power is
invariant (F = T^T f_mj) and dv_mj = T dv + dT v, so H = T^T H_mj T and C = T^T (c_mj + H_mj dT v), with
dT v = [0, d(R^T)/dt w0, 0] = [0, -R^T (w0 x w0), 0] = 0: the term is computed below and vanishes.
A planar base has T = I.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from support.cli import Cli
from support.refusals import refused
from support.robots import ROBOTS, random_state

from spacectl import Robot, load_robot
from spacectl.formats import mjcf as mjcf_module
from spacectl.formats.mjcf import MJMINVAL, MujocoLimitError, robot_to_mjcf
from spacectl.formats.robot_yaml import load_robot_file
from spacectl.model.spatial import quat_to_rot
from spacectl.sim.integrators import reference_solution


def load(robot: Robot) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(robot_to_mjcf(robot.description))
    return model, mujoco.MjData(model)


def to_mujoco(robot: Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's (qpos, qvel) of spacectl's (q, v), and T with qvel = T v."""
    T = np.eye(robot.nv)
    if robot.kind == "planar":
        return q.copy(), v.copy(), T
    R = quat_to_rot(*q[3:7])
    T[3:6, 3:6] = R.T
    qpos = np.concatenate([q[:3], [q[6]], q[3:6], q[7:]])
    return qpos, T @ v, T


def dT_times_v(robot: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(dT/dt) v: d(R^T)/dt = -R^T [w0]x acting on w0."""
    out = np.zeros(robot.nv)
    if robot.kind == "spatial":
        w0 = v[3:6]
        out[3:6] = -quat_to_rot(*q[3:7]).T @ np.cross(w0, w0)
    return out


def mujoco_dynamics(model, data, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    H = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, H)
    return H, data.qfrc_bias.copy()


def test_loads_with_spacectl_dof_order(any_robot):
    model, _ = load(any_robot)
    assert (model.nq, model.nv) == (any_robot.nq, any_robot.nv)
    joints = [model.joint(i).name for i in range(model.njnt)]
    base = list(any_robot.dof_names[:3]) if any_robot.kind == "planar" else ["base_free"]
    assert joints == base + list(any_robot.dof_names[any_robot.n_base :])
    masses = [model.body(i).mass[0] for i in range(1, model.nbody)]
    assert min(masses) > 0.0  # no massless moving body (MuJoCo refuses those)
    spec = load_robot_file(ROBOTS / f"{any_robot.name}.yaml")
    assert sum(masses) == pytest.approx(spec.base.mass + sum(lk.mass for a in spec.arms.values() for lk in a.links))


def test_settings_keep_the_dynamics_exact(any_robot):
    model, _ = load(any_robot)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.all(model.opt.gravity == 0.0)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    for field in ("dof_armature", "dof_damping", "dof_frictionloss", "jnt_stiffness"):
        assert np.all(getattr(model, field) == 0.0), field
    assert not np.any(model.jnt_limited)


@pytest.mark.parametrize("speed", [0.0, 1.0])
def test_mass_matrix_and_bias_forces_equal_spacectl(any_robot, speed):
    model, data = load(any_robot)
    rng = np.random.default_rng(7)
    worst_H = worst_C = 0.0
    for _ in range(20):
        q, v = random_state(any_robot, rng, speed)
        qpos, qvel, T = to_mujoco(any_robot, q, v)
        H_mj, c_mj = mujoco_dynamics(model, data, qpos, qvel)
        H = T.T @ H_mj @ T
        C = T.T @ (c_mj + H_mj @ dT_times_v(any_robot, q, v))
        H_ours, C_ours = any_robot.mass_matrix(q), any_robot.bias_forces(q, v)
        worst_H = max(worst_H, np.max(np.abs(H - H_ours)))
        worst_C = max(worst_C, np.max(np.abs(C - C_ours)))
        assert np.max(np.abs(C_ours)) > 0.1 or speed == 0.0  # a real test of the velocity terms
    assert worst_H < 1e-9
    assert worst_C < 1e-9


def test_forward_dynamics_driven_as_the_docstring_says(any_robot):
    """F drives MuJoCo through the motors (ctrl) and, for a spatial base, xfrc_applied of body base (force at
    the CoM and moment about it, inertial); dv_mj = T dv + dT v gives spacectl's accelerations."""
    model, data = load(any_robot)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, v = random_state(any_robot, rng)
        F = rng.normal(scale=10.0, size=any_robot.nv)
        qpos, qvel, T = to_mujoco(any_robot, q, v)
        data.qpos[:], data.qvel[:] = qpos, qvel
        drive(any_robot, model, data, F)
        mujoco.mj_forward(model, data)
        ddq = np.linalg.solve(T, data.qacc - dT_times_v(any_robot, q, v))
        np.testing.assert_allclose(ddq, any_robot.forward_dynamics(q, v, F), rtol=0, atol=1e-9)


def drive(any_robot, model, data, F: np.ndarray) -> None:
    """F on the MuJoCo model: motors for slides and hinges, xfrc_applied of body base for a free base."""
    n_free = 0 if any_robot.kind == "planar" else 6
    data.ctrl[:] = F[n_free:]
    data.xfrc_applied[:] = 0.0
    if n_free:
        data.xfrc_applied[model.body("base").id] = F[:6]


def test_mujoco_rk4_converges_to_spacectl_dynamics(any_robot):
    """MuJoCo's own RK4 over 0.5 s, F held, against a DOP853 solution of spacectl's equations: the error is
    at round-off (planar) or falls 16x per halved step (RK4's order; the spatial robot's light links are too
    fast for 1e-9 at these steps): a difference in the dynamics would not vanish."""
    model, data = load(any_robot)
    rng = np.random.default_rng(2)
    q, v = random_state(any_robot, rng, 0.5)
    F = rng.normal(scale=5.0, size=any_robot.nv)
    qpos_ref, qvel_ref, _ = to_mujoco(any_robot, *reference_solution(any_robot, q, v, F, (0.0, 0.5)))
    errors = []
    for dt in (2.5e-4, 1.25e-4):
        model.opt.timestep = dt
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = to_mujoco(any_robot, q, v)[:2]
        drive(any_robot, model, data, F)
        for _ in range(round(0.5 / dt)):
            mujoco.mj_step(model, data)
        errors.append([np.max(np.abs(data.qpos - qpos_ref)), np.max(np.abs(data.qvel - qvel_ref))])
    coarse, fine = np.array(errors)  # rows: dt, dt / 2; columns: qpos, qvel
    assert np.all((fine < 1e-10) | (fine < coarse / 10)), errors
    assert np.all(fine < 1e-5), errors


def test_sites_are_spacectl_frames(any_robot):
    model, data = load(any_robot)
    q, v = random_state(any_robot, np.random.default_rng(3))
    qpos, qvel, _ = to_mujoco(any_robot, q, v)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_kinematics(model, data)
    kin = any_robot.forward_kinematics(q)
    for arm in any_robot.arm_names:
        R, p = kin.tip(arm)
        site = data.site(f"{arm}_tip")
        np.testing.assert_allclose(site.xpos, p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(site.xmat.reshape(3, 3), R, rtol=0, atol=1e-12)


def test_motors_drive_every_slide_and_hinge(any_robot):
    model, data = load(any_robot)
    n_free = 0 if any_robot.kind == "planar" else 6
    assert model.nu == any_robot.nv - n_free
    q, v = random_state(any_robot, np.random.default_rng(5))
    data.qpos[:], data.qvel[:] = to_mujoco(any_robot, q, v)[:2]
    data.ctrl[:] = np.arange(1, model.nu + 1)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator[n_free:], np.arange(1, model.nu + 1), rtol=0, atol=1e-12)


def test_well_formed_xml(any_robot):
    root = ET.fromstring(robot_to_mjcf(any_robot.description))
    assert root.tag == "mujoco" and root.get("model") == any_robot.name


# -- the command line ------------------------------------------------------------------------------------


def test_cli_writes_mjcf_that_mujoco_loads(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "robot.xml"
    result = cli("mjcf", ROBOTS / "paper_dual_arm.yaml", "-o", out, "--timestep", "0.002")
    assert result.exit_code == 0, result.output
    assert result.stdout == f"wrote {out}\n"
    model = mujoco.MjModel.from_xml_path(str(out))
    assert (model.nv, model.opt.timestep) == (9, 0.002)


# (the name line of the robot file, how the message shows the name)
BAD_NAMES = [('name: "a\\x01b"', "'a\\x01b'"), ("name: a<b>", "'a<b>'"), ("name: '&amp'", "'&amp'")]


@pytest.mark.parametrize("command", ["urdf", "mjcf"])
@pytest.mark.parametrize(("line", "shown"), BAD_NAMES)
def test_names_that_xml_cannot_hold_are_refused(cli: Cli, tmp_path: Path, command: str, line: str, shown: str) -> None:
    """Robot names become XML names (issue 11: a control character made the URDF ill-formed)."""
    text = (ROBOTS / "paper_dual_arm.yaml").read_text().replace("name: paper_dual_arm", line, 1)
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    row = next(i for i, row in enumerate(text.splitlines(), 1) if row.startswith("name:"))
    out = tmp_path / "out.xml"
    problem = refused(cli(command, path, "-o", out), path, out)
    pattern = "'^[A-Za-z0-9][A-Za-z0-9_.-]*$'"
    assert problem.text == f"{path}:{row}:7: name: must match the pattern {pattern} (got {shown})"


@pytest.mark.parametrize("name", ["spatial_joints", "planar_prismatic"])
def test_slides_and_tilted_hinges_equal_spacectl(name):
    """The per-link joint field becomes a slide or a hinge about the link's axis, with spacectl's H and C."""
    robot = load_robot(Path(__file__).parent / "data" / "robots" / f"{name}.yaml")
    model, data = load(robot)
    kinds = [int(model.jnt_type[model.joint(n).id]) for n in robot.dof_names[robot.n_base :]]
    assert mujoco.mjtJoint.mjJNT_SLIDE in kinds
    rng = np.random.default_rng(8)
    for _ in range(10):
        q, v = random_state(robot, rng, 1.0)
        qpos, qvel, T = to_mujoco(robot, q, v)
        H_mj, c_mj = mujoco_dynamics(model, data, qpos, qvel)
        np.testing.assert_allclose(robot.mass_matrix(q), T.T @ H_mj @ T, rtol=0, atol=1e-9)
        C = T.T @ (c_mj + H_mj @ dT_times_v(robot, q, v))
        np.testing.assert_allclose(robot.bias_forces(q, v), C, rtol=0, atol=1e-9)


# -- what MuJoCo refuses: a moving body below mjMINVAL ------------------------------------------------------

_LINK = "{a: 0.8, mass: 10.0, inertia: {zz: 1.0}"  # arm1's third link in paper_dual_arm.yaml


def _tiny_link_robot(tmp_path: Path, mass: float, zz: float) -> Path:
    text = (ROBOTS / "paper_dual_arm.yaml").read_text()
    assert _LINK in text
    path = tmp_path / "tiny.yaml"
    path.write_text(text.replace(_LINK, f"{{a: 0.8, mass: {mass!r}, inertia: {{zz: {zz!r}}}", 1))
    return path


def _mujoco_loads(xml: str) -> bool:
    try:
        mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        assert "mass and inertia of moving bodies must be larger than mjMINVAL" in str(exc)
        return False
    return True


def test_our_limit_is_mujocos() -> None:
    assert mujoco.mjMINVAL == MJMINVAL


# (link mass kg, zz kg m^2; a planar link's xx = yy = zz / 2): about mjMINVAL, on both sides of it
TINY = [(1e-9, 1e-10), (1e-9, 1e-16), (1e-16, 1.0), (1e-15, 2e-15), (1e-15, 1.9e-15), (0.99e-15, 2e-15)]


@pytest.mark.parametrize(("mass", "zz"), TINY)
def test_a_tiny_link_is_written_exactly_when_mujoco_loads_it(
    cli: Cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, mass: float, zz: float
) -> None:
    """What MuJoCo makes of the exact export (the check set aside) decides: written as it is and loaded, or
    refused with one located line naming the link, the limit and the value, exit 2, nothing written."""
    path = _tiny_link_robot(tmp_path, mass, zz)
    with monkeypatch.context() as patched:
        patched.setattr(mjcf_module, "mujoco_problems", lambda *args, **kwargs: [])
        loads = _mujoco_loads(robot_to_mjcf(load_robot_file(path)))
    out = tmp_path / "tiny.xml"
    result = cli("mjcf", path, "-o", out)
    if loads:
        assert result.exit_code == 0, result.output
        model = mujoco.MjModel.from_xml_path(str(out))
        assert model.body("arm1_link3").mass[0] == mass  # written as given, not bounded
        return
    problem = refused(result, path, out)
    row = next(i for i, line in enumerate(path.read_text().splitlines(), 1) if f"mass: {mass!r}," in line)
    field = "mass" if mass < MJMINVAL else "inertia"
    assert (problem.line, problem.field) == (row, f"arms.arm1.links.2.{field}"), problem
    assert problem.message.startswith("MuJoCo refuses"), problem
    assert "'arm1_link3'" in problem.message and "mjMINVAL = 1e-15" in problem.message, problem
    with pytest.raises(MujocoLimitError, match="arm1_link3"):
        robot_to_mjcf(load_robot_file(path))
