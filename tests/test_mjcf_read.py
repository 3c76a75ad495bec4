"""MJCF import (spacectl.formats.mjcf_read) against MuJoCo itself, on files nobody here wrote (Gymnasium's
humanoid, swimmer and ant, tests/data/robots/vendor/gymnasium/) and on one written to exercise the compiler
(tests/data/robots/mjcf_mixed.xml: three joints in one body at anchors, rotated bodies, a ref, an include).

Velocities: MuJoCo's free joint takes qvel = [v_o, R^T w, dtheta] (v_o: the linear velocity of the body
origin, world; R^T w: the angular velocity in the body frame), spacectl v = [v_c, w, dtheta] (the base CoM's
velocity and w, both inertial). With c the base CoM in the base body's frame (the body and the bodies welded
to it), v_o = v_c - w x (R c), so qvel = T v with T = [[I, [R c]x, 0], [0, R^T, 0], [0, 0, P]] (P: the
joints matched by name). Power is invariant, so H = T^T H_mj T and C = T^T (c_mj + H_mj dT v), with
dT v = [(w x R c) x w, 0, 0] (d(R^T)/dt w = -R^T (w x w) = 0); dv_mj = T dv + dT v gives the accelerations.
A planar base is the same in the plane (slides x, y: the hinge anchor's displacement; the hinge: the yaw).
MuJoCo is compared with armature, damping, springs, gravity, a medium and contacts off (space).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest
from support.cli import Cli
from support.refusals import refused

from spacectl.files.errors import SpacectlFileError
from spacectl.formats.file_tree import FileTree, RobotFileWarning
from spacectl.formats.mjcf_read import MJCF_NEEDS_MUJOCO, read_mjcf

DATA = Path(__file__).parent / "data" / "robots"
GYM = DATA / "vendor" / "gymnasium"
FILES = [GYM / "humanoid.xml", GYM / "swimmer.xml", GYM / "ant.xml", DATA / "mjcf_mixed.xml"]
BAD = sorted((DATA / "bad").glob("mjcf_*.xml"))
IDS = [p.stem for p in FILES]


def read(path: Path) -> FileTree:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return read_mjcf(path)


def space_model(path: Path) -> mujoco.MjModel:
    """MuJoCo's model of the file with what spacectl's model leaves out switched off."""
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.gravity[:] = 0.0
    m.opt.density = m.opt.viscosity = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EQUALITY | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    for name in ("dof_armature", "dof_damping", "dof_frictionloss", "jnt_stiffness", "tendon_stiffness"):
        getattr(m, name)[:] = 0.0
    m.tendon_damping[:] = 0.0
    return m


def joint_names(m: mujoco.MjModel) -> list[str]:
    """MuJoCo's joint names, an unnamed joint as the importer names it (``<body>_<k>``)."""
    names = []
    for j in range(m.njnt):
        b = m.jnt_bodyid[j]
        names.append(m.joint(j).name or f"{m.body(b).name}_{j - m.body_jntadr[b] + 1}")
    return names


def body_id(m: mujoco.MjModel, name: str) -> int:
    """MuJoCo's id of a link named after a body (an unnamed body as the importer names it, ``body<id>``)."""
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if b < 0 and name.startswith("body") and name[4:].isdigit() and not m.body(int(name[4:])).name:
        return int(name[4:])
    return b


