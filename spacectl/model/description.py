"""The robot as the model takes it: a plain, frozen description of a base and its arms, whatever file it came
from (a robot file through :mod:`spacectl.formats.robot_yaml`, a URDF or MJCF file through an importer),
which :func:`spacectl.model.tree.pack` turns into the kernels' Model. Plain Python and numpy: reading a robot
file into a description compiles and imports no kernels.

An arm is a kinematic tree hanging from its mount frame. Each link carries its joint: a ``parent`` (the
0-based index of the link it hangs from within the arm's links, smaller than its own; -1 the mount frame;
None the previous link, or the mount for link 0), a placement (the 4 x 4 pose of the link's frame in its
parent's frame at zero joint value), a type (revolute or prismatic), a unit axis in the link's own frame
and a name (the joint's, which is the DOF's; None: ``<arm>_j<i>``, 1-based). An arm may branch (a gripper's
two fingers, a torso carrying two arms); its links stay contiguous in the DOF vector, in list order. Its
end effectors (:class:`TipDescription`) are frames fixed to links. The paper's modified DH joints are
revolute about z, placed by Rx(alpha) Tx(a) Rz(offset) Tz(d) (:func:`dh_transform`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from typing import Literal

import numpy as np

from .coordinates import PLANAR_BASE, SPATIAL_BASE, configuration_names

__all__ = [
    "JOINT_TYPES",
    "NAME_PATTERN",
    "ArmDescription",
    "Inertial",
    "JointType",
    "LinkDescription",
    "Overrides",
    "RobotDescription",
    "TipDescription",
    "dh_transform",
    "rot_rpy",
    "unit_vector",
]

JointType = Literal["revolute", "prismatic"]
JOINT_TYPES: tuple[JointType, ...] = ("revolute", "prismatic")
Overrides = dict[tuple[str, int], dict]
"""(arm name, 1-based link number) -> replacements of ``mass``, ``com`` (3-vector), ``inertia`` (3 x 3)."""
NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_-]*$"
"""A joint (DOF) or tip name: a letter or underscore, then letters, digits, ``_`` or ``-`` (a stored column
is ``q.<dof>``, so no dot)."""
_NAME = re.compile(NAME_PATTERN)


class _Equal:
    """Equality field by field, arrays compared element by element (a dataclass's own == fails on arrays)."""

    __hash__ = None  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def unit_vector(a: np.ndarray) -> np.ndarray:
    """``a`` scaled to unit length; ``a`` itself if its length is 1 to a few ulps, so that a unit vector
    written out and read back stays the same numbers (its norm is rarely 1.0 exactly)."""
    a = np.asarray(a, dtype=np.float64)
    norm = float(np.linalg.norm(a))
    return a if abs(norm - 1.0) <= 4 * np.finfo(float).eps else a / norm


def _array(x, shape: tuple[int, ...]) -> np.ndarray:
    a = np.array(x, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"expected shape {shape}, got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Inertial(_Equal):
    """Mass (kg), CoM (m, in the body frame) and inertia about the CoM (kg m^2, in the body frame; made exactly
    symmetric, which it is to rounding, so that a robot file's six components give it back)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _array(self.com, (3,)))
        inertia = _array(self.inertia, (3, 3))
        if not np.array_equal(inertia, inertia.T):  # R I R^T rounds each triangle its own way
            inertia = _array((inertia + inertia.T) / 2.0, (3, 3))
        object.__setattr__(self, "inertia", inertia)

    def replaced(self, override: dict) -> Inertial:
        """This body with ``mass``, ``com`` or ``inertia`` replaced by those ``override`` gives."""
        get = override.get
        return Inertial(get("mass", self.mass), get("com", self.com), get("inertia", self.inertia))


@dataclass(frozen=True, eq=False)
class LinkDescription(_Equal):
    """A link and the joint that moves it (see the module docstring)."""

    placement: np.ndarray
    inertial: Inertial
    joint: JointType = "revolute"
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    parent: int | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if self.parent is not None:
            if isinstance(self.parent, bool) or int(self.parent) != self.parent or self.parent < -1:
                raise ValueError(f"a link's parent is an index of the arm's links or -1, got {self.parent!r}")
            object.__setattr__(self, "parent", int(self.parent))
        if self.name is not None:
            _check_name(self.name, "joint")
        if self.joint not in JOINT_TYPES:
            raise ValueError(f"unknown joint type {self.joint!r} (revolute or prismatic)")
        axis = _array(self.axis, (3,))
        norm = float(np.linalg.norm(axis))
        if not norm > 0.0:
            raise ValueError("a joint axis must not be zero")
        object.__setattr__(self, "placement", _array(self.placement, (4, 4)))
        object.__setattr__(self, "axis", _array(unit_vector(axis), (3,)))


def _check_name(name: object, what: str) -> None:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"a {what} name must match {NAME_PATTERN}, got {name!r}")


@dataclass(frozen=True, eq=False)
class TipDescription(_Equal):
    """An end effector: a frame named ``name``, fixed to link ``link`` (0-based, in the arm's links) at
    ``pose`` (4 x 4, in that link's frame)."""

    name: str
    link: int
    pose: np.ndarray

    def __post_init__(self) -> None:
        _check_name(self.name, "tip")
        if isinstance(self.link, bool) or int(self.link) != self.link:
            raise ValueError(f"tip {self.name!r}: its link is an index of the arm's links, got {self.link!r}")
        object.__setattr__(self, "link", int(self.link))
        object.__setattr__(self, "pose", _array(self.pose, (4, 4)))


@dataclass(frozen=True, eq=False)
class ArmDescription(_Equal):
    """An arm: its mount frame's pose in the base frame (``mount``), its links (parents first: a tree), and its
    end effectors (``tips``; one 4 x 4 array means one tip named after the arm on the last link)."""

    name: str
    mount: np.ndarray
    links: tuple[LinkDescription, ...]
    tips: tuple[TipDescription, ...] | np.ndarray

    def __post_init__(self) -> None:
        if not self.links:
            raise ValueError(f"arm {self.name!r} has no links")
        object.__setattr__(self, "mount", _array(self.mount, (4, 4)))
        object.__setattr__(self, "links", tuple(self.links))
        tips = self.tips
        if isinstance(tips, TipDescription):
            tips = (tips,)
        elif not isinstance(tips, (tuple, list)) or (len(tips) and not isinstance(tips[0], TipDescription)):
            tips = (TipDescription(self.name, len(self.links) - 1, tips),)
        object.__setattr__(self, "tips", tuple(tips))
        if not self.tips:
            raise ValueError(f"arm {self.name!r} has no tip")
        for i, link in enumerate(self.links):
            if link.parent is not None and link.parent >= i:
                raise ValueError(
                    f"arm {self.name!r}: link {i} hangs from link {link.parent}, which is not listed before it "
                    "(links are listed parents first)"
                )
        for tip in self.tips:
            if not 0 <= tip.link < len(self.links):
                raise ValueError(f"arm {self.name!r}: tip {tip.name!r} is on link {tip.link}, which it has not "
                                 f"(links 0 to {len(self.links) - 1})")  # fmt: skip

    @property
    def parents(self) -> tuple[int, ...]:
        """Each link's parent index within the arm, -1 for the mount frame (None resolved)."""
        return tuple(i - 1 if link.parent is None else link.parent for i, link in enumerate(self.links))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Each link's joint (DOF) name: its own, or ``<arm>_j<i>`` (1-based)."""
        return tuple(link.name or f"{self.name}_j{i}" for i, link in enumerate(self.links, start=1))

    @property
    def tip_names(self) -> tuple[str, ...]:
        return tuple(tip.name for tip in self.tips)

    @property
    def tip(self) -> np.ndarray:
        """The pose of the arm's sole tip in its link's frame (an arm with several has no one tip)."""
        if len(self.tips) != 1:
            raise ValueError(f"arm {self.name!r} has {len(self.tips)} tips ({', '.join(self.tip_names)}), not one")
        return self.tips[0].pose

    def path(self, link: int) -> tuple[int, ...]:
        """The links from the mount to ``link`` (0-based, both ends included), mount side first."""
        parents, out = self.parents, []
        while link >= 0:
            out.append(link)
            link = parents[link]
        return tuple(reversed(out))


@dataclass(frozen=True, eq=False)
class RobotDescription(_Equal):
    """A base (``planar``: moving in the x-y plane, or ``spatial``) carrying named serial arms."""

    name: str
    kind: Literal["planar", "spatial"]
    base: Inertial
    arms: tuple[ArmDescription, ...]

    def __post_init__(self) -> None:
        if self.kind not in ("planar", "spatial"):
            raise ValueError(f"unknown base kind {self.kind!r} (planar or spatial)")
        object.__setattr__(self, "arms", tuple(self.arms))
        if self.base.com.any():
            raise ValueError(f"robot {self.name!r}: the base frame sits at the base's CoM (r_0), so its com must be "
                             f"zero, got {self.base.com.tolist()}")  # fmt: skip
        names = [arm.name for arm in self.arms]
        if len(set(names)) != len(names) or not names:
            raise ValueError(f"a robot needs one or more arms with distinct names, got {names}")
        for what, found in (("joint", self.joint_names), ("tip", self.tip_names)):
            twice = sorted({n for n in found if found.count(n) > 1})
            if twice:
                raise ValueError(f"robot {self.name!r}: {what} names must be unique across the robot, "
                                 f"{', '.join(map(repr, twice))} given more than once")  # fmt: skip
        base = PLANAR_BASE if self.kind == "planar" else SPATIAL_BASE
        taken = set(base) | set(configuration_names(base, len(base) + (self.kind == "spatial")))
        if clash := sorted(taken.intersection(self.joint_names)):
            raise ValueError(f"robot {self.name!r}: the base's coordinates are named {', '.join(clash)}; "
                             "a joint may not be")  # fmt: skip
        for arm in self.arms:
            for tip in arm.tips:
                if tip.name in names and tip.name != arm.name:
                    raise ValueError(f"robot {self.name!r}: arm {arm.name!r}'s tip {tip.name!r} is named after "
                                     "another arm (an arm's name stands for its own tip)")  # fmt: skip

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(arm.name for arm in self.arms)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every joint's (DOF's) name, arm after arm in link order (the base's DOFs not included)."""
        return tuple(name for arm in self.arms for name in arm.joint_names)

    @property
    def tip_names(self) -> tuple[str, ...]:
        """Every end effector's name, arm after arm."""
        return tuple(name for arm in self.arms for name in arm.tip_names)

    def arm(self, name: str) -> ArmDescription:
        for arm in self.arms:
            if arm.name == name:
                return arm
        raise KeyError(f"robot {self.name!r} has no arm {name!r} (arms: {', '.join(self.arm_names)})")

    def with_links(self, overrides: Overrides) -> RobotDescription:
        """A copy whose links (arm, 1-based number) take the overrides' mass, com or inertia."""
        arms = []
        for arm in self.arms:
            links = tuple(
                replace(link, inertial=link.inertial.replaced(overrides[(arm.name, i)]))
                if (arm.name, i) in overrides
                else link
                for i, link in enumerate(arm.links, start=1)
            )
            arms.append(replace(arm, links=links))
        return replace(self, arms=tuple(arms))


def dh_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Modified (Craig) DH: Rx(alpha) Tx(a) Rz(theta) Tz(d), as a 4x4 homogeneous transform."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def rot_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), fixed-axis roll-pitch-yaw as in URDF."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Rz @ Ry @ Rx
