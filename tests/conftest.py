"""Shared fixtures: the paper's dual-arm robot, the spatial three-arm robot.

Helpers that are not fixtures live in tests/support (``from support.robots import random_state``); a test
module never imports another one, nor this file.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support.robots import ROBOTS, robot_from

from spacectl import Robot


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
