"""The shipped robots (scenarios/robots), the paper's initial configuration and random states of a robot."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spacectl import Robot, load_robot

REPO = Path(__file__).resolve().parents[2]
ROBOTS = REPO / "scenarios" / "robots"
PAPER_Q0 = np.array([0.8, 1.5, *np.radians([-15.0, 30.0, -120.0, 45.0, 0.0, 120.0, -75.0])])


def robot_from(path: Path) -> Robot:
    """The robot of a file, through the production loader (``spacectl.load_robot``)."""
    return load_robot(path)


def packed(model) -> np.ndarray:
    """A Model's per-body arrays as one (nb, 25) table, [R_fix (9), p_fix (3), m, c (3), I (9)] a row, to
    compare two models whole."""
    nb = model.n_bodies
    return np.hstack(
        [model.R_fix.reshape(nb, 9), model.p_fix, model.mass[:, None], model.com, model.inertia.reshape(nb, 9)]
    )


def random_state(robot: Robot, rng: np.random.Generator, speed: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration (unit quaternion for a spatial base) and velocity of order ``speed``."""
    q = rng.uniform(-np.pi, np.pi, robot.nq)
    if robot.kind == "spatial":
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
    v = speed * rng.normal(size=robot.nv)
    return q, v
