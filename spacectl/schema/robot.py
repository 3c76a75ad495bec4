"""The robot file: a validated description of a base carrying N arms (paper Section 2.2, Fig. 1).

Lengths in metres, masses in kg, inertias in kg m^2 about the body's CoM in the body frame, angles in
radians, or in degrees in fields named ``*_deg``. A link is placed in its parent's frame (the previous link's,
or the arm's mount frame for the first) either by modified (Craig) DH parameters, as in the paper's Table 2
(frame i is frame i-1 rotated by alpha_{i-1} about x, shifted by a_{i-1} along x, then rotated by
theta_i + offset about z and shifted by d_i along z), or by an ``origin`` (``xyz`` and one rotation: ``rpy``,
URDF's fixed-axis roll-pitch-yaw, ``rpy_deg``, or the exact ``matrix``), as a URDF joint's origin. A link may
name another joint (``joint: {type: prismatic, axis: [1, 0, 0]}``): the placement then sets frame i at zero
joint value, and the joint turns frame i about ``axis`` (revolute) or slides it along ``axis`` (prismatic,
theta_i in m), the axis given in frame i. A link may be named (``name``: its joint's, the DOF's name) and
hang from an earlier link of its arm (``parent``: that link's name, or ``mount``), so an arm may branch; an
arm's end effectors are ``tip`` (one, on the last link) or ``tips`` (named, each on a named link).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from ..files.names import MAX_NAME_LENGTH, NAME_PATTERN
from ..model.coordinates import PLANAR_BASE, SPATIAL_BASE, configuration_names
from ..model.description import NAME_PATTERN as JOINT_NAME_PATTERN
from ..model.description import rot_rpy, unit_vector
from .units import unit

__all__ = [
    "ArmSpec",
    "BaseSpec",
    "FileArmSpec",
    "InertiaSpec",
    "JointSpec",
    "LinkSpec",
    "MountSpec",
    "NamedTipSpec",
    "OriginSpec",
    "RobotFile",
    "RobotFileOnDisk",
    "RunName",
    "Strict",
    "TipSpec",
]


def _finite(x: float) -> float:
    if not math.isfinite(x):
        raise ValueError("must be a finite number")
    return x


Finite = Annotated[float, AfterValidator(_finite)]
PositiveFinite = Annotated[float, Field(gt=0.0), AfterValidator(_finite)]
NonNegativeFinite = Annotated[float, Field(ge=0.0), AfterValidator(_finite)]
Vec3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]
Matrix3 = Annotated[list[Vec3], Field(min_length=3, max_length=3)]
JointName = Annotated[str, Field(pattern=JOINT_NAME_PATTERN, max_length=MAX_NAME_LENGTH)]
"""A joint's (a DOF's) or an end effector's name."""
MOUNT = "mount"
"""A link's ``parent`` that names its arm's mount frame (so no link is named ``mount``)."""
RunName = Annotated[str, Field(pattern=NAME_PATTERN, max_length=MAX_NAME_LENGTH)]
"""A scenario or controller name: a plain folder name in the run store."""


