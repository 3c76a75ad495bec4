"""Microseconds per call of spacectl's H, C and forward dynamics beside Pinocchio's crba, rnea and aba.

Run by ``make bench``. Both libraries are timed the same way from Python (timeit, median of several
repeats, after a warm-up that also compiles the numba kernels) on the same random state, Pinocchio on the
URDF that :func:`spacectl.urdf.robot_to_urdf` exports. The Pinocchio columns are in Pinocchio's own
coordinates (no conversion): they time the algorithms, not the comparison of tests/test_pinocchio.py.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from spacectl import Robot
from spacectl.robot_file import RobotFile
from spacectl.urdf import robot_to_urdf

HERE = Path(__file__).resolve().parent
ROBOTS = [HERE.parent / "scenarios" / "robots" / "paper_dual_arm.yaml", HERE / "spatial_two_7link.yaml"]
REPEATS = 7
MIN_SECONDS = 0.05  # per repeat


def load(path: Path) -> Robot:
    """The robot of a file, through ``load_robot`` when the loader is there."""
    try:
        from spacectl import load_robot

        return load_robot(path)
    except ImportError:
        return Robot(RobotFile.model_validate(yaml.safe_load(path.read_text())))


def pinocchio_model(robot: Robot) -> tuple[pin.Model, pin.Data]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{robot.name}.urdf"
        path.write_text(robot_to_urdf(robot.spec, robot.overrides))
        model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    return model, model.createData()


def state(robot: Robot, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random (q, dq, F) with a unit quaternion for a spatial base."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    attitude = rng.uniform(-np.pi, np.pi) if robot.kind == "planar" else quat / np.linalg.norm(quat)
    joints = {arm: rng.uniform(-np.pi, np.pi, len(robot.spec.arms[arm].links)) for arm in robot.arm_names}
    q = robot.configuration(rng.normal(size=3), attitude, joints)
    return q, rng.normal(size=robot.nv), 10.0 * rng.normal(size=robot.nv)


def microseconds(fn: Callable[[], object]) -> float:
    """Median over REPEATS of the time per call, each repeat looping long enough to be measurable."""
    for _ in range(3):
        fn()  # warm-up (numba compiles on the first call)
    timer = timeit.Timer(fn)
    number = max(1, int(MIN_SECONDS / timer.timeit(number=10) * 10))
    return 1e6 * statistics.median(timer.repeat(repeat=REPEATS, number=number)) / number


def rows(robot: Robot) -> list[tuple[str, float, str, float]]:
    """(spacectl call, us, Pinocchio call, us) for H, C and forward dynamics."""
    model, data = pinocchio_model(robot)
    q, dq, F = state(robot)
    zero = np.zeros(robot.nv)
    pairs = [
        ("mass_matrix", lambda: robot.mass_matrix(q), "crba", lambda: pin.crba(model, data, q)),
        (
            "bias_forces",
            lambda: robot.bias_forces(q, dq),
            "rnea(a=0)",
            lambda: pin.rnea(model, data, q, dq, zero),
        ),
        (
            "forward_dynamics",
            lambda: robot.forward_dynamics(q, dq, F),
            "aba",
            lambda: pin.aba(model, data, q, dq, F),
        ),
    ]
    return [(ours, microseconds(f), theirs, microseconds(g)) for ours, f, theirs, g in pairs]


def main() -> int:
    header = f"{'robot':<20} {'nv':>3}  {'spacectl':<17} {'us':>9}  {'pinocchio':<10} {'us':>9}  {'ratio':>6}"
    print(header)
    print("-" * len(header))
    for path in ROBOTS:
        robot = load(path)
        for ours, t_ours, theirs, t_pin in rows(robot):
            line = f"{robot.name:<20} {robot.nv:>3}  {ours:<17} {t_ours:>9.2f}  {theirs:<10} {t_pin:>9.2f}"
            print(f"{line}  {t_ours / t_pin:>6.1f}")
    print(f"(median of {REPEATS} repeats; ratio = spacectl / Pinocchio)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
