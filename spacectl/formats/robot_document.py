"""Any :class:`~spacectl.model.description.RobotDescription` as a robot file: the mapping that
:func:`spacectl.files.yamlio.dump_yaml` writes and :mod:`spacectl.formats.robot_yaml` reads back to the same
Model, array by array and bit for bit (what ``spacectl import`` writes, and what a scenario whose robot is a
URDF or MJCF file inlines, so that a stored run is re-runnable from its own scenario).

Every frame is written as an ``origin``: ``xyz`` and, for a rotation, ``rpy`` (radians) where
:func:`~spacectl.model.description.rot_rpy` of it gives the rotation back exactly (the identity, rotations
about one axis by a round angle, ...), else the exact ``matrix``. Floats are Python floats, which the YAML dump
writes by ``repr``, so they read back as the same doubles. A link's name, parent and joint are written where
they differ from the defaults (``<arm>_j<i>``, the previous link, revolute about z); an arm with one tip named
after itself on its last link gets ``tip``, any other ``tips``.
"""

from __future__ import annotations

import numpy as np

from ..model.description import ArmDescription, Inertial, RobotDescription, rot_rpy
from ..schema.robot import MOUNT
from .urdf import urdf_rpy

__all__ = ["origin_document", "robot_document"]


def _floats(a: np.ndarray) -> list:
    """An array as nested lists of Python floats (negative zero kept: it reads back the same)."""
    return np.asarray(a, dtype=np.float64).tolist()


def _exactly(a: np.ndarray, b) -> bool:
    """Bit for bit (a negative zero is not a zero: it reads back as itself, and atan2 tells them apart)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def origin_document(T: np.ndarray) -> dict:
    """The ``origin`` mapping of a 4 x 4 pose: ``xyz`` and the rotation as ``rpy`` if it reads back exactly,
    else as ``matrix`` (nothing for the identity)."""
    out: dict = {"xyz": _floats(T[:3, 3])}
    R = T[:3, :3]
    if _exactly(R, np.eye(3)):
        return out
    rpy = urdf_rpy(R)
    if _exactly(rot_rpy(*rpy), R):
        out["rpy"] = _floats(rpy)
    else:
        out["matrix"] = _floats(R)
    return out


def _inertia(I: np.ndarray) -> dict:
    return {"xx": float(I[0, 0]), "yy": float(I[1, 1]), "zz": float(I[2, 2]),
            "xy": float(I[0, 1]), "xz": float(I[0, 2]), "yz": float(I[1, 2])}  # fmt: skip


def _body(inertial: Inertial) -> dict:
    return {"mass": inertial.mass, "inertia": _inertia(inertial.inertia), "com": _floats(inertial.com)}


def _arm(arm: ArmDescription) -> dict:
    names, parents = arm.joint_names, arm.parents
    links = []
    for i, link in enumerate(arm.links):
        entry: dict = {}
        if link.name is not None:
            entry["name"] = link.name
        if parents[i] != i - 1:
            entry["parent"] = MOUNT if parents[i] < 0 else names[parents[i]]
        entry["origin"] = origin_document(link.placement)
        if link.joint != "revolute" or not _exactly(link.axis, [0.0, 0.0, 1.0]):
            entry["joint"] = {"type": link.joint, "axis": _floats(link.axis)}
        links.append(entry | _body(link.inertial))
    out: dict = {}
    if not _exactly(arm.mount, np.eye(4)):
        out["mount"] = {"origin": origin_document(arm.mount)}
    out["links"] = links
    tips = arm.tips
    if len(tips) == 1 and tips[0].name == arm.name and tips[0].link == len(arm.links) - 1:
        out["tip"] = {"origin": origin_document(tips[0].pose)}
    else:
        out["tips"] = {tip.name: {"link": names[tip.link], "origin": origin_document(tip.pose)} for tip in tips}
    return out


def robot_document(description: RobotDescription) -> dict:
    """The robot file mapping of ``description`` (see the module docstring): plain dicts, lists, strings and
    floats."""
    base = description.base
    return {
        "name": description.name,
        "base": {"kind": description.kind, "mass": base.mass, "inertia": _inertia(base.inertia)},
        "arms": {arm.name: _arm(arm) for arm in description.arms},
    }
