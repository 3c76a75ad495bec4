"""Export a robot file as MJCF, MuJoCo's own format, with settings that keep spacectl's dynamics exact.

Tree (body names; joint names in parentheses), DH frames and inertials as in :mod:`spacectl.formats.urdf`:

* base: one body ``base`` at the base CoM, the only body of the base. A planar base moves on three joints of
  that body, ``base_x`` (slide x), ``base_y`` (slide y), ``base_yaw`` (hinge z), applied in that order, so
  MuJoCo's qpos and qvel for them are spacectl's [x, y, yaw] and [vx, vy, wz] (no massless slider bodies,
  which MuJoCo refuses). A spatial base is a free joint ``base_free``: qpos = [x, y, z, qw, qx, qy, qz]
  (spacectl: [x, y, z, qx, qy, qz, qw]) and qvel = [v0, R^T w0] (linear velocity of the base origin = CoM,
  inertial; angular velocity in the base frame; spacectl's w0 is inertial).
* each arm: ``<arm>_link<i>`` bodies, each inside its parent link's body (in ``base`` for a link on the
  mount, placed by the mount and its placement), so a branched arm is an MJCF tree; one joint each, named
  as its DOF (``<arm>_j<i>`` unless the link names it): a hinge about the link's joint axis, z for a DH
  joint, or a slide along it. A massless link (zero mass and inertia) with one child and no tip is no body:
  its joint goes first into its child's body (several joints in one body, as MuJoCo allows and refuses a
  massless moving body). Sites ``<arm>_link0`` (the mount frame, in ``base``) and ``<tip>_tip`` for each
  end effector, in its link (``<arm>_tip`` for an arm's sole tip). MuJoCo's joints go depth first through
  the bodies, which for a branched arm need not be the arm's list order: match them by name (the
  actuators are in spacectl's DOF order).
* actuators: a ``motor`` per slide and hinge joint (gear 1, unlimited), so ``ctrl`` is F for a planar robot
  and tau (a force for a slide) for the arms. A spatial base's F_B (force at the CoM and moment about it,
  inertial) is ``xfrc_applied`` of body ``base``.

Settings for exact rigid-body dynamics: zero gravity, contacts disabled and visual geoms that collide with
nothing (``contype = conaffinity = 0``) and add no mass (``inertiafromgeom="false"``), no armature, damping,
friction loss, stiffness or joint limits, the RK4 integrator, inertias taken as given (no balancing or
lower bounds). Angles in radians.

MuJoCo refuses a model with a moving body (every body here: each has a joint) whose mass or a principal
moment of inertia is below mjMINVAL (1e-15: "mass and inertia of moving bodies must be larger than
mjMINVAL"). Such a robot is refused here, each body named (:func:`mujoco_problems`), rather than written
with bounded masses that would change its dynamics.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from ..model.description import ArmDescription, Overrides, RobotDescription
from ..model.spatial import rot_to_quat
from ..schema.robot import RobotFile
from .urdf import description_of, link_inertial, xml_number, xml_vector

__all__ = ["DEFAULT_TIMESTEP", "MJMINVAL", "MujocoLimitError", "mujoco_problems", "robot_to_mjcf"]

DEFAULT_TIMESTEP = 0.001  # s; the paper's control period
_GEOM_RADIUS = 0.02  # m, visual only
MJMINVAL = 1e-15
"""MuJoCo's mjMINVAL: the least mass (kg) and principal moment of inertia (kg m^2) of a moving body."""

Location = tuple[str | int, ...]


class MujocoLimitError(ValueError):
    """A robot MuJoCo would not load; ``problems``: (location in the robot file, message) of each body."""

    def __init__(self, problems: list[tuple[Location, str]]) -> None:
        super().__init__("; ".join(f"{'.'.join(map(str, loc))}: {message}" for loc, message in problems))
        self.problems = problems


def _moments(inertia: np.ndarray) -> np.ndarray:
    """The principal moments MuJoCo checks: a diagonal inertia's diagonal as written (``diaginertia``), else
    the eigenvalues of the full tensor (``fullinertia``)."""
    if np.count_nonzero(inertia - np.diag(np.diag(inertia))) == 0:
        return np.diag(inertia).copy()
    return np.linalg.eigvalsh(inertia)


