"""Robot files whose arms come from URDF or MJCF files: ``arms: {left: {file: ur5.urdf, lock: [...], mount:
{...}}}`` expanded into the ordinary arms the file's tree gives (:func:`spacectl.formats.tree_import.
arms_from_tree`), before the robot file is validated; each problem in the expanded arms is reported at the
line of the URDF or MJCF file it came from, the others in the robot file.

* ``file`` is relative to the robot file; ``mount`` places the file's root link in the base frame (as an
  arm's mount); ``lock`` holds joints at zero.
* Names: a file that gives one arm gives it the key's name (``left``); several arms are ``<key>_<arm>``.
  Every DOF (and a tip of an arm with several) is ``<key>_<joint>`` (the joint's name alone if it starts
  with ``<key>_`` already), so that two copies of one file stay apart.
* The file's root link, and every link fixed to it, is a body fixed to the base: it joins the base (masses,
  CoMs and inertias combined exactly). spacectl's base frame sits at the base's CoM, so the base frame
  moves to the CoM of the base and those bodies together (its orientation kept), and every arm's mount,
  the robot file's own arms too, is re-expressed in it: the mounts written are in the frame of the base
  body alone, at its CoM. The expanded file (``spacectl show`` of a scenario inlines it) has the combined
  base and the re-expressed mounts.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..files.errors import Problem, SpacectlFileError, Where, check_data, located_where, problem_at
from ..files.yamlio import Located
from ..model.description import ArmDescription, Inertial, LinkDescription, RobotDescription, TipDescription
from ..model.payload import RigidBody, combine
from ..schema.robot import FileArmSpec, InertiaSpec, MountSpec
from .robot_import import arm_places, read_tree
from .tree_import import arms_from_tree

__all__ = ["compose", "has_file_arms", "mount_pose"]

Loc = tuple[Hashable, ...]


def has_file_arms(data: Any) -> bool:
    """Whether a robot file's data has an arm read from a file."""
    arms = data.get("arms") if isinstance(data, dict) else None
    return isinstance(arms, dict) and any(isinstance(arm, dict) and "file" in arm for arm in arms.values())


def mount_pose(mount: MountSpec) -> np.ndarray:
    """The 4 x 4 pose a mount gives: its origin, or R = Rz(y) Ry(p) Rx(r) at its position."""
    if mount.origin is not None:
        return mount.origin.transform()
    from ..model.description import rot_rpy

    T = np.eye(4)
    T[:3, :3] = rot_rpy(*np.radians(mount.rpy_deg))
    T[:3, 3] = mount.position
    return T


def _renamed(key: str, arm: ArmDescription, name: str, mount: np.ndarray) -> ArmDescription:
    """A file's arm under its name in the robot file, each DOF ``<key>_<joint>``."""
    names = [_prefixed(key, name) for name in arm.joint_names]
    links = tuple(
        LinkDescription(link.placement, link.inertial, link.joint, link.axis, link.parent, names[i])
        for i, link in enumerate(arm.links)
    )
    if len(arm.tips) == 1:
        tips = (TipDescription(name, arm.tips[0].link, arm.tips[0].pose),)
    else:
        tips = tuple(TipDescription(_prefixed(key, tip.name), tip.link, tip.pose) for tip in arm.tips)
    return ArmDescription(name, mount, links, tips)


