"""Shared fixtures: the paper's dual-arm robot, the spatial three-arm robot, random states."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from spacectl import Robot, load_robot

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ROOT / "scenarios" / "robots"
PAPER_Q0 = np.array([0.8, 1.5, *np.radians([-15.0, 30.0, -120.0, 45.0, 0.0, 120.0, -75.0])])


def robot_from(path: Path) -> Robot:
    """The robot of a file, through the production loader (``spacectl.load_robot``)."""
    return load_robot(path)


@pytest.fixture(scope="session")
def paper_robot() -> Robot:
    return robot_from(ROBOTS / "paper_dual_arm.yaml")


@pytest.fixture(scope="session")
def spatial_robot() -> Robot:
    return robot_from(ROBOTS / "spatial_three_arm.yaml")


@pytest.fixture(scope="session", params=["paper_dual_arm", "spatial_three_arm"])
def any_robot(request) -> Robot:
    return robot_from(ROBOTS / f"{request.param}.yaml")


RECORDED_METRICS = Path(__file__).parent / "data" / "paper_metrics_main.json"


def assert_matches_recorded(m, run: str) -> None:
    """Metrics ``m`` of a paper run ("case_c/ctc") equal those recorded in tests/data/paper_metrics_main.json
    to issue 12's 1e-9 relative or 1e-12 absolute, DOF by DOF."""
    recorded = json.loads(RECORDED_METRICS.read_text())["runs"][run]
    for key in ("rms_error", "rms_input"):
        got = getattr(m, key)
        assert got.keys() == recorded[key].keys(), (run, key)
        for dof, value in recorded[key].items():
            assert got[dof] == pytest.approx(value, rel=1e-9, abs=1e-12), (run, key, dof)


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
