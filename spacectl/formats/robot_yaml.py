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
from ..model.description import ArmDescription, Inertial, LinkDescription, RobotDescription, dh_transform, rot_rpy

if TYPE_CHECKING:
    from ..model.robot import Robot
from ..schema.robot import ArmSpec, LinkSpec, RobotFile, TipSpec

__all__ = ["dh_step", "load_robot", "load_robot_file", "mount_transform", "robot_description", "robot_from_located"]


def load_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Load and validate a robot file."""
    return robot_from_located(load_yaml(path), path)


def robot_from_located(located: Located, path: str | os.PathLike[str]) -> RobotFile:
    """A loaded robot file, validated (one line if it is another kind of file)."""
    expect_kind(located, path, "robot")
    return validate_model(RobotFile, located, path)


def mount_transform(arm: ArmSpec) -> np.ndarray:
    """Pose of an arm's DH frame 0 in the base frame, R = Rz(y) Ry(p) Rx(r)."""
    T = np.eye(4)
    T[:3, :3] = rot_rpy(*np.radians(arm.mount.rpy_deg))
    T[:3, 3] = arm.mount.position
    return T


def dh_step(step: LinkSpec | TipSpec) -> np.ndarray:
    """The fixed part of a modified DH step, Rx(alpha) Tx(a) Rz(offset) Tz(d) (joint angle zero)."""
    return dh_transform(math.radians(step.alpha_deg), step.a, step.d, math.radians(step.offset_deg))


def _link(link: LinkSpec) -> LinkDescription:
    inertial = Inertial(link.mass, link.com, link.inertia.matrix())
    if link.joint is None:
        return LinkDescription(dh_step(link), inertial)
    return LinkDescription(dh_step(link), inertial, link.joint.type, link.joint.unit_axis())


def robot_description(spec: RobotFile) -> RobotDescription:
    """The model's description of a validated robot file: each link placed by its DH step (the first by the
    arm's mount too), moved by its joint (revolute about z unless the link names another)."""
    arms = tuple(
        ArmDescription(name, mount_transform(arm), tuple(_link(link) for link in arm.links), dh_step(arm.tip))
        for name, arm in spec.arms.items()
    )
    base = Inertial(spec.base.mass, np.zeros(3), spec.base.inertia.matrix())
    return RobotDescription(spec.name, spec.base.kind, base, arms)


def load_robot(path: str | os.PathLike[str]) -> Robot:
    """Load and validate a robot file into a :class:`~spacectl.model.robot.Robot` (errors name
    file:line:column and the field). The kernels are imported here, not by reading the file alone."""
    from ..model.robot import Robot

    return Robot(robot_description(load_robot_file(path)))
