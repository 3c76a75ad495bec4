"""Shared fixtures: ``cli`` (spacectl's command line), the paper's dual-arm robot, the spatial three-arm robot.

Helpers that are not fixtures live in tests/support (``from support.robots import random_state``); a test
module never imports another one, nor this file.
"""

from __future__ import annotations

import pytest
from support.cli import Cli
from support.robots import ROBOTS, robot_from

from spacectl import Robot


@pytest.fixture(scope="session")
def cli() -> Cli:
    """``cli("run", path, "--out", out)`` runs ``spacectl run PATH --out OUT`` in this process and gives its
    exit code, stdout and stderr; ``cli.process(...)`` runs the console script in a process of its own,
    ``cli.popen(...)`` starts one to signal (tests/support/cli.py)."""
    return Cli()


@pytest.fixture(scope="session")
def paper_robot() -> Robot:
    return robot_from(ROBOTS / "paper_dual_arm.yaml")


@pytest.fixture(scope="session")
def spatial_robot() -> Robot:
    return robot_from(ROBOTS / "spatial_three_arm.yaml")


@pytest.fixture(scope="session", params=["paper_dual_arm", "spatial_three_arm"])
def any_robot(request) -> Robot:
    return robot_from(ROBOTS / f"{request.param}.yaml")