class Strict(BaseModel):
    """A file section: unknown fields are errors, values are immutable, types strict (a number is a number:
    true or "400" is refused where one is expected, an integer is accepted for a float)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, defer_build=True)


class InertiaSpec(Strict):
    """Inertia tensor about the CoM, in the body frame.

    A planar robot may give ``zz`` alone: the out-of-plane moments then default to ``zz / 2`` (a thin lamina
    in the plane of motion), which never enter planar dynamics but make the tensor physical.
    """

    _zero_allowed = False
    xx: Finite | None = Field(default=None, json_schema_extra=unit("kg m^2"))
    yy: Finite | None = Field(default=None, json_schema_extra=unit("kg m^2"))
    zz: Finite = Field(json_schema_extra=unit("kg m^2"))
    xy: Finite = Field(default=0.0, json_schema_extra=unit("kg m^2"))
    xz: Finite = Field(default=0.0, json_schema_extra=unit("kg m^2"))
    yz: Finite = Field(default=0.0, json_schema_extra=unit("kg m^2"))

    def matrix(self) -> np.ndarray:
        xx = self.zz / 2.0 if self.xx is None else self.xx
        yy = self.zz / 2.0 if self.yy is None else self.yy
        return np.array([[xx, self.xy, self.xz], [self.xy, yy, self.yz], [self.xz, self.yz, self.zz]])

    @model_validator(mode="after")
    def _physical(self) -> InertiaSpec:
        if self._zero_allowed and not self.matrix().any():
            return self
        eig = np.linalg.eigvalsh(self.matrix())
        if eig[0] <= 0.0:
            raise ValueError(f"inertia is not positive definite (principal moments {eig.round(6).tolist()})")
        a, b, c = eig
        if a + b < c * (1.0 - 1e-9):
            raise ValueError(
                f"principal moments {eig.round(6).tolist()} violate the triangle inequality (no rigid body has them)"
            )
        return self


class LinkInertiaSpec(InertiaSpec):
    """A link's inertia tensor about its CoM, in the link frame: the zero tensor too (a massless link between
    two joints, as an MJCF body with several joints makes)."""

    _zero_allowed = True


class BaseSpec(Strict):
    """Body 0, the satellite base; its frame sits at its CoM (r_0 of Eq. 3)."""

    kind: Literal["planar", "spatial"]
    mass: PositiveFinite = Field(json_schema_extra=unit("kg"))
    inertia: InertiaSpec


class OriginSpec(Strict):
    """A pose in a parent frame: the translation ``xyz``, then one rotation (none: the identity): ``rpy``
    (fixed-axis roll, pitch, yaw, R = Rz(yaw) Ry(pitch) Rx(roll), as a URDF ``<origin>``), ``rpy_deg`` (the
    same in degrees) or ``matrix`` (the rotation matrix, rows, taken exactly as written: what ``spacectl
    import`` writes where rpy would not read back to the same numbers)."""

    xyz: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("m"))
    rpy: Vec3 | None = Field(default=None, json_schema_extra=unit("rad"))
    rpy_deg: Vec3 | None = Field(default=None, json_schema_extra=unit("deg"))
    matrix: Matrix3 | None = Field(default=None, description="rotation matrix, rows", json_schema_extra=unit("1"))

    @model_validator(mode="after")
    def _one_rotation(self) -> OriginSpec:
        given = [k for k in ("rpy", "rpy_deg", "matrix") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"give one rotation, not {' and '.join(given)}")
        if self.matrix is not None:
            R = np.array(self.matrix)
            error = float(np.abs(R @ R.T - np.eye(3)).max())
            if error > 1e-9 or np.linalg.det(R) < 0.0:
                raise ValueError(f"matrix is not a rotation (|R R^T - 1| = {error:.3g}, det {np.linalg.det(R):.6g})")
        return self

    def rotation(self) -> np.ndarray:
        if self.matrix is not None:
            return np.array(self.matrix, dtype=float)
        if self.rpy_deg is not None:
            return rot_rpy(*np.radians(self.rpy_deg))
        return rot_rpy(*self.rpy) if self.rpy is not None else np.eye(3)

    def transform(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.rotation()
        T[:3, 3] = self.xyz
        return T


class MountSpec(Strict):
    """Pose of an arm's mount frame (DH frame 0) in the base frame: ``position`` and ``rpy_deg`` (fixed axes x
    then y then z), or an ``origin``."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("m"))
    rpy_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("deg"))
    origin: OriginSpec | None = None

    @model_validator(mode="after")
    def _one_form(self) -> MountSpec:
        if self.origin is not None and (any(self.position) or any(self.rpy_deg)):
            raise ValueError("give position and rpy_deg or an origin, not both")
        return self


_DH_FIELDS = ("alpha_deg", "a", "d", "offset_deg")


