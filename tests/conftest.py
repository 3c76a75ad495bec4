"""Shared fixtures: the paper's dual-arm robot, the spatial three-arm robot.

Helpers that are not fixtures live in tests/support (``from support.robots import random_state``); a test
module never imports another one, nor this file.
"""

from __future__ import annotations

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
