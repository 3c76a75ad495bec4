"""The neutral kinematic tree that a URDF or an MJCF file is read into (:mod:`spacectl.formats.urdf_read`,
:mod:`spacectl.formats.mjcf_read`), before :mod:`spacectl.formats.tree_import` turns it into a
:class:`~spacectl.model.description.RobotDescription`.

Links are bodies (their inertial in their own frame, None when massless); joints connect a parent link to a
child link, the child's frame at ``origin`` in the parent's frame at zero joint value, moving about or along
``axis`` (a unit vector in the child's frame, as in URDF). Every link and joint keeps the line (and column)
where the file writes it, so that a problem found in the tree is reported in the source file.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..files.errors import Problem
from ..model.description import Inertial

__all__ = [
    "FILE_JOINT_TYPES",
    "MOVING_JOINT_TYPES",
    "FileJoint",
    "FileJointType",
    "FileLink",
    "FileTree",
    "RobotFileWarning",
    "warn_leniency",
]

FileJointType = Literal["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "ball"]
FILE_JOINT_TYPES: tuple[FileJointType, ...] = (
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "ball",
)
MOVING_JOINT_TYPES = frozenset({"revolute", "continuous", "prismatic"})
"""The joints an arm may have (one DOF each); the others are fixed, or a base's joints."""


class RobotFileWarning(UserWarning):
    """Something a robot file does that its format's letter forbids but its main readers accept (a leniency,
    documented in docs/robots-urdf.md); the message is one located line, ``file:line:col: field: message``."""


def warn_leniency(problem: Problem) -> None:
    """Warn once about a leniency, located like a problem."""
    warnings.warn(str(problem), RobotFileWarning, stacklevel=3)


@dataclass(frozen=True)
class FileLink:
    """A body of the file: its inertial (CoM and inertia in the link frame), None if it has no mass."""

    name: str
    inertial: Inertial | None
    line: int
    column: int = 1


@dataclass(frozen=True)
class FileJoint:
    """A joint of the file: the child link's frame at ``origin`` (4 x 4) in the parent link's frame at zero
    joint value, moving about (revolute, continuous) or along (prismatic) the unit ``axis``, in the child's
    frame. ``mimic``: the file makes it follow another joint (refused unless locked)."""

    name: str
    type: FileJointType
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    line: int
    mimic: bool = False
    column: int = 1


@dataclass(frozen=True)
class FileTree:
    """A robot file read as a tree: its links by name and its joints in file order."""

    path: str
    kind: Literal["urdf", "mjcf"]
    links: dict[str, FileLink]
    joints: tuple[FileJoint, ...]
    _by_child: dict[str, FileJoint] = field(init=False, repr=False, compare=False)
    _children: dict[str, tuple[FileJoint, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        children: dict[str, list[FileJoint]] = {name: [] for name in self.links}
        for joint in self.joints:
            children.setdefault(joint.parent, []).append(joint)
        object.__setattr__(self, "_by_child", {joint.child: joint for joint in self.joints})
        object.__setattr__(self, "_children", {name: tuple(js) for name, js in children.items()})

    def parent_joint(self, link: str) -> FileJoint | None:
        """The joint whose child is ``link`` (None for the root)."""
        return self._by_child.get(link)

    def child_joints(self, link: str) -> tuple[FileJoint, ...]:
        """The joints whose parent is ``link``, in file order."""
        return self._children.get(link, ())

    @property
    def roots(self) -> list[str]:
        """The links no joint moves, in file order."""
        return [name for name in self.links if name not in self._by_child]

    def problem(self, line: int, column: int, field_: str, message: str) -> Problem:
        """A problem at a place of this file."""
        return Problem(self.path, line, column, field_, message)

    def link_problem(self, link: str, message: str, field_: str | None = None) -> Problem:
        """A problem with a link, at its line."""
        at = self.links[link]
        return self.problem(at.line, at.column, field_ or self.link_field(link), message)

    def joint_problem(self, joint: FileJoint, message: str, field_: str | None = None) -> Problem:
        """A problem with a joint, at its line."""
        return self.problem(joint.line, joint.column, field_ or self.joint_field(joint.name), message)

    def link_field(self, name: str) -> str:
        """How a problem names a link (``link[name]`` in a URDF, ``body[name]`` in an MJCF file)."""
        return f"{'link' if self.kind == 'urdf' else 'body'}[{name}]"

    def joint_field(self, name: str) -> str:
        """How a problem names a joint."""
        return f"joint[{name}]"
