"""The robot as the model takes it: a plain, frozen description of a base and its serial arms, whatever file it
came from (a robot file through :mod:`spacectl.formats.robot_yaml`; URDF or MJCF later), which
:func:`spacectl.model.tree.pack` turns into the kernels' Model. Plain Python and numpy: reading a robot file
into a description compiles and imports no kernels.

Each link carries its joint: a placement (the 4 x 4 pose of the link's frame in the previous frame at zero
joint value: link i-1's, or the arm's frame 0 for link 1), a type (revolute or prismatic) and a unit axis in
the link's own frame. The paper's modified DH joints are revolute about z, placed by Rx(alpha) Tx(a)
Rz(offset) Tz(d) (:func:`dh_transform`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Literal

import numpy as np

__all__ = [
    "JOINT_TYPES",
    "ArmDescription",
    "Inertial",
    "JointType",
    "LinkDescription",
    "Overrides",
    "RobotDescription",
    "dh_transform",
    "rot_rpy",
]

JointType = Literal["revolute", "prismatic"]
JOINT_TYPES: tuple[JointType, ...] = ("revolute", "prismatic")
Overrides = dict[tuple[str, int], dict]
"""(arm name, 1-based link number) -> replacements of ``mass``, ``com`` (3-vector), ``inertia`` (3 x 3)."""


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


def _array(x, shape: tuple[int, ...]) -> np.ndarray:
    a = np.array(x, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"expected shape {shape}, got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Inertial(_Equal):
    """Mass (kg), CoM (m, in the body frame) and inertia about the CoM (kg m^2, in the body frame)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _array(self.com, (3,)))
        object.__setattr__(self, "inertia", _array(self.inertia, (3, 3)))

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

    def __post_init__(self) -> None:
        if self.joint not in JOINT_TYPES:
            raise ValueError(f"unknown joint type {self.joint!r} (revolute or prismatic)")
        axis = _array(self.axis, (3,))
        norm = float(np.linalg.norm(axis))
        if not norm > 0.0:
            raise ValueError("a joint axis must not be zero")
        object.__setattr__(self, "placement", _array(self.placement, (4, 4)))
        object.__setattr__(self, "axis", axis if norm == 1.0 else _array(axis / norm, (3,)))


@dataclass(frozen=True, eq=False)
class ArmDescription(_Equal):
    """A serial arm: frame 0's pose in the base frame (``mount``), its links in order, and the end-effector
    frame's pose in the last link's frame (``tip``)."""

    name: str
    mount: np.ndarray
    links: tuple[LinkDescription, ...]
    tip: np.ndarray

    def __post_init__(self) -> None:
        if not self.links:
            raise ValueError(f"arm {self.name!r} has no links")
        object.__setattr__(self, "mount", _array(self.mount, (4, 4)))
        object.__setattr__(self, "tip", _array(self.tip, (4, 4)))
        object.__setattr__(self, "links", tuple(self.links))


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
        names = [arm.name for arm in self.arms]
        if len(set(names)) != len(names) or not names:
            raise ValueError(f"a robot needs one or more arms with distinct names, got {names}")

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(arm.name for arm in self.arms)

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
