"""The names of a robot's coordinates and their units, written once beside the names (paper Section 2.2).

DOFs: ``base_x, base_y, base_yaw`` (planar) or ``base_x, base_y, base_z, base_rx, base_ry, base_rz``
(spatial), then ``<arm>_j<i>``. The configuration q has a spatial base's attitude as a unit quaternion, so
its coordinates are the DOF names with ``base_rx, base_ry, base_rz`` replaced by ``base_qx .. base_qw``
(scalar last). The base's translations and prismatic joints are lengths (m, m/s, N); every other DOF is a
rotation (rad, rad/s, N m); which joints are prismatic is the robot's (its joint types), carried by a run
and its stored metrics as the names of its prismatic DOFs. The robot names its DOFs from here; the store,
the comparison and the reports name and unit the stored columns from here.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["PLANAR_BASE", "SPATIAL_BASE", "configuration_names", "coordinate_unit", "dof_units", "joint_of"]

PLANAR_BASE = ("base_x", "base_y", "base_yaw")
SPATIAL_BASE = ("base_x", "base_y", "base_z", "base_rx", "base_ry", "base_rz")
_LINEAR = SPATIAL_BASE[:3]  # every other DOF is a rotation (base attitude, revolute joints)
_ROTATION = ("rx", "ry", "rz")
_QUATERNION = ("qx", "qy", "qz", "qw")


def configuration_names(dof_names: Sequence[str], nq: int) -> list[str]:
    """Names of the configuration coordinates: the DOF names, with a spatial base's ``<p>rx, <p>ry, <p>rz``
    replaced by its quaternion ``<p>qx, <p>qy, <p>qz, <p>qw`` when q has one entry more than the DOFs."""
    names = list(dof_names)
    if nq == len(names):
        return names
    for i in range(len(names) - 2):
        prefix = names[i][:-2]
        if nq == len(names) + 1 and names[i : i + 3] == [prefix + r for r in _ROTATION]:
            return [*names[:i], *(prefix + c for c in _QUATERNION), *names[i + 3 :]]
    raise ValueError(f"cannot name {nq} configuration coordinates for the DOFs {', '.join(names)}")


def dof_units(name: str, joint: str = "revolute") -> tuple[str, str, str]:
    """(position, velocity, force) units of a DOF; ``joint``: an arm joint's type (a prismatic one slides)."""
    return ("m", "m/s", "N") if name in _LINEAR or joint == "prismatic" else ("rad", "rad/s", "N m")


def coordinate_unit(name: str, joint: str = "revolute") -> str:
    """The unit of a configuration coordinate (a quaternion component: 1); ``joint`` as in :func:`dof_units`."""
    if joint != "prismatic" and name.rsplit("_", 1)[-1] in _QUATERNION and name not in _LINEAR:
        return "1"
    return dof_units(name, joint)[0]


def joint_of(name: str, prismatic: Sequence[str]) -> str:
    """A DOF's joint type as :func:`dof_units` takes it, from the names of the robot's prismatic DOFs (what a
    run and its stored metrics carry: :attr:`spacectl.model.robot.Robot.prismatic_dofs`)."""
    return "prismatic" if name in prismatic else "revolute"