def random_qpos(m: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    qpos = m.qpos0 + rng.uniform(-1.5, 1.5, m.nq)
    for j in np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE):
        a = m.jnt_qposadr[j]
        qpos[a + 3 : a + 7] /= np.linalg.norm(qpos[a + 3 : a + 7])
    return qpos


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def tree_frames(tree: FileTree, m: mujoco.MjModel, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """Every link's world pose by the tree's joints alone (child = parent origin J(q)), at MuJoCo's qpos: our
    joint value is qpos - qpos0; the free and planar bases from MuJoCo's coordinates of the base."""
    names = joint_names(m)
    index = {name: j for j, name in enumerate(names)}
    children = {j.child for j in tree.joints}
    frames = {name: np.eye(4) for name in tree.links if name not in children}
    for joint in tree.joints:
        J = np.eye(4)
        if joint.type in ("revolute", "prismatic"):
            a = m.jnt_qposadr[index[joint.name]]
            value = qpos[a] - m.qpos0[a]
            if joint.type == "revolute":
                J[:3, :3] = rotation(joint.axis, value)
            else:
                J[:3, 3] = joint.axis * value
        elif joint.type == "floating":
            a = m.jnt_qposadr[index[joint.name]]
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, qpos[a + 3 : a + 7])
            J = np.linalg.inv(joint.origin) @ pose(R.reshape(3, 3), qpos[a : a + 3])
        elif joint.type == "planar":
            b = m.jnt_bodyid[index[joint.name]]
            slides = [j for j in range(m.njnt) if m.jnt_bodyid[j] == b and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
            for j in slides:
                a = m.jnt_qposadr[j]
                J[:3, 3] += m.jnt_axis[j] * (qpos[a] - m.qpos0[a])
            a = m.jnt_qposadr[index[joint.name]]
            J[:3, :3] = rotation([0.0, 0.0, 1.0], qpos[a] - m.qpos0[a])
        frames[joint.child] = frames[joint.parent] @ joint.origin @ J
    return frames


def body_in_link(m: mujoco.MjModel, b: int) -> np.ndarray:
    """X: MuJoCo's frame of body b in its link's frame: Tr(-p_n) (p_n: the anchor of its last joint), or for a
    planar root [R_B, -R_B p_h] (the link world-aligned at the hinge's anchor p_h)."""
    X = np.eye(4)
    n = m.body_jntnum[b]
    if n == 0 or m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE:
        return X
    last = m.body_jntadr[b] + n - 1
    if m.body_parentid[b] == 0 and sorted(m.jnt_type[m.body_jntadr[b] : last + 1]) == [2, 2, 3]:
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.body_quat[b])
        X[:3, :3] = R.reshape(3, 3)
    X[:3, 3] = -X[:3, :3] @ m.jnt_pos[last]
    return X


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_every_body_frame_equals_mujoco(path: Path) -> None:
    """The composition of several joints in one body at their anchors, rotated bodies, a joint's ref and an
    included arm, checked where MuJoCo puts each body (mj_kinematics) at random states."""
    tree = read(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    bodies = {name: body_id(m, name) for name in tree.links if body_id(m, name) > 0}
    assert len(bodies) >= 3
    for _ in range(5):
        d.qpos[:] = random_qpos(m, rng)
        mujoco.mj_kinematics(m, d)
        frames = tree_frames(tree, m, d.qpos)
        for name, b in bodies.items():
            frame = frames[name] @ body_in_link(m, b)
            np.testing.assert_allclose(frame[:3, :3], d.xmat[b].reshape(3, 3), rtol=0, atol=1e-12)
            np.testing.assert_allclose(frame[:3, 3], d.xpos[b], rtol=0, atol=1e-12)


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_inertials_are_the_compiled_ones(path: Path) -> None:
    """Inertias MuJoCo inferred from geoms, rotated from their principal axes into the body frame; the links
    that only carry a joint of a body with several are massless."""
    tree = read(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    massive = 0
    for name, link in tree.links.items():
        b = body_id(m, name)
        if b <= 0:
            assert link.inertial is None or link.inertial.mass == 0.0, name
            continue
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[b])
        R = R.reshape(3, 3)
        assert link.inertial.mass == m.body_mass[b]
        X = body_in_link(m, b)
        np.testing.assert_allclose(link.inertial.com, X[:3, :3] @ m.body_ipos[b] + X[:3, 3], rtol=0, atol=1e-15)
        X = body_in_link(m, b)
        expected = X[:3, :3] @ R @ np.diag(m.body_inertia[b]) @ R.T @ X[:3, :3].T
        np.testing.assert_allclose(link.inertial.inertia, expected, rtol=0, atol=1e-14 * np.abs(expected).max())
        massive += 1
    static = [b for b in range(1, m.nbody) if m.body_weldid[b] == 0]  # left out
    assert massive == m.nbody - 1 - len(static)


def test_humanoid_maps_as_documented() -> None:
    tree = read(GYM / "humanoid.xml")
    joints = {j.name: j for j in tree.joints}
    assert joints["root"].type == "floating" and joints["root"].parent == "world"
    # lwaist: abdomen_z and abdomen_y at the anchor (0, 0, 0.065), then the body fixed back from it
    assert (joints["abdomen_z"].child, joints["abdomen_y"].parent) == ("lwaist:abdomen_z", "lwaist:abdomen_z")
    assert joints["abdomen_y"].child == "lwaist"  # the body's own link, its frame at the anchor
    np.testing.assert_array_equal(joints["abdomen_y"].origin, np.eye(4))  # the same anchor
    np.testing.assert_array_equal(tree.links["lwaist"].inertial.com, [0.0, 0.0, -0.065])  # the body origin: 0
    # pelvis's joint from lwaist's link: Tr(-p_lwaist) B_pelvis Tr(p_abdomen_x), B_pelvis turned about y
    turn = np.zeros(9)
    mujoco.mju_quat2Mat(turn, mujoco.MjModel.from_xml_path(str(GYM / "humanoid.xml")).body("pelvis").quat)
    expected = np.array([0.0, 0.0, -0.065 - 0.165]) + turn.reshape(3, 3) @ [0.0, 0.0, 0.1]
    np.testing.assert_allclose(joints["abdomen_x"].origin[:3, 3], expected, rtol=0, atol=1e-15)
    assert joints["right_foot_weld"].type == "fixed"  # a body without joints is welded to its parent
    assert tree.links["lwaist:abdomen_z"].inertial is None
    assert joints["right_elbow"].line == 73  # the line of its <joint> element
    assert sum(j.type == "revolute" for j in tree.joints) == 17


def test_swimmer_is_planar() -> None:
    tree = read(GYM / "swimmer.xml")
    (base,) = (j for j in tree.joints if j.type == "planar")
    assert (base.name, base.parent, base.child) == ("free_body_rot", "world", "torso")
    np.testing.assert_array_equal(base.axis, [0.0, 0.0, 1.0])
    assert [j.name for j in tree.joints if j.type == "revolute"] == ["motor1_rot", "motor2_rot"]


def test_what_is_left_out_is_warned_once() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_mjcf(DATA / "mjcf_mixed.xml")
    messages = [str(w.message) for w in caught if issubclass(w.category, RobotFileWarning)]
    assert len(messages) == 4, messages
    static, unnamed, ref, left_out = messages
    assert static.startswith(f"{DATA / 'mjcf_mixed.xml'}:16:5: body[target]: static bodies")
    assert static.endswith("left out: target")  # a body, not the world's geom 'floor'
    assert "forearm_1" in unnamed
    assert ref.endswith("ref (MuJoCo's qpos0): yaw")
    assert "joint armature (6)" in left_out and "damping (6)" in left_out and "gravity" in left_out


# --- the dynamics, through the converter ------------------------------------------------------------------


def imported(path: Path):
    tree_import = pytest.importorskip("spacectl.formats.tree_import")
    from spacectl import Robot

    return Robot(tree_import.description_from_tree(read(path)))


def base_body(m: mujoco.MjModel) -> int:
    """The free body, or the planar root."""
    free = np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    if free.size:
        return int(m.jnt_bodyid[free[0]])
    return int(m.jnt_bodyid[np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)[0]])


