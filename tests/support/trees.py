"""Random kinematic trees as model descriptions: branched arms, prismatic joints, axes and placements in any
direction, several tips, for tests that must hold for any robot and not only the shipped ones."""

from __future__ import annotations

import numpy as np

from spacectl.model.description import (
    ArmDescription,
    Inertial,
    LinkDescription,
    RobotDescription,
    TipDescription,
    rot_rpy,
)


def random_pose(rng: np.random.Generator, reach: float = 0.5) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot_rpy(*rng.uniform(-np.pi, np.pi, 3))
    T[:3, 3] = rng.uniform(-reach, reach, 3)
    return T


def random_inertial(rng: np.random.Generator) -> Inertial:
    """A physical body: principal moments from three extents (triangle inequality), rotated, off-centre CoM."""
    e = rng.uniform(0.05, 0.4, 3) ** 2
    principal = np.array([e[1] + e[2], e[0] + e[2], e[0] + e[1]])
    R = rot_rpy(*rng.uniform(-np.pi, np.pi, 3))
    mass = rng.uniform(0.5, 5.0)
    return Inertial(mass, rng.normal(scale=0.3, size=3), mass * R @ np.diag(principal) @ R.T)


def random_tree(rng: np.random.Generator, kind: str = "spatial", arms: int = 2, links: int = 5) -> RobotDescription:
    """A robot whose arms are random trees of ``links`` links (each link's parent any earlier link or the mount,
    a third of the joints prismatic, random unit axes), each arm with a tip on every leaf."""
    out = []
    for a in range(arms):
        parents = [-1] + [int(rng.integers(-1, i)) for i in range(1, links)]
        arm_links = []
        for i, p in enumerate(parents):
            joint = "prismatic" if rng.uniform() < 1 / 3 else "revolute"
            axis = rng.normal(size=3)
            arm_links.append(
                LinkDescription(
                    random_pose(rng), random_inertial(rng), joint, axis / np.linalg.norm(axis), parent=p,
                    name=f"a{a}_{joint[0]}{i}",
                )
            )  # fmt: skip
        leaves = [i for i in range(links) if i not in parents]
        tips = tuple(TipDescription(f"a{a}_tip{i}", i, random_pose(rng)) for i in leaves)
        out.append(ArmDescription(f"arm{a}", random_pose(rng, 1.0), tuple(arm_links), tips))
    base = random_inertial(rng)
    base = Inertial(rng.uniform(50.0, 200.0), np.zeros(3), base.inertia * 100.0)
    return RobotDescription("random_tree", kind, base, tuple(out))


def gripper(kind: str = "spatial") -> RobotDescription:
    """An arm of two links that branches into two fingers (links 2 and 3 both on link 1), one finger prismatic,
    with a tip on each finger; and a second, serial arm with the old single-tip form."""
    rng = np.random.default_rng(7)
    links = (
        LinkDescription(random_pose(rng), random_inertial(rng), name="shoulder"),
        LinkDescription(random_pose(rng), random_inertial(rng), "revolute", [1.0, 0.0, 0.0], name="elbow"),
        LinkDescription(random_pose(rng), random_inertial(rng), "revolute", [0.0, 1.0, 1.0], parent=1, name="left"),
        LinkDescription(random_pose(rng), random_inertial(rng), "prismatic", [0.0, 1.0, 0.0], parent=1, name="right"),
    )
    tips = (TipDescription("left_tip", 2, random_pose(rng)), TipDescription("right_tip", 3, random_pose(rng)))
    serial = tuple(LinkDescription(random_pose(rng), random_inertial(rng)) for _ in range(2))
    arms = (
        ArmDescription("hand", random_pose(rng), links, tips),
        ArmDescription("other", np.eye(4), serial, np.eye(4)),
    )
    return RobotDescription("gripper", kind, Inertial(100.0, np.zeros(3), np.diag([10.0, 12.0, 14.0])), arms)


def random_planar_tree(rng: np.random.Generator, arms: int = 2, links: int = 5) -> RobotDescription:
    """A planar robot whose frames keep the plane (``spacectl.model.tree.plane_aligned``): random branched arms,
    every placement a rotation about z (half of them composed with a half turn about x, which flips the
    joint's z) and an offset with a height, revolute joints about their z, a third prismatic along an axis in
    the plane, bodies with full inertia tensors and CoMs off the plane."""

    def placement(reach: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot_rpy(np.pi if rng.uniform() < 0.5 else 0.0, 0.0, rng.uniform(-np.pi, np.pi))
        T[:3, :3][np.abs(T[:3, :3]) < 1e-15] = 0.0  # rot_rpy's cos(pi) terms: exact zeros off the plane
        T[:3, 3] = rng.uniform(-reach, reach, 3)
        return T

    out = []
    for a in range(arms):
        parents = [-1] + [int(rng.integers(-1, i)) for i in range(1, links)]
        arm_links = []
        for i, p in enumerate(parents):
            prismatic = rng.uniform() < 1 / 3
            axis = np.array([*rng.normal(size=2), 0.0]) if prismatic else np.array([0.0, 0.0, 1.0])
            joint = "prismatic" if prismatic else "revolute"
            arm_links.append(
                LinkDescription(
                    placement(0.5), random_inertial(rng), joint, axis / np.linalg.norm(axis), parent=p,
                    name=f"a{a}_{joint[0]}{i}",
                )
            )  # fmt: skip
        leaves = [i for i in range(links) if i not in parents]
        tips = tuple(TipDescription(f"a{a}_tip{i}", i, placement(0.3)) for i in leaves)
        out.append(ArmDescription(f"arm{a}", placement(1.0), tuple(arm_links), tips))
    base = random_inertial(rng)
    return RobotDescription(
        "random_planar_tree",
        "planar",
        Inertial(rng.uniform(50.0, 200.0), np.zeros(3), base.inertia * 100.0),
        tuple(out),
    )