class _Placed(Strict):
    """A frame placed in its parent frame by a modified DH step or by an ``origin`` (one or the other)."""

    alpha_deg: Finite = Field(default=0.0, json_schema_extra=unit("deg"))
    a: Finite = Field(default=0.0, json_schema_extra=unit("m"))
    d: Finite = Field(default=0.0, json_schema_extra=unit("m"))
    offset_deg: Finite = Field(default=0.0, json_schema_extra=unit("deg"))
    origin: OriginSpec | None = Field(default=None, description="instead of the DH fields")

    def dh_given(self) -> list[str]:
        """The DH fields the file gives other than zero (``spacectl show --defaults`` writes out the zeros)."""
        return [k for k in _DH_FIELDS if getattr(self, k) != 0.0]


class JointSpec(Strict):
    """The joint that moves a link: revolute about ``axis`` or prismatic along it, a vector in the link's frame
    (normalised)."""

    type: Literal["revolute", "prismatic"] = "revolute"
    axis: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])

    @model_validator(mode="after")
    def _nonzero_axis(self) -> JointSpec:
        if not math.hypot(*self.axis) > 1e-12:
            raise ValueError("the joint axis must not be the zero vector")
        return self

    def unit_axis(self) -> np.ndarray:
        return unit_vector(self.axis)


class LinkSpec(_Placed):
    """Link i of an arm: its joint's name, its parent, the placement of frame i in the parent's frame (DH step
    or origin), its joint and its inertial data."""

    name: JointName | None = Field(default=None, description="the joint's (DOF's) name; default <arm>_j<i>")
    parent: JointName | None = Field(
        default=None, description="the name of an earlier link of the arm, or mount; default the previous link"
    )
    joint: JointSpec | None = Field(default=None, description="default: revolute about z (the DH joint)")
    mass: NonNegativeFinite = Field(json_schema_extra=unit("kg"))
    inertia: LinkInertiaSpec
    com: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="CoM in link frame (a_i of Table 1)",
        json_schema_extra=unit("m"),
    )


class TipSpec(_Placed):
    """The end-effector frame on the last link: one more fixed DH step (the 'EE' row of Table 2) or an origin."""


class NamedTipSpec(_Placed):
    """An end-effector frame on a named link of the arm, placed in that link's frame (DH step or origin)."""

    link: JointName = Field(description="the name of the link it is fixed to")


class ArmSpec(Strict):
    mount: MountSpec = Field(default_factory=MountSpec)
    links: list[LinkSpec] = Field(min_length=1)
    tip: TipSpec = Field(default_factory=TipSpec, description="one end effector, named after the arm")
    tips: dict[JointName, NamedTipSpec] | None = Field(
        default=None, min_length=1, description="named end effectors, instead of tip"
    )

    def link_names(self, arm: str) -> list[str]:
        """Each link's joint name, its own or ``<arm>_j<i>``."""
        return [link.name or f"{arm}_j{i}" for i, link in enumerate(self.links, start=1)]

    def parents(self, arm: str) -> list[int]:
        """Each link's parent index (-1: the mount), an unknown name read as the previous link (reported by
        :meth:`RobotFile.semantic_problems`)."""
        index = {name: i for i, name in enumerate(self.link_names(arm))}
        out = []
        for i, link in enumerate(self.links):
            p = i - 1 if link.parent is None else -1 if link.parent == MOUNT else index.get(link.parent, i - 1)
            out.append(p if p < i else i - 1)
        return out

    def tip_links(self, arm: str) -> dict[str, int]:
        """Each end effector's name and link index (an unknown link read as the last)."""
        if self.tips is None:
            return {arm: len(self.links) - 1}
        index = {name: i for i, name in enumerate(self.link_names(arm))}
        return {name: index.get(tip.link, len(self.links) - 1) for name, tip in self.tips.items()}