class Coordinates:
    """spacectl's (q, v) of an imported robot against MuJoCo's (qpos, qvel); see the module docstring."""

    def __init__(self, robot, m: mujoco.MjModel) -> None:
        self.robot, self.m = robot, m
        self.b0 = base_body(m)
        welded = np.flatnonzero(m.body_weldid == self.b0)
        self.mass = m.body_mass[welded].sum()
        self.welded = welded
        names = joint_names(m)
        self.planar = robot.kind == "planar"
        nb = 3 if self.planar else 6
        self.nb = nb
        self.dofs = [m.jnt_dofadr[names.index(n)] for n in robot.dof_names[robot.n_base :]]
        self.qadr = [m.jnt_qposadr[names.index(n)] for n in robot.dof_names[robot.n_base :]]
        if self.planar:
            self.base_dofs = self.planar_dofs()

    def planar_dofs(self) -> list[int]:
        m, b = self.m, self.b0
        joints = range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])
        x = next(j for j in joints if m.jnt_type[j] == 2 and m.jnt_axis[j][0] == 1.0)
        y = next(j for j in joints if m.jnt_type[j] == 2 and m.jnt_axis[j][1] == 1.0)
        h = next(j for j in joints if m.jnt_type[j] == 3)
        return [int(m.jnt_dofadr[j]) for j in (x, y, h)]

    def com_in_body(self, d: mujoco.MjData) -> np.ndarray:
        """c: the CoM of the base body and the bodies welded to it, in the base body's frame."""
        R, p = d.xmat[self.b0].reshape(3, 3), d.xpos[self.b0]
        masses = self.m.body_mass[self.welded]
        return R.T @ ((masses[:, None] * d.xipos[self.welded]).sum(axis=0) / masses.sum() - p)

    def T(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """T (qvel = T v) and Rc at MuJoCo's state in d (kinematics done)."""
        m = self.m
        T = np.zeros((m.nv, self.robot.nv))
        R = d.xmat[self.b0].reshape(3, 3)
        Rc = R @ self.com_in_body(d)
        cross = np.array([[0.0, -Rc[2], Rc[1]], [Rc[2], 0.0, -Rc[0]], [-Rc[1], Rc[0], 0.0]])
        if self.planar:
            x, y, h = self.base_dofs
            T[x, 0] = T[y, 1] = T[h, 2] = 1.0
            T[x, 2], T[y, 2] = cross[0, 2], cross[1, 2]  # v_o = v_c + [Rc]x w, w = w_z e_z
        else:
            a = m.jnt_dofadr[np.flatnonzero(m.jnt_type == 0)[0]]
            T[a : a + 3, 0:3] = np.eye(3)
            T[a : a + 3, 3:6] = cross
            T[a + 3 : a + 6, 3:6] = R.T
        for k, dof in enumerate(self.dofs):
            T[dof, self.nb + k] = 1.0
        return T, Rc

    def ours(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """spacectl's (q, v) of MuJoCo's (qpos, qvel) in d (kinematics done)."""
        m, robot = self.m, self.robot
        R, p = d.xmat[self.b0].reshape(3, 3), d.xpos[self.b0]
        r_c = p + R @ self.com_in_body(d)
        theta = np.array([d.qpos[a] - m.qpos0[a] for a in self.qadr])
        if self.planar:
            yaw = np.arctan2(R[1, 0], R[0, 0])
            q = np.concatenate([r_c[:2], [yaw], theta])
        else:
            a = m.jnt_qposadr[np.flatnonzero(m.jnt_type == 0)[0]]
            w, x, y, z = d.qpos[a + 3 : a + 7]
            q = np.concatenate([r_c, [x, y, z, w], theta])
        T, _ = self.T(d)
        v = np.linalg.lstsq(T, d.qvel, rcond=None)[0]
        np.testing.assert_allclose(T @ v, d.qvel, rtol=0, atol=1e-12)  # T is onto the robot's velocities
        assert q.shape == (robot.nq,)
        return q, v


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_dynamics_equal_mujoco(path: Path) -> None:
    """H (mj_fullM), C (qfrc_bias) and the accelerations with zero ctrl (qacc) at random states, 1e-9
    relative to the largest entry, joints matched by name."""
    robot = imported(path)
    m = space_model(path)
    d = mujoco.MjData(m)
    coordinates = Coordinates(robot, m)
    rng = np.random.default_rng(11)
    for _ in range(8):
        d.qpos[:] = random_qpos(m, rng)
        d.qvel[:] = rng.normal(size=m.nv)
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        q, v = coordinates.ours(d)
        T, Rc = coordinates.T(d)
        H_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, H_mj)
        w = v[2] * np.array([0.0, 0.0, 1.0]) if robot.kind == "planar" else v[3:6]
        dTv = np.zeros(m.nv)
        lin = np.cross(np.cross(w, Rc), w)
        if robot.kind == "planar":
            x, y, _ = coordinates.base_dofs
            dTv[x], dTv[y] = lin[0], lin[1]
        else:
            a = m.jnt_dofadr[np.flatnonzero(m.jnt_type == 0)[0]]
            dTv[a : a + 3] = lin
        H, C = T.T @ H_mj @ T, T.T @ (d.qfrc_bias + H_mj @ dTv)
        H_ours, C_ours = robot.mass_matrix(q), robot.bias_forces(q, v)
        assert np.max(np.abs(H_ours - H)) <= 1e-9 * np.max(np.abs(H))
        assert np.max(np.abs(C_ours - C)) <= 1e-9 * np.max(np.abs(C))
        ddq = np.linalg.lstsq(T, d.qacc - dTv, rcond=None)[0]
        ddq_ours = robot.forward_dynamics(q, v, np.zeros(robot.nv))
        assert np.max(np.abs(ddq_ours - ddq)) <= 1e-9 * np.max(np.abs(ddq))


# --- refused, located -------------------------------------------------------------------------------------


EXPECTED = {
    "mjcf_ball_joint": (8, "joint[shoulder]", "a ball joint is not supported"),
    "mjcf_equality": (18, "equality.joint", "remove it and the joints become independent DOFs"),
    "mjcf_missing_mesh": (4, "mesh[hull]", "MuJoCo refuses the model: Error opening file 'no_such_hull.stl'"),
    "mjcf_two_free_bodies": (13, "joint[target_free]", "several free bodies ('base', 'target')"),
    "mjcf_zero_mass": (8, "body[link1]", "mass and inertia of moving bodies must be larger than mjMINVAL"),
}


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_files_are_refused_at_their_element(path: Path) -> None:
    line, field, message = EXPECTED[path.stem]
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.path, problem.line, problem.field) == (str(path), line, field)
    assert message in problem.message


