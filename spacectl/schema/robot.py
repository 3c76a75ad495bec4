"""The robot file: a validated description of a base carrying N serial arms (paper Section 2.2, Fig. 1).

Lengths in metres, masses in kg, inertias in kg m^2 about the body's CoM in the body frame, angles in
degrees in fields named ``*_deg``. Arms use modified (Craig) DH parameters, as in the paper's Table 2:
frame i is frame i-1 rotated by alpha_{i-1} about x, shifted by a_{i-1} along x, then rotated by
theta_i + offset about z and shifted by d_i along z. A link may name another joint (``joint: {type:
prismatic, axis: [1, 0, 0]}``): the DH step with theta_i = 0 then places frame i, and the joint turns frame
i about ``axis`` (revolute) or slides it along ``axis`` (prismatic, theta_i in m), the axis given in frame i.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from ..files.names import MAX_NAME_LENGTH, NAME_PATTERN
from .units import unit

__all__ = [
    "ArmSpec",
    "BaseSpec",
    "InertiaSpec",
    "JointSpec",
    "LinkSpec",
    "MountSpec",
    "RobotFile",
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
Vec3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]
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
        eig = np.linalg.eigvalsh(self.matrix())
        if eig[0] <= 0.0:
            raise ValueError(f"inertia is not positive definite (principal moments {eig.round(6).tolist()})")
        a, b, c = eig
        if a + b < c * (1.0 - 1e-9):
            raise ValueError(
                f"principal moments {eig.round(6).tolist()} violate the triangle inequality (no rigid body has them)"
            )
        return self


class BaseSpec(Strict):
    """Body 0, the satellite base; its frame sits at its CoM (r_0 of Eq. 3)."""

    kind: Literal["planar", "spatial"]
    mass: PositiveFinite = Field(json_schema_extra=unit("kg"))
    inertia: InertiaSpec


class MountSpec(Strict):
    """Pose of an arm's DH frame 0 in the base frame (roll-pitch-yaw, fixed axes x then y then z)."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("m"))
    rpy_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], json_schema_extra=unit("deg"))


class _DH(Strict):
    alpha_deg: Finite = Field(default=0.0, json_schema_extra=unit("deg"))
    a: Finite = Field(default=0.0, json_schema_extra=unit("m"))
    d: Finite = Field(default=0.0, json_schema_extra=unit("m"))
    offset_deg: Finite = Field(default=0.0, json_schema_extra=unit("deg"))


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
        axis = np.asarray(self.axis, dtype=float)
        return axis / np.linalg.norm(axis)


class LinkSpec(_DH):
    """Link i of an arm: the DH step from frame i-1 to frame i (joint i) and the link's inertial data."""

    joint: JointSpec | None = Field(default=None, description="default: revolute about z (the DH joint)")
    mass: PositiveFinite = Field(json_schema_extra=unit("kg"))
    inertia: InertiaSpec
    com: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="CoM in link frame (a_i of Table 1)",
        json_schema_extra=unit("m"),
    )


class TipSpec(_DH):
    """The end-effector frame on the last link: one more fixed DH step (the 'EE' row of Table 2)."""


class ArmSpec(Strict):
    mount: MountSpec = Field(default_factory=MountSpec)
    links: list[LinkSpec] = Field(min_length=1)
    tip: TipSpec = Field(default_factory=TipSpec)


class RobotFile(Strict):
    """A robot: a base and any number of named serial arms."""

    name: Annotated[str, Field(pattern=NAME_PATTERN, description="also the URDF robot and MJCF model name")]
    description: str = ""
    base: BaseSpec
    arms: dict[
        Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")],
        ArmSpec,
    ] = Field(min_length=1)

    def semantic_problems(self) -> list[tuple[tuple[str | int, ...], str]]:
        """Cross-field checks as (location, message): a planar robot's joint axes stay normal to its plane."""
        if self.base.kind != "planar":
            return []
        problems: list[tuple[tuple[str | int, ...], str]] = []
        for arm_name, arm in self.arms.items():
            roll, pitch, _ = arm.mount.rpy_deg
            if not (_is_multiple(roll, 180.0) and _is_multiple(pitch, 180.0)):
                loc = ("arms", arm_name, "mount", "rpy_deg")
                problems.append((loc, "a planar robot's arm mount may only rotate about z"))
            for i, link in enumerate(arm.links):
                problem = _planar_joint_problem(link.joint)
                if problem:
                    problems.append((("arms", arm_name, "links", i, "joint", "axis"), problem))
            dh_steps = [("links", i, link) for i, link in enumerate(arm.links)] + [("tip", None, arm.tip)]
            for where, i, step in dh_steps:
                if not _is_multiple(step.alpha_deg, 180.0):
                    loc = ("arms", arm_name, where, *(() if i is None else (i,)), "alpha_deg")
                    problems.append((loc, "a planar robot needs alpha in {0, 180} deg"))
        return problems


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