class FileArmSpec(Strict):
    """Arms read from a URDF or MJCF file (``file``, relative to the robot file), mounted on this base:
    ``mount`` places the file's root link; the joints in ``lock`` are held at zero. The root link (with what
    is fixed to it) joins the base, whose frame moves to the combined CoM (spacectl.formats.robot_compose)."""

    file: Annotated[str, Field(min_length=1)]
    lock: list[Annotated[str, Field(min_length=1)]] = Field(default_factory=list)
    mount: MountSpec = Field(default_factory=MountSpec)


ArmName = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]


class RobotFile(Strict):
    """A robot: a base and any number of named serial arms."""

    name: Annotated[str, Field(pattern=NAME_PATTERN, description="also the URDF robot and MJCF model name")]
    description: str = ""
    base: BaseSpec
    arms: dict[ArmName, ArmSpec] = Field(min_length=1)

    def semantic_problems(self) -> list[tuple[tuple[str | int, ...], str]]:
        """Cross-field checks as (location, message): names unique across the robot, parents that exist and
        come first, one placement per frame, a mass on every leaf link, and a planar robot's joint axes
        normal to its plane."""
        problems: list[tuple[tuple[str | int, ...], str]] = []
        joints: dict[str, tuple[str | int, ...]] = {}
        tips: dict[str, tuple[str | int, ...]] = {}
        base = PLANAR_BASE if self.base.kind == "planar" else SPATIAL_BASE
        reserved = {*base, *configuration_names(base, len(base) + (self.base.kind == "spatial"))}
        for arm_name, arm in self.arms.items():
            problems += _arm_problems(arm_name, arm, joints, tips, reserved)
        for name, loc in tips.items():
            if name in self.arms and loc[1] != name:
                problems.append((loc, f"a tip may not be named after another arm ({name!r}: its name is its tip's)"))
        if self.base.kind == "planar":
            for arm_name, arm in self.arms.items():
                problems += _planar_problems(arm_name, arm)
        return problems


def _arm_problems(
    arm_name: str,
    arm: ArmSpec,
    joints: dict[str, tuple[str | int, ...]],
    tips: dict[str, tuple[str | int, ...]],
    reserved: set[str],
) -> list[tuple[tuple[str | int, ...], str]]:
    """An arm's problems of names, parents, placements and leaf masses; ``joints`` and ``tips`` collect the
    names seen so far in the robot (name -> location)."""
    problems: list[tuple[tuple[str | int, ...], str]] = []
    at = ("arms", arm_name)
    names = arm.link_names(arm_name)
    for i, (link, name) in enumerate(zip(arm.links, names, strict=True)):
        loc = (*at, "links", i, "name") if link.name else (*at, "links", i)
        if name == MOUNT:
            problems.append((loc, f"{MOUNT!r} names an arm's mount frame (a parent), not a link"))
        elif name in reserved:
            problems.append((loc, f"{name!r} names a base coordinate; a joint may not"))
        elif name in joints:
            first = ".".join(map(str, joints[name]))
            problems.append((loc, f"joint name {name!r} is given twice in the robot (first at {first})"))
        else:
            joints[name] = loc
        if link.parent is not None and link.parent != MOUNT:
            if link.parent not in names:
                known = ", ".join([MOUNT, *names[:i]])
                problems.append(((*at, "links", i, "parent"), f"no link {link.parent!r} in arm {arm_name!r} "
                                 f"(a parent is an earlier link's name: {known})"))  # fmt: skip
            elif names.index(link.parent) >= i:
                problems.append(((*at, "links", i, "parent"), f"link {link.parent!r} is not listed before this "
                                 "one (links are listed parents first)"))  # fmt: skip
        if link.origin is not None and link.dh_given():
            problems.append(((*at, "links", i, "origin"), _both(link)))
    parents = arm.parents(arm_name)
    for i, link in enumerate(arm.links):
        if link.mass == 0.0 and i not in parents:
            problems.append(((*at, "links", i, "mass"), "must be greater than 0 on a link nothing hangs from "
                             "(only a link between two joints may be massless)"))  # fmt: skip
    if arm.tips is None:
        if arm.tip.origin is not None and arm.tip.dh_given():
            problems.append(((*at, "tip", "origin"), _both(arm.tip)))
        tips.setdefault(arm_name, at)
        return problems
    if arm.tip != TipSpec():  # given, and not as its defaults (which show --defaults writes out)
        problems.append(((*at, "tips"), "give tip (one end effector) or tips (named ones), not both"))
    for name, tip in arm.tips.items():
        loc = (*at, "tips", name)
        if tip.link not in names:
            problems.append(((*loc, "link"), f"no link {tip.link!r} in arm {arm_name!r} (links: {', '.join(names)})"))
        if tip.origin is not None and tip.dh_given():
            problems.append(((*loc, "origin"), _both(tip)))
        if name in tips:
            first = ".".join(map(str, tips[name]))
            problems.append((loc, f"tip name {name!r} is given twice in the robot (first at {first})"))
        else:
            tips[name] = loc
    return problems