def test_every_bad_file_is_expected() -> None:
    assert sorted(p.stem for p in BAD) == sorted(EXPECTED)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_turning_planar_root_is_refused(tmp_path: Path) -> None:
    """A hinge before the slides: the slides would move along turning axes, not world x and y."""
    path = write(
        tmp_path,
        "hinge_first.xml",
        """<mujoco><worldbody>
  <body name="base"><joint name="yaw" axis="0 0 1"/><joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/><geom size="0.3"/>
    <body name="link" pos="0.3 0 0"><joint name="j1" axis="0 0 1"/><geom size="0.1"/></body>
  </body></worldbody></mujoco>""",
    )
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.line, problem.field) == (2, "body[base]")
    assert "then a hinge about world z" in problem.message


def test_a_moving_body_the_base_does_not_carry_is_refused(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "loose.xml",
        """<mujoco><worldbody>
  <body name="base"><freejoint/><geom size="0.3"/></body>
  <body name="door" pos="2 0 0"><joint name="hinge" axis="0 0 1"/><geom size="0.1"/></body>
</worldbody></mujoco>""",
    )
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.line, problem.field) == (3, "body[door]")
    assert "not carried by the base 'base'" in problem.message


def test_an_error_in_an_included_file_is_located_there(tmp_path: Path) -> None:
    write(
        tmp_path,
        "arm.xml",
        '<mujoco>\n  <body name="link" pos="0.3 0 0">\n    <joint name="elbow" type="ball"/><geom size="0.1"/>\n'
        "  </body>\n</mujoco>\n",
    )
    path = write(
        tmp_path,
        "main.xml",
        '<mujoco><worldbody><body name="base"><freejoint/><geom size="0.3"/>\n'
        '<include file="arm.xml"/></body></worldbody></mujoco>\n',
    )
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.path, problem.line, problem.column) == (str(tmp_path / "arm.xml"), 3, 5)


