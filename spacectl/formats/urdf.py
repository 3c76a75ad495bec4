"""Export a robot file as URDF, for Pinocchio and RViz (cross-checks and visualisation).

MuJoCo refuses the planar base's massless slider links: :mod:`spacectl.formats.mjcf` is the export for MuJoCo.

Tree (link names; joint names in parentheses):

* planar base: ``world`` -(``base_x``, prismatic x)-> ``base_x_link`` -(``base_y``, prismatic y)->
  ``base_y_link`` -(``base_yaw``, revolute z)-> ``base``; the two slider links are massless, so Pinocchio's
  q and v for these joints are exactly spacectl's [x, y, yaw] and [vx, vy, wz].
* spatial base: ``world`` -(``base_free``, floating)-> ``base``. Pinocchio turns a URDF ``floating`` joint
  into a free flyer, so ``pin.buildModelFromUrdf(path)`` is enough (q = [x, y, z, qx, qy, qz, qw, theta] as
  in spacectl; v = [R^T v0, R^T w0, dtheta], body frame). With ``floating_joint=False`` the ``world`` link and
  the floating joint are left out and the base is the root: load that with
  ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``.
* each arm: ``base`` -(``mount<k>_<arm>``, fixed = the mount)-> ``<arm>_link0`` (the mount frame, DH frame
  0), then link i (1-based) is ``<arm>_link<i>``, moved by a joint named as its DOF (``<arm>_j<i>`` unless
  the link names it) from its parent's link (``<arm>_link0`` for a link on the mount), so a branched arm is
  a URDF tree; each tip is ``<tip>_tip``, fixed (``<tip>_tip_joint``) to its link (a sole tip is named after
  its arm: ``<arm>_tip``).

The frame of ``<arm>_link<i>`` is link i's frame (DH frame i). Joint i's ``<origin>`` is the link's placement,
for a DH link the fixed part of the modified DH step, Rx(alpha) Tx(a) Rz(offset) Tz(d) (Rz(offset) and Tz(d)
commute with a DH joint's Rz(theta)), and its type and ``<axis>`` are the link's joint (revolute about z
unless the file says otherwise), as in :func:`spacectl.model.tree.pack`. Inertials sit at the CoM with the
inertia about the CoM in the link frame (``overrides`` as in ``pack``). The writers take the model's
:class:`~spacectl.model.description.RobotDescription` (``robot.description``) or a validated robot file.

DOF order: urdfdom visits a link's children sorted by joint *name*, so the fixed mount joints carry the arm's
index, zero-padded (``mount0_arm1``, ``mount1_arm2``, ...): Pinocchio's joint order is then spacectl's DOF
order whatever the arm names, for serial arms. Within a branched arm Pinocchio goes depth first, the children
of a link by joint name, which need not be the arm's list order: match its joints by name. Joints get wide
position limits (+-1e4 rad or m), effort and velocity limits of 1e9 and no damping or friction, so only the
rigid-body dynamics remain.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from ..model.description import ArmDescription, Overrides, RobotDescription
from ..model.spatial import rot_rpy
from ..schema.robot import RobotFile
from .robot_yaml import robot_description

__all__ = ["description_of", "link_inertial", "robot_to_urdf", "urdf_rpy", "xml_number", "xml_vector"]

_POSITION_LIMIT = 1e4
_EFFORT_LIMIT = 1e9
_VELOCITY_LIMIT = 1e9


def urdf_rpy(R: np.ndarray) -> np.ndarray:
    """Fixed-axis roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll), accurate also at pitch = +-90 deg.

    Roll is taken from the third row; yaw then from R Rx(roll)^T Ry(pitch)^T, which is a rotation about z
    to machine precision even where roll alone is ill-determined (gimbal lock).
    """
    pitch = math.atan2(-R[2, 0], math.hypot(R[2, 1], R[2, 2]))
    roll = math.atan2(R[2, 1], R[2, 2]) if math.hypot(R[2, 1], R[2, 2]) > 1e-12 else 0.0
    Rz = R @ rot_rpy(roll, pitch, 0.0).T
    yaw = math.atan2(Rz[1, 0], Rz[0, 0])
    return np.array([roll, pitch, yaw])


def xml_number(x: float) -> str:
    """Shortest text that reads back as the same double (no negative zero)."""
    return repr(float(x) + 0.0)


def xml_vector(v) -> str:
    """Numbers separated by spaces, each as :func:`xml_number`."""
    return " ".join(xml_number(x) for x in v)


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=xml_vector(T[:3, 3]), rpy=xml_vector(urdf_rpy(T[:3, :3])))


def _link(root: ET.Element, name: str, inertial: tuple[float, np.ndarray, np.ndarray] | None = None) -> None:
    """A link; ``inertial`` = (mass, CoM in the link frame, inertia about the CoM in the link frame)."""
    link = ET.SubElement(root, "link", name=name)
    if inertial is None:
        return
    mass, com, I = inertial
    el = ET.SubElement(link, "inertial")
    ET.SubElement(el, "origin", xyz=xml_vector(com), rpy="0.0 0.0 0.0")
    ET.SubElement(el, "mass", value=xml_number(mass))
    names = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    ET.SubElement(el, "inertia", {k: xml_number(I[i, j]) for k, (i, j) in names.items()})


def _joint(
    root: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    T: np.ndarray | None = None,
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> None:
    """A joint of URDF type ``kind`` at pose ``T`` (child frame at zero joint value, in the parent frame)."""
    joint = ET.SubElement(root, "joint", name=name, type=kind)
    if T is not None:
        _origin(joint, T)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if kind in ("revolute", "prismatic"):
        ET.SubElement(joint, "axis", xyz=xml_vector(axis))
        lim = {"lower": -_POSITION_LIMIT, "upper": _POSITION_LIMIT, "effort": _EFFORT_LIMIT}
        ET.SubElement(joint, "limit", {k: xml_number(v) for k, v in lim.items()}, velocity=xml_number(_VELOCITY_LIMIT))


def description_of(robot: RobotDescription | RobotFile) -> RobotDescription:
    """The model's description of what the writers are given."""
    return robot if isinstance(robot, RobotDescription) else robot_description(robot)


