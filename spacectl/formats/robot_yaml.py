"""Robot files (``scenarios/robots/*.yaml``): read (:mod:`spacectl.files.yamlio`), told apart from other kinds of
file and validated against their schema (:mod:`spacectl.schema.robot`), every problem located."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..files.errors import expect_kind, validate_model
from ..files.yamlio import Located, load_yaml

if TYPE_CHECKING:
    from ..model.robot import Robot
from ..schema.robot import RobotFile

__all__ = ["load_robot", "load_robot_file", "robot_from_located"]


def load_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Load and validate a robot file."""
    return robot_from_located(load_yaml(path), path)


def robot_from_located(located: Located, path: str | os.PathLike[str]) -> RobotFile:
    """A loaded robot file, validated (one line if it is another kind of file)."""
    expect_kind(located, path, "robot")
    return validate_model(RobotFile, located, path)


def load_robot(path: str | os.PathLike[str]) -> Robot:
    """Load and validate a robot file into a :class:`~spacectl.model.robot.Robot` (errors name
    file:line:column and the field). The kernels are imported here, not by reading the file alone."""
    from ..model.robot import Robot

    return Robot(load_robot_file(path))