def mujoco_problems(
    robot: RobotDescription | RobotFile, overrides: Overrides | None = None
) -> list[tuple[Location, str]]:
    """(location in the robot file, message) of each body whose mass or a principal moment of inertia is below
    :data:`MJMINVAL`, which MuJoCo refuses in a moving body; none for a robot it loads."""
    overrides = overrides or {}
    robot = description_of(robot)
    bodies: list[tuple[Location, str, float, np.ndarray]] = [(("base",), "base", robot.base.mass, robot.base.inertia)]
    for arm in robot.arms:
        for i, host in enumerate(_hosts(arm, overrides)):
            if host == i:  # a massless link between two joints is no body of its own
                mass, _, inertia = link_inertial(arm, i + 1, overrides)
                bodies.append((("arms", arm.name, "links", i), f"{arm.name}_link{i + 1}", mass, inertia))
    problems: list[tuple[Location, str]] = []
    for loc, name, mass, inertia in bodies:
        where = f"MuJoCo refuses a moving body (MJCF body {name!r})"
        if mass < MJMINVAL:
            problems.append(((*loc, "mass"), f"{where} lighter than mjMINVAL = {MJMINVAL:g} kg (got {mass:g} kg)"))
        moments = _moments(inertia)
        if moments.min() < MJMINVAL:
            shown = ", ".join(f"{m:.3g}" for m in moments)
            problems.append(
                ((*loc, "inertia"), f"{where} with a principal moment of inertia below mjMINVAL = {MJMINVAL:g} "
                 f"kg m^2 (its moments: {shown} kg m^2)")
            )  # fmt: skip
    return problems


def _pose(T: np.ndarray) -> dict[str, str]:
    """MJCF ``pos`` and ``quat`` (w x y z) attributes of a homogeneous transform."""
    x, y, z, w = rot_to_quat(T[:3, :3])
    return {"pos": xml_vector(T[:3, 3]), "quat": xml_vector([w, x, y, z])}


