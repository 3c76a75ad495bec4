"""Robot files (``scenarios/robots/*.yaml``): read (:mod:`spacectl.files.yamlio`), told apart from other kinds of
file and validated against their schema (:mod:`spacectl.schema.robot`), every problem located."""

from __future__ import annotations

import os

from ..files.errors import expect_kind, validate_model
from ..files.yamlio import Located, load_yaml
from ..schema.robot import RobotFile

__all__ = ["load_robot_file", "robot_from_located"]


def load_robot_file(path: str | os.PathLike[str]) -> RobotFile:
    """Load and validate a robot file."""
    return robot_from_located(load_yaml(path), path)


def robot_from_located(located: Located, path: str | os.PathLike[str]) -> RobotFile:
    """A loaded robot file, validated (one line if it is another kind of file)."""
    expect_kind(located, path, "robot")
    return validate_model(RobotFile, located, path)