def _both(step: _Placed) -> str:
    return f"give the DH fields or an origin, not both (also given: {', '.join(step.dh_given())})"


def _planar_problems(arm_name: str, arm: ArmSpec) -> list[tuple[tuple[str | int, ...], str]]:
    """Where an arm of a planar robot would leave the plane: mounts, joint axes and placements that tilt."""
    problems: list[tuple[tuple[str | int, ...], str]] = []
    at = ("arms", arm_name)
    if arm.mount.origin is not None:
        if _tilts(arm.mount.origin):
            problems.append(((*at, "mount", "origin"), "a planar robot's arm mount may only rotate about z"))
    else:
        roll, pitch, _ = arm.mount.rpy_deg
        if not (_is_multiple(roll, 180.0) and _is_multiple(pitch, 180.0)):
            problems.append(((*at, "mount", "rpy_deg"), "a planar robot's arm mount may only rotate about z"))
    for i, link in enumerate(arm.links):
        problem = _planar_joint_problem(link.joint)
        if problem:
            problems.append(((*at, "links", i, "joint", "axis"), problem))
    steps = [(("links", i), link) for i, link in enumerate(arm.links)]
    steps += [(("tips", name), tip) for name, tip in (arm.tips or {}).items()] if arm.tips else [(("tip",), arm.tip)]
    for where, step in steps:
        if step.origin is not None:
            if _tilts(step.origin):
                problems.append(((*at, *where, "origin"), "a planar robot's frames may only rotate about z "
                                 "(or turn over about x or y by 180 deg)"))  # fmt: skip
        elif not _is_multiple(step.alpha_deg, 180.0):
            problems.append(((*at, *where, "alpha_deg"), "a planar robot needs alpha in {0, 180} deg"))
    return problems


def _tilts(origin: OriginSpec) -> bool:
    """Whether a placement's rotation takes z out of the +-z direction (a frame out of the plane)."""
    R = origin.rotation()
    return math.hypot(R[0, 2], R[1, 2]) > 1e-9


def _planar_joint_problem(joint: JointSpec | None) -> str | None:
    """Why a joint cannot move a planar robot in its plane (None if it can)."""
    if joint is None:
        return None
    x, y, z = joint.unit_axis()
    if joint.type == "revolute" and math.hypot(x, y) > 1e-9:
        return "a planar robot's revolute joints turn about z"
    if joint.type == "prismatic" and abs(z) > 1e-9:
        return "a planar robot's prismatic joints slide in the x-y plane (axis z = 0)"
    return None


def _is_multiple(x: float, step: float) -> bool:
    r = math.remainder(x, step)
    return abs(r) < 1e-9


class RobotFileOnDisk(RobotFile):
    """The robot file as written, for its JSON Schema (``spacectl schema robot``): an arm may also come from
    a URDF or MJCF file (:class:`FileArmSpec`), which :mod:`spacectl.formats.robot_compose` expands into an
    :class:`ArmSpec` before the file is validated as a :class:`RobotFile`."""

    model_config = ConfigDict(title="RobotFile")

    arms: dict[ArmName, ArmSpec | FileArmSpec] = Field(min_length=1)  # type: ignore[assignment]
