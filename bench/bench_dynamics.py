"""Microseconds per call of spacectl's H, C and forward dynamics beside Pinocchio's crba, rnea and aba.

Run by ``make bench``. Both libraries are timed the same way from Python (timeit on the process's CPU
time, so that other work on a shared machine counts less; median of several repeats, after a warm-up that
also compiles the numba kernels) on the same random state, Pinocchio on the
URDF that :func:`spacectl.formats.urdf.robot_to_urdf` exports. The Pinocchio columns are in Pinocchio's own
coordinates (no conversion): they time the algorithms, not the comparison of tests/test_pinocchio.py.

Like for like: spacectl returns the caller's own array (a copy of its workspace; H full and symmetric),
while ``pin.crba``, ``pin.rnea`` and ``pin.aba`` return a reference to ``data.M``, ``data.tau`` and
``data.ddq`` (no copy; crba fills only the upper triangle of M). So each row gives two ratios: to the call
alone, and to the call plus ``.copy()`` of what it returns (``+copy``).

A second table times the kernels as the closed loop calls them, from compiled code (a numba loop of
``INNER`` calls on a moving state, so that nothing is hoisted out of it): ``mass_matrix_and_bias`` (what a
model-based law calls each sample), ``forward_dynamics`` (four per RK4 step) and their parts.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
from numba import njit

from spacectl import Robot, load_robot
from spacectl.formats.urdf import robot_to_urdf
from spacectl.model import dynamics, kinematics

HERE = Path(__file__).resolve().parent
ROBOTS = [HERE.parent / "scenarios" / "robots" / "paper_dual_arm.yaml", HERE / "spatial_two_7link.yaml"]
REPEATS = 7
MIN_SECONDS = 0.05  # per repeat


def load(path: Path) -> Robot:
    """The robot of a file, through the production loader."""
    return load_robot(path)


def pinocchio_model(robot: Robot) -> tuple[pin.Model, pin.Data]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{robot.name}.urdf"
        path.write_text(robot_to_urdf(robot.description, robot.overrides))
        model = pin.buildModelFromUrdf(str(path))
    model.gravity.setZero()
    return model, model.createData()


def state(robot: Robot, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random (q, dq, F) with a unit quaternion for a spatial base."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    attitude = rng.uniform(-np.pi, np.pi) if robot.kind == "planar" else quat / np.linalg.norm(quat)
    joints = {arm: rng.uniform(-np.pi, np.pi, len(robot.description.arm(arm).links)) for arm in robot.arm_names}
    q = robot.configuration(rng.normal(size=3), attitude, joints)
    return q, rng.normal(size=robot.nv), 10.0 * rng.normal(size=robot.nv)


def microseconds(fn: Callable[[], object]) -> float:
    """Median over REPEATS of the time per call, each repeat looping long enough to be measurable."""
    for _ in range(3):
        fn()  # warm-up (numba compiles on the first call)
    timer = timeit.Timer(fn, timer=time.process_time)
    number = max(1, int(MIN_SECONDS / timer.timeit(number=10) * 10))
    return 1e6 * statistics.median(timer.repeat(repeat=REPEATS, number=number)) / number


def rows(robot: Robot) -> list[tuple[str, float, str, float, float]]:
    """(spacectl call, us, Pinocchio call, us, us with a copy of its result) for H, C and forward dynamics."""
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
    return [
        (ours, microseconds(f), theirs, microseconds(g), microseconds(lambda g=g: g().copy()))
        for ours, f, theirs, g in pairs
    ]


INNER = 1000


@njit
def _in_loop(part: int, model, data, q, dq, F) -> None:
    """INNER calls of one kernel (part 0-5), the state nudged between calls."""
    for _ in range(INNER):
        q[-1] += 1e-9
        dq[-1] += 1e-9
        if part == 0:
            dynamics.mass_matrix_and_bias(model, data, q, dq)
        elif part == 1:
            dynamics.forward_dynamics(model, data, q, dq, F)
        elif part == 2:
            kinematics.frames(model, data, q)
        elif part == 3:
            dynamics.body_state(model, data, q)
        elif part == 4:
            dynamics.crba(model, data)
        else:
            dynamics.rnea_bias(model, data, dq)


COMPILED = ("mass_matrix_and_bias", "forward_dynamics", "  frames", "  body_state (frames, CoMs, I_w)",
            "  crba (H)", "  rnea_bias (C)")  # fmt: skip


def compiled_rows(robot: Robot) -> list[tuple[str, float]]:
    """(kernel, us per call from compiled code)."""
    q, dq, F = state(robot)
    data = robot.data
    dynamics.body_state(robot.kernel_model, data, q)
    out = []
    for part, name in enumerate(COMPILED):
        out.append((name, microseconds(lambda: _in_loop(part, robot.kernel_model, data, q, dq, F)) / INNER))  # noqa: B023
    return out


def main() -> int:
    header = (
        f"{'robot':<20} {'nv':>3}  {'spacectl':<17} {'us':>9}  {'pinocchio':<10} {'us':>9}  {'ratio':>6}"
        f"  {'+copy us':>9}  {'ratio':>6}"
    )
    print(header)
    print("-" * len(header))
    for path in ROBOTS:
        robot = load(path)
        for ours, t_ours, theirs, t_pin, t_copy in rows(robot):
            line = f"{robot.name:<20} {robot.nv:>3}  {ours:<17} {t_ours:>9.2f}  {theirs:<10} {t_pin:>9.2f}"
            print(f"{line}  {t_ours / t_pin:>6.2f}  {t_copy:>9.2f}  {t_ours / t_copy:>6.2f}")
    print(
        f"(median of {REPEATS} repeats; ratio = spacectl / Pinocchio; spacectl returns a copy, Pinocchio a"
        " reference to its data unless +copy)"
    )
    print()
    print(f"{'robot':<20} {'nv':>3}  {'called from compiled code':<34} {'us':>7}")
    for path in ROBOTS:
        robot = load(path)
        for name, us in compiled_rows(robot):
            print(f"{robot.name:<20} {robot.nv:>3}  {name:<34} {us:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