def _base(root: ET.Element, robot: RobotDescription, floating_joint: bool) -> None:
    """The base link and the joints that carry it (planar: x, y, yaw; spatial: floating)."""
    inertial = (robot.base.mass, robot.base.com, robot.base.inertia)
    if robot.kind == "planar":
        _link(root, "world")
        _joint(root, "base_x", "prismatic", "world", "base_x_link", axis=(1.0, 0.0, 0.0))
        _link(root, "base_x_link")
        _joint(root, "base_y", "prismatic", "base_x_link", "base_y_link", axis=(0.0, 1.0, 0.0))
        _link(root, "base_y_link")
        _joint(root, "base_yaw", "revolute", "base_y_link", "base")
    elif floating_joint:
        _link(root, "world")
        _joint(root, "base_free", "floating", "world", "base")
    _link(root, "base", inertial)


def link_inertial(arm: ArmDescription, i: int, overrides: Overrides) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, CoM in the link frame, inertia about the CoM in the link frame) of link ``i`` (1-based) of
    ``arm``, with ``overrides`` as in :func:`spacectl.model.tree.pack`."""
    body = arm.links[i - 1].inertial.replaced(overrides.get((arm.name, i), {}))
    return body.mass, body.com, body.inertia


def _arm(root: ET.Element, tag: str, arm: ArmDescription, overrides: Overrides) -> None:
    """An arm: mount, one joint (named as the DOF) and link per link, each from its parent's link, and a fixed
    frame per tip."""
    name = arm.name
    _joint(root, f"mount{tag}_{name}", "fixed", "base", f"{name}_link0", arm.mount)
    _link(root, f"{name}_link0")
    frames = [f"{name}_link{i}" for i in range(1, len(arm.links) + 1)]
    for i, (link, p, joint) in enumerate(zip(arm.links, arm.parents, arm.joint_names, strict=True)):
        parent = f"{name}_link0" if p < 0 else frames[p]
        _joint(root, joint, link.joint, parent, frames[i], link.placement, axis=tuple(link.axis))
        _link(root, frames[i], link_inertial(arm, i + 1, overrides))
    for tip in arm.tips:
        _joint(root, f"{tip.name}_tip_joint", "fixed", frames[tip.link], f"{tip.name}_tip", tip.pose)
        _link(root, f"{tip.name}_tip")


def _check_unique(root: ET.Element) -> None:
    for tag in ("link", "joint"):
        names = [el.get("name") for el in root.iter(tag)]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"robot file gives duplicate URDF {tag} names: {', '.join(dup)}")


def robot_to_urdf(
    robot: RobotDescription | RobotFile, overrides: Overrides | None = None, *, floating_joint: bool = True
) -> str:
    """The URDF text of a robot (see the module docstring for the tree and the conventions).

    ``overrides`` maps (arm, 1-based link) to replacement ``mass`` / ``com`` / ``inertia``, as in ``pack``.
    ``floating_joint=False`` leaves a spatial base unattached (for a free-flyer root joint given at load).
    """
    overrides = overrides or {}
    robot = description_of(robot)
    root = ET.Element("robot", name=robot.name)
    _base(root, robot, floating_joint)
    width = len(str(len(robot.arms) - 1))
    for k, arm in enumerate(robot.arms):
        _arm(root, f"{k:0{width}d}", arm, overrides)
    _check_unique(root)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