def _prefixed(key: str, name: str) -> str:
    """``<key>_<name>``, or ``name`` if it starts with ``<key>_`` already (``panda_joint1`` under ``panda``)."""
    return name if name.startswith(f"{key}_") else f"{key}_{name}"


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def compose(located: Located, path: str | os.PathLike[str]) -> tuple[dict, Where]:
    """The robot file's data with its file arms expanded and the base combined, and where each field of it
    is written (the robot file, or the URDF/MJCF file an expanded arm came from)."""
    from .robot_document import origin_document, robot_document

    shown = os.fspath(path)
    own = located_where(located, path)
    data = copy.deepcopy(located.data)
    problems: list[Problem] = []
    arms: dict[str, Any] = {}
    places: dict[Loc, tuple[str, int, int]] = {}  # an expanded arm's fields -> its source file's positions
    composed: list[tuple[str, ArmDescription, str]] = []  # (key, arm, its source file)
    fixed: list[RigidBody] = []
    for key, raw in data["arms"].items():
        if not (isinstance(raw, dict) and "file" in raw):
            arms[key] = raw
            continue
        spec, found = check_data(FileArmSpec, raw, lambda loc, k, key=key: own(("arms", key, *loc), k))
        problems += [Problem(p.path, p.line, p.column, f"arms.{key}.{p.field}", p.message) for p in found]
        if spec is None or found:
            continue
        source = Path(os.path.normpath(Path(shown).parent / spec.file))
        if not source.is_file():
            problems.append(problem_at(own, ("arms", key, "file"), f"no such file (looked for {source})"))
            continue
        try:
            tree = read_tree(source)
            from_file = arms_from_tree(tree, lock=spec.lock)
        except SpacectlFileError as exc:
            for p in exc.problems:  # a lock naming no joint is the robot file's problem, the rest the source's
                problems.append(problem_at(own, ("arms", key, "lock"), p.message) if p.field == "lock" else p)
            continue
        M = mount_pose(spec.mount)
        if from_file.root is not None:
            fixed.append(from_file.root.moved(M[:3, :3], M[:3, 3]))
        for arm in from_file.arms:
            name = key if len(from_file.arms) == 1 else f"{key}_{arm.name}"
            renamed = _renamed(key, arm, name, M @ arm.mount)
            for loc, where in arm_places(tree, arm).items():
                places[_rename_loc(loc, arm, renamed)] = (os.fspath(source), *where)
            places[("arms", name)] = (shown, *located.position(("arms", key)))
            composed.append((key, renamed, os.fspath(source)))
            arms[name] = None  # its place in the order of the arms
    if problems:
        raise SpacectlFileError(problems)
    shift = _combined_base(data, fixed)
    if composed:
        kind = data.get("base", {}).get("kind") if isinstance(data.get("base"), dict) else None
        moved = [
            ArmDescription(arm.name, _translation(-shift) @ arm.mount, arm.links, arm.tips) for _, arm, _ in composed
        ]
        dummy = RobotDescription("composed", kind if kind in ("planar", "spatial") else "spatial",
                                 Inertial(1.0, np.zeros(3), np.eye(3)), tuple(moved))  # fmt: skip
        documents = robot_document(dummy)["arms"]
        for arm in moved:
            arms[arm.name] = documents[arm.name]
    if shift.any():
        for key, raw in arms.items():
            if any(arm.name == key for _, arm, _ in composed) or not isinstance(raw, dict):
                continue
            try:
                mount = MountSpec.model_validate(raw.get("mount", {}))
            except ValidationError:
                continue  # reported when the file is validated
            raw["mount"] = {"origin": origin_document(_translation(-shift) @ mount_pose(mount))}
    data["arms"] = arms

    def where(loc: Loc, key: bool) -> tuple[str, int, int]:
        for n in range(len(loc), 1, -1):
            if loc[:n] in places:
                return places[loc[:n]]
        if len(loc) >= 2 and loc[0] == "arms" and (("arms", loc[1]) in places):
            return places[("arms", loc[1])]
        return own(loc, key)

    return data, where


def _rename_loc(loc: Loc, arm: ArmDescription, renamed: ArmDescription) -> Loc:
    """A place of a file's arm under its names in the robot file."""
    if len(loc) < 2:
        return loc
    rest = list(loc[2:])
    if rest[:1] == ["tips"] and len(rest) > 1:
        tips = dict(zip(arm.tip_names, renamed.tip_names, strict=True))
        rest[1] = tips.get(rest[1], rest[1])
    return ("arms", renamed.name, *rest)


def _combined_base(data: dict, fixed: list[RigidBody]) -> np.ndarray:
    """Fold the bodies fixed to the base into it (``data``'s base rewritten); the CoM shift of the base frame."""
    base = data.get("base")
    if not fixed or not isinstance(base, dict):
        return np.zeros(3)
    try:
        mass = float(base["mass"])
        inertia = InertiaSpec.model_validate(base["inertia"]).matrix()
    except (KeyError, TypeError, ValueError, ValidationError):
        return np.zeros(3)  # the base's own problems are reported when the file is validated
    body = RigidBody(mass, np.zeros(3), inertia)
    for part in fixed:
        body = combine(body, part)
    I = (body.inertia + body.inertia.T) / 2.0
    base["mass"] = float(body.mass)
    base["inertia"] = {"xx": float(I[0, 0]), "yy": float(I[1, 1]), "zz": float(I[2, 2]),
                       "xy": float(I[0, 1]), "xz": float(I[0, 2]), "yz": float(I[1, 2])}  # fmt: skip
    return np.asarray(body.com, dtype=float)
