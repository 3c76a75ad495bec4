"""Robot files in other formats (URDF ``.urdf``, MJCF ``.xml``) as robot-file mappings: read into the neutral
tree, converted (:mod:`.tree_import`), written as the robot file's mapping
(:func:`spacectl.formats.robot_document.robot_document`), and validated with the robot file's schema, each
problem at the line of the source file that the mapping's field came from.

A scenario whose ``robot:`` names such a file, ``spacectl.load_robot``, ``spacectl validate`` and ``spacectl
import`` all go through :func:`import_robot`, so the stored scenario inlines the same mapping that ``import``
writes, and a run is re-runnable from its own folder.

The MJCF reader is :mod:`spacectl.formats.mjcf_read` (``read_mjcf(path) -> FileTree``), imported when an
``.xml`` file is read.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..files.errors import Problem, SpacectlFileError
from ..model.description import ArmDescription, RobotDescription
from .file_tree import FileTree
from .tree_import import description_from_tree, dof_name

__all__ = ["TREE_SUFFIXES", "ImportedRobot", "arm_places", "file_sha256", "import_robot", "is_tree_file", "read_tree"]

TREE_SUFFIXES = {".urdf": "URDF", ".xml": "MJCF"}
"""The file name endings read as another format's robot file, and the format's name."""

Pos = tuple[int, int]


def is_tree_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a URDF or MJCF file (by its ending)."""
    return Path(path).suffix.lower() in TREE_SUFFIXES


def read_tree(path: str | os.PathLike[str]) -> FileTree:
    """The tree of a URDF (``.urdf``) or MJCF (``.xml``) file."""
    suffix = Path(path).suffix.lower()
    if suffix == ".urdf":
        from .urdf_read import read_urdf

        return read_urdf(path)
    if suffix == ".xml":
        from .mjcf_read import read_mjcf  # MuJoCo, imported there: an optional extra

        return read_mjcf(path)
    known = ", ".join(f"{s} ({f})" for s, f in TREE_SUFFIXES.items())
    raise SpacectlFileError([Problem(os.fspath(path), 1, 1, "<root>", f"not a URDF or MJCF file name ({known})")])


def file_sha256(path: str | os.PathLike[str]) -> str:
    """sha256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class ImportedRobot:
    """A URDF or MJCF file as a robot-file mapping (``data``), with where each of the mapping's fields came
    from in the source file (a :class:`~spacectl.files.errors.Positioned`), its description and its sha256."""

    path: str
    data: dict
    description: RobotDescription
    sha256: str
    spec: Any = field(repr=False)  # the mapping validated: a schema.robot.RobotFile (set by import_robot)
    places: dict[tuple[Hashable, ...], Pos] = field(repr=False)

    def position(self, loc: Sequence[Hashable], *, key: bool = False) -> Pos:
        """The source line and column of the mapping's field at ``loc``: its longest known prefix's."""
        loc = tuple(loc)
        for n in range(len(loc), -1, -1):
            if loc[:n] in self.places:
                return self.places[loc[:n]]
        return (1, 1)


def _places(tree: FileTree, description: RobotDescription) -> dict[tuple[Hashable, ...], Pos]:
    """Where each part of the mapping comes from: a link from its joint (its inertial from its link), a tip
    from its frame's link, the base from the root link (the base link of a floating or planar root is near it)."""
    root = tree.links[tree.roots[0]]
    places: dict[tuple[Hashable, ...], Pos] = {(): (1, 1), ("base",): (root.line, root.column)}
    for arm in description.arms:
        places |= arm_places(tree, arm)
    return places


def arm_places(tree: FileTree, arm: ArmDescription) -> dict[tuple[Hashable, ...], Pos]:
    """Where each part of an arm's mapping (``("arms", arm.name, ...)``) comes from in the file."""
    joints = {dof_name(joint.name): joint for joint in tree.joints}
    links = {dof_name(name): link for name, link in tree.links.items()}
    places: dict[tuple[Hashable, ...], Pos] = {}
    names = arm.joint_names
    first = joints.get(names[0])
    if first is not None:
        places[("arms", arm.name)] = (first.line, first.column)
    for i, name in enumerate(names):
        joint = joints.get(name)
        if joint is not None:
            places[("arms", arm.name, "links", i)] = (joint.line, joint.column)
            child = tree.links[joint.child]
            for part in ("mass", "inertia", "com"):
                places[("arms", arm.name, "links", i, part)] = (child.line, child.column)
    for tip in arm.tips:
        link = links.get(tip.name)
        where = (link.line, link.column) if link is not None else places.get(("arms", arm.name, "links", tip.link))
        if where is not None:
            places[("arms", arm.name, "tips", tip.name)] = where
            if tip.name == arm.name:
                places[("arms", arm.name, "tip")] = where
    return places


def import_robot(path: str | os.PathLike[str], *, lock: Iterable[str] = ()) -> ImportedRobot:
    """A URDF or MJCF file as a robot-file mapping, every problem located in the file (the conversion's, and
    the robot file schema's on the mapping)."""
    from ..files.errors import validate_model
    from ..schema.robot import RobotFile
    from .robot_document import robot_document

    shown = os.fspath(path)
    lock = tuple(lock)
    tree = read_tree(path)
    description = description_from_tree(tree, lock=lock)
    data: dict[str, Any] = robot_document(description)
    places = _places(tree, description)
    imported = ImportedRobot(shown, data, description, file_sha256(path), None, places)
    spec = validate_model(RobotFile, imported, shown)  # what the robot file's schema says, at the source's lines
    return ImportedRobot(shown, data, description, imported.sha256, spec, places)
