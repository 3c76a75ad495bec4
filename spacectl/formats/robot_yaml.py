"""Robot files (``scenarios/robots/*.yaml``): read (:mod:`spacectl.files.yamlio`), told apart from other kinds of
file and validated against their schema (:mod:`spacectl.schema.robot`), every problem located, and turned into
the model's plain :class:`~spacectl.model.description.RobotDescription` (:func:`robot_description`)."""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from ..files.errors import expect_kind, validate_model
from ..files.yamlio import Located, load_yaml
from ..model.description import (
    ArmDescription,
    Inertial,
    LinkDescription,
    RobotDescription,
    TipDescription,
    dh_transform,
    rot_rpy,
)

if TYPE_CHECKING:
    from ..model.robot import Robot
from ..schema.robot import ArmSpec, LinkSpec, NamedTipSpec, RobotFile, TipSpec

__all__ = ["dh_step", "load_robot", "load_robot_file", "mount_transform", "robot_description", "robot_from_located"]


def load_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Load and validate a robot file; a URDF (``.urdf``) or MJCF (``.xml``) file through the mapping it
    converts to (:func:`spacectl.formats.robot_import.import_robot`), its problems at the file's lines."""
    from .robot_import import import_robot, is_tree_file

    if is_tree_file(path):
        return import_robot(path).spec
    return robot_from_located(load_yaml(path), path)


def robot_from_located(located: Located, path: str | os.PathLike[str]) -> RobotFile:
    """A loaded robot file, validated (one line if it is another kind of file)."""
    expect_kind(located, path, "robot")
    return validate_model(RobotFile, located, path)


def mount_transform(arm: ArmSpec) -> np.ndarray:
    """Pose of an arm's mount frame (DH frame 0) in the base frame: its origin, or R = Rz(y) Ry(p) Rx(r)."""
    if arm.mount.origin is not None:
        return arm.mount.origin.transform()
    T = np.eye(4)
    T[:3, :3] = rot_rpy(*np.radians(arm.mount.rpy_deg))
    T[:3, 3] = arm.mount.position
    return T


def dh_step(step: LinkSpec | TipSpec | NamedTipSpec) -> np.ndarray:
    """The fixed placement of a frame: its origin, or the fixed part of a modified DH step, Rx(alpha) Tx(a)
    Rz(offset) Tz(d) (joint angle zero)."""
    if step.origin is not None:
        return step.origin.transform()
    return dh_transform(math.radians(step.alpha_deg), step.a, step.d, math.radians(step.offset_deg))


def _link(link: LinkSpec, parent: int) -> LinkDescription:
    inertial = Inertial(link.mass, link.com, link.inertia.matrix())
    joint = ("revolute", (0.0, 0.0, 1.0)) if link.joint is None else (link.joint.type, link.joint.unit_axis())
    return LinkDescription(dh_step(link), inertial, *joint, parent=parent, name=link.name)


def _arm(name: str, arm: ArmSpec) -> ArmDescription:
    links = tuple(_link(link, p) for link, p in zip(arm.links, arm.parents(name), strict=True))
    if arm.tips is None:
        return ArmDescription(name, mount_transform(arm), links, dh_step(arm.tip))
    where = arm.tip_links(name)
    tips = tuple(TipDescription(tip, where[tip], dh_step(spec)) for tip, spec in arm.tips.items())
    return ArmDescription(name, mount_transform(arm), links, tips)


def robot_description(spec: RobotFile) -> RobotDescription:
    """The model's description of a validated robot file: each link placed by its DH step or origin (in its
    parent's frame, the arm's mount frame for a link on the mount), moved by its joint (revolute about z
    unless the link names another), its end effectors on their links."""
    arms = tuple(_arm(name, arm) for name, arm in spec.arms.items())
    base = Inertial(spec.base.mass, np.zeros(3), spec.base.inertia.matrix())
    return RobotDescription(spec.name, spec.base.kind, base, arms)


def load_robot(path: str | os.PathLike[str]) -> Robot:
    """Load and validate a robot file (or a URDF or MJCF file) into a :class:`~spacectl.model.robot.Robot`
    (errors name file:line:column and the field). The kernels are imported here, not by reading the file alone."""
    from ..model.robot import Robot

    return Robot(robot_description(load_robot_file(path)))
