"""Any robot file, told by its name and content: the YAML robot file (:mod:`.robot_yaml`), one whose arms
come from URDF or MJCF files (:mod:`.robot_compose`), or a URDF (``.urdf``) or MJCF (``.xml``) file itself
(:mod:`.robot_import`), every problem at its line of the file that has it. What ``spacectl.load_robot``, a
scenario's ``robot:`` and the commands read a robot file with."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..files.errors import expect_kind, validate_data, validate_model
from ..files.yamlio import Located, load_yaml
from ..schema.robot import RobotFile
from .robot_compose import compose, has_file_arms
from .robot_import import import_robot, is_tree_file
from .robot_yaml import robot_description

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["load_robot", "load_robot_file", "robot_file_and_data", "robot_from_located"]


def load_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Load and validate a robot file; a URDF or MJCF file through the robot-file mapping it converts to."""
    if is_tree_file(path):
        return import_robot(path).spec
    return robot_from_located(load_yaml(path), path)


def robot_from_located(located: Located, path: str | os.PathLike[str]) -> RobotFile:
    """A loaded robot file, validated (one line if it is another kind of file)."""
    return robot_file_and_data(located, path)[0]


def robot_file_and_data(located: Located, path: str | os.PathLike[str]) -> tuple[RobotFile, dict]:
    """A loaded robot file, validated, and its data with its arms read from URDF or MJCF files expanded:
    what a scenario inlines."""
    expect_kind(located, path, "robot")
    if has_file_arms(located.data):
        data, where = compose(located, path)
        return validate_data(RobotFile, data, where), data
    return validate_model(RobotFile, located, path), located.data


def load_robot(path: str | os.PathLike[str]) -> Robot:
    """Load and validate a robot file (YAML, URDF or MJCF) into a :class:`~spacectl.model.robot.Robot`
    (errors name file:line:column and the field). The kernels are imported here, not by reading the file alone."""
    from ..model.robot import Robot

    return Robot(robot_description(load_robot_file(path)))