def _inertial(body: ET.Element, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    """Mass, CoM and inertia about the CoM in the body frame (``fullinertia`` unless it is diagonal)."""
    attrs = {"pos": xml_vector(com), "mass": xml_number(mass)}
    if np.count_nonzero(inertia - np.diag(np.diag(inertia))) == 0:
        attrs["diaginertia"] = xml_vector(np.diag(inertia))
    else:
        attrs["fullinertia"] = xml_vector([inertia[0, 0], inertia[1, 1], inertia[2, 2], *inertia[[0, 0, 1], [1, 2, 2]]])
    ET.SubElement(body, "inertial", attrs)


def _segment(body: ET.Element, end: np.ndarray) -> None:
    """A visual capsule from the body origin to ``end`` (body frame), if the two are apart."""
    if np.linalg.norm(end) > 1e-9:
        ET.SubElement(
            body, "geom", type="capsule", fromto=xml_vector([0.0, 0.0, 0.0, *end]), size=xml_number(_GEOM_RADIUS)
        )


def _base(worldbody: ET.Element, robot: RobotDescription) -> tuple[ET.Element, list[str]]:
    """The base body and its joints; returns the body and the names of the joints that get a motor."""
    base = ET.SubElement(worldbody, "body", name="base", pos="0.0 0.0 0.0")
    if robot.kind == "planar":
        motors = ["base_x", "base_y", "base_yaw"]
        for name, kind, axis in zip(motors, ("slide", "slide", "hinge"), ("1 0 0", "0 1 0", "0 0 1"), strict=True):
            ET.SubElement(base, "joint", name=name, type=kind, axis=axis, pos="0 0 0")
    else:
        motors = []
        ET.SubElement(base, "freejoint", name="base_free")
    _inertial(base, robot.base.mass, robot.base.com, robot.base.inertia)
    ET.SubElement(base, "geom", type="sphere", size=xml_number(2 * _GEOM_RADIUS))
    return base, motors


_MJCF_JOINT = {"revolute": "hinge", "prismatic": "slide"}


def _hosts(arm: ArmDescription, overrides: Overrides) -> list[int]:
    """The link whose MJCF body carries each link's joint: itself, or, for a massless link (zero mass and
    inertia) with one child and no tip, its child's host (MuJoCo refuses a massless moving body, and several
    joints in one body are the same motion: the form an MJCF body with several joints is imported in)."""
    parents, n = arm.parents, len(arm.links)
    children = [[c for c in range(n) if parents[c] == i] for i in range(n)]
    on_tips = {tip.link for tip in arm.tips}
    host = list(range(n))
    for i in range(n - 1, -1, -1):
        mass, _, inertia = link_inertial(arm, i + 1, overrides)
        if mass == 0.0 and not inertia.any() and len(children[i]) == 1 and i not in on_tips:
            host[i] = host[children[i][0]]
    return host


def _arm(base: ET.Element, arm: ArmDescription, overrides: Overrides) -> list[str]:
    """An arm's link bodies (each in its parent's body), joints and sites; returns its joint names (DOF order).

    A massless link's joint goes into its host's body (:func:`_hosts`), placed and turned into that body's
    frame: with M the host frame's pose in the link's frame, the joint sits at M^-1 0 about R_M^T axis, and
    the host body at the chain's placements multiplied out; MuJoCo applies a body's joints in order, each in
    the frame the ones before it moved, which is the chain's motion."""
    name, parents, names = arm.name, arm.parents, arm.joint_names
    ET.SubElement(base, "site", name=f"{name}_link0", **_pose(arm.mount))
    host = _hosts(arm, overrides)
    bodies: dict[int, ET.Element] = {}
    in_host: dict[int, np.ndarray] = {}  # M: the host's frame in link i's frame
    for i in range(len(arm.links) - 1, -1, -1):
        child = next((c for c in range(len(arm.links)) if parents[c] == i), None)
        in_host[i] = np.eye(4) if host[i] == i else arm.links[child].placement @ in_host[child]
    for i, link in enumerate(arm.links):
        p = parents[i]
        if p >= 0 and host[p] == host[i]:
            continue  # the body was made at the top of the chain
        parent = base if p < 0 else bodies[host[p]]
        T = (arm.mount @ link.placement if p < 0 else link.placement) @ in_host[i]
        _segment(parent, T[:3, 3])
        bodies[host[i]] = ET.SubElement(parent, "body", name=f"{name}_link{host[i] + 1}", **_pose(T))
    for i, link in enumerate(arm.links):
        M = in_host[i]
        pos, axis = -M[:3, :3].T @ M[:3, 3], M[:3, :3].T @ link.axis
        attrs = {"name": names[i], "type": _MJCF_JOINT[link.joint], "axis": xml_vector(axis)}
        ET.SubElement(bodies[host[i]], "joint", attrs, pos=xml_vector(pos) if host[i] != i else "0 0 0")
    for i in sorted(set(host)):
        _inertial(bodies[i], *link_inertial(arm, i + 1, overrides))
    for tip in arm.tips:
        _segment(bodies[tip.link], tip.pose[:3, 3])
        ET.SubElement(bodies[tip.link], "site", name=f"{tip.name}_tip", **_pose(tip.pose))
    return list(names)


def robot_to_mjcf(
    robot: RobotDescription | RobotFile, overrides: Overrides | None = None, *, timestep: float = DEFAULT_TIMESTEP
) -> str:
    """The MJCF text of a robot (see the module docstring for the tree and the settings).

    ``overrides`` maps (arm, 1-based link) to replacement ``mass`` / ``com`` / ``inertia``, as in ``pack``;
    ``timestep`` is MuJoCo's RK4 step (s). Raises :class:`MujocoLimitError` for a robot MuJoCo would not load
    (:func:`mujoco_problems`).
    """
    overrides = overrides or {}
    robot = description_of(robot)
    if problems := mujoco_problems(robot, overrides):
        raise MujocoLimitError(problems)
    root = ET.Element("mujoco", model=robot.name)
    compiler = {"angle": "radian", "autolimits": "true", "inertiafromgeom": "false", "balanceinertia": "false"}
    ET.SubElement(root, "compiler", compiler, boundmass="0", boundinertia="0")
    option = ET.SubElement(root, "option", timestep=xml_number(timestep), integrator="RK4", gravity="0 0 0")
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", armature="0", damping="0", frictionloss="0", stiffness="0", limited="false")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", density="0")
    ET.SubElement(default, "motor", ctrllimited="false", forcelimited="false", gear="1")
    base, motors = _base(ET.SubElement(root, "worldbody"), robot)
    for arm in robot.arms:
        motors += _arm(base, arm, overrides)
    actuator = ET.SubElement(root, "actuator")
    for joint in motors:
        ET.SubElement(actuator, "motor", name=joint, joint=joint)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"