def test_a_syntax_error_is_located(tmp_path: Path) -> None:
    path = write(tmp_path, "broken.xml", "<mujoco>\n  <worldbody>\n</mujoco>\n")
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    assert caught.value.problems[0].line == 3


# --- through the command line -------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_file_refused_by_the_cli_located_nothing_written(cli: Cli, tmp_path: Path, path: Path) -> None:
    line, field, message = EXPECTED[path.stem]
    out = tmp_path / "robot.yaml"
    for args in (("import", path, "-o", out), ("validate", path)):
        problem = refused(cli.process(*args), path, out)
        assert (problem.line, problem.field) == (line, field) and message in problem.message, problem


def test_bad_files_through_the_cli_in_process(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "robot.yaml"
    for path in BAD:
        line, field, _ = EXPECTED[path.stem]
        problem = refused(cli("import", path, "-o", out), path, out)
        assert (problem.line, problem.field) == (line, field), problem


@pytest.mark.slow
def test_import_humanoid_end_to_end(cli: Cli, tmp_path: Path) -> None:
    """`spacectl import humanoid.xml -o x.yaml`: the robot file reads back to the robot the MJCF file gives,
    with one warning line for what is left out; `validate` takes the MJCF file too."""
    from spacectl import load_robot
    from spacectl.formats.tree_import import description_from_tree

    source, out = GYM / "humanoid.xml", tmp_path / "humanoid.yaml"
    ran = cli.process("import", source, "-o", out)
    assert ran.exit_code == 0, ran.output
    assert "3 arms [abdomen_z (11), right_shoulder1 (3), left_shoulder1 (3)], 17 joints (23 DOFs" in ran.stdout
    (warning,) = [line for line in ran.stderr.splitlines() if line.startswith("warning:")]
    assert warning.startswith(f"warning: {source}:1:1: mujoco: not in spacectl's model, left out: joint armature")
    assert load_robot(out).description == description_from_tree(read(source))
    ran = cli.process("validate", source)
    assert ran.exit_code == 0, ran.output


@pytest.mark.slow
def test_without_mujoco_one_located_line(cli: Cli, tmp_path: Path) -> None:
    """In a process where ``import mujoco`` fails (a shim package first on the path): one located line, exit 2,
    nothing written."""
    shim = tmp_path / "shim" / "mujoco"
    shim.mkdir(parents=True)
    (shim / "__init__.py").write_text("raise ImportError('mujoco is not installed (test shim)')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(shim.parent), os.environ.get("PYTHONPATH", "")])}
    path, out = GYM / "swimmer.xml", tmp_path / "swimmer.yaml"
    for args in (("import", path, "-o", out), ("validate", path)):
        problem = refused(cli.process(*args, env=env), path, out)
        assert problem.text == f"{path}:1:1: <root>: {MJCF_NEEDS_MUJOCO}"


# --- the round trip -----------------------------------------------------------------------------------------


def assert_same_dynamics(robot, again) -> None:
    """Two robots with the same DOF names (in any order) and base: the same H and C at random states."""
    n = robot.n_base
    assert sorted(again.dof_names) == sorted(robot.dof_names) and again.kind == robot.kind
    order = np.array([*range(n), *(again.dof_names.index(name) for name in robot.dof_names[n:])])
    nq_base = robot.nq - (robot.nv - n)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, robot.nq)
        if robot.kind == "spatial":
            q[3:7] /= np.linalg.norm(q[3:7])
        v = rng.normal(size=robot.nv)
        q_again = np.concatenate([q[:nq_base], np.empty(robot.nv - n)])
        q_again[nq_base + order[n:] - n] = q[nq_base:]
        v_again = np.empty(robot.nv)
        v_again[order] = v
        H, H_again = robot.mass_matrix(q), again.mass_matrix(q_again)[np.ix_(order, order)]
        C, C_again = robot.bias_forces(q, v), again.bias_forces(q_again, v_again)[order]
        assert np.max(np.abs(H_again - H)) <= 1e-9 * np.max(np.abs(H))
        assert np.max(np.abs(C_again - C)) <= 1e-9 * np.max(np.abs(C))


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_exported_robot_reads_back_to_the_same_dynamics(path: Path, tmp_path: Path) -> None:
    """``robot_to_mjcf`` (what ``spacectl mjcf`` writes) of an imported robot, read again: the same H and C
    at random states, joints matched by name. The multi-joint bodies go out as multi-joint bodies (a massless
    link's joint in its child's body) and come back as massless links."""
    from spacectl.formats.mjcf import robot_to_mjcf

    robot = imported(path)
    out = tmp_path / "exported.xml"
    out.write_text(robot_to_mjcf(robot.description))
    exported = mujoco.MjModel.from_xml_path(str(out))
    massless = [i for arm in robot.description.arms for i, link in enumerate(arm.links) if link.inertial.mass == 0]
    assert exported.nbody == 2 + sum(len(arm.links) for arm in robot.description.arms) - len(massless)
    assert_same_dynamics(robot, imported(out))


@pytest.mark.slow
def test_round_trip_through_spacectl_mjcf(cli: Cli, tmp_path: Path) -> None:
    """`spacectl import humanoid.xml`, `spacectl mjcf` of the robot file, `spacectl import` of that: the same
    dynamics as the humanoid read directly."""
    from spacectl import load_robot

    first, xml, second = tmp_path / "humanoid.yaml", tmp_path / "again.xml", tmp_path / "again.yaml"
    for args in (
        ("import", GYM / "humanoid.xml", "-o", first),
        ("mjcf", first, "-o", xml),
        ("import", xml, "-o", second),
    ):
        ran = cli.process(*args)
        assert ran.exit_code == 0, ran.output
    assert_same_dynamics(imported(GYM / "humanoid.xml"), load_robot(second))


def test_load_robot_takes_an_mjcf_file() -> None:
    """``spacectl.load_robot`` (and a scenario's ``robot:``) reads an ``.xml`` file through the same reader."""
    from spacectl import load_robot
    from spacectl.formats.tree_import import description_from_tree

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        robot = load_robot(GYM / "swimmer.xml")
    assert robot.kind == "planar" and robot.dof_names[robot.n_base :] == ("motor1_rot", "motor2_rot")
    assert robot.description == description_from_tree(read(GYM / "swimmer.xml"))


def test_a_free_joint_below_the_top_level_is_refused_where_mujoco_says(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "nested_free.xml",
        """<mujoco><worldbody>
  <body name="base"><freejoint/><geom size="0.3"/>
    <body name="loose" pos="1 0 0"><freejoint name="loose_free"/><geom size="0.1"/></body>
  </body></worldbody></mujoco>""",
    )
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.line, problem.column, problem.field) == (3, 5, "body[loose]")
    assert problem.message == "MuJoCo refuses the model: free joint can only be used on top level"


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ('<mujoco>\n  <worldbody>\n    <include file="nothere.xml"/>\n  </worldbody>\n</mujoco>\n', (3, 5, "include"),
         "Error opening file 'nothere.xml'"),
        ('<mujoco>\n  <worldbody>\n    <body name="b"><joint type="hinge" axis="0 0 0"/><geom size="1"/></body>\n'
         "  </worldbody>\n</mujoco>\n", (3, 20, "joint"), "axis too small in joint"),
    ],
    ids=["missing_include", "unnamed_element"],
)  # fmt: skip
def test_mujoco_errors_located_at_the_element_it_means(tmp_path: Path, text: str, where: tuple, message: str) -> None:
    """MuJoCo names an element by its tag and line, or by an empty name and its line: found by line and tag."""
    path = write(tmp_path, "model.xml", text)
    with pytest.raises(SpacectlFileError) as caught:
        read(path)
    (problem,) = caught.value.problems
    assert (problem.line, problem.column) == where[:2] and problem.field.startswith(where[2])
    assert problem.message == f"MuJoCo refuses the model: {message}"
