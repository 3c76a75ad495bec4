"""Inverse kinematics to end-effector goals (spacectl/model/ik.py) on the shipped spatial robot's arms.

Run by ``make bench`` (``--targets N`` per arm and spread, default 50). For each arm (7 joints with a pose
goal: redundant; 6 with a pose; 4 with a position: redundant) and each spread of the joint angles the
targets are made from (normal, 0.3 and 1.0 rad about the initial posture, by forward kinematics, so every
target is reachable): how many are reached, the median and worst time of one solve, the worst task error and
the worst null-space component of the gradient of |theta - theta_0|^2 (taken from the SVD, not from the
solver), which the redundancy rule makes vanish.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from spacectl import load_robot
from spacectl.model.ik import Goal, IKError, path_dofs, solve_goals
from spacectl.model.spatial import rotation_vector

ROBOT = Path(__file__).resolve().parents[1] / "scenarios" / "robots" / "spatial_three_arm.yaml"
JOINTS_DEG = {
    "left": [0.0, -30.0, 0.0, 60.0, 0.0, 40.0, 0.0],
    "right": [0.0, -20.0, 40.0, 0.0, 30.0, 0.0],
    "short": [0.0, 30.0, -60.0, 30.0],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=50)
    args = parser.parse_args()
    robot = load_robot(ROBOT)
    q0 = robot.configuration([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], {a: np.radians(v) for a, v in JOINTS_DEG.items()})
    shift = robot.nq - robot.nv
    solve_goals(robot, q0, [Goal("right", robot.forward_kinematics(q0).tip("right")[1])])  # kernels loaded
    print(f"{'arm':6} {'spread':>6} {'reached':>8} {'median ms':>10} {'worst ms':>9} {'task err':>9} {'null grad':>9}")
    for tip in JOINTS_DEG:
        free = path_dofs(robot, tip)
        pose = tip != "short"
        for spread in (0.3, 1.0):
            rng = np.random.default_rng(0)
            times, worst_e, worst_g, reached = [], 0.0, 0.0, 0
            for _ in range(args.targets):
                target_q = q0.copy()
                target_q[free + shift] += rng.normal(scale=spread, size=free.shape[0])
                R, p = robot.forward_kinematics(target_q).tip(tip)
                goal = Goal(tip, p, R if pose else None)
                start = time.perf_counter()
                try:
                    q = solve_goals(robot, q0, [goal])
                except IKError:
                    continue
                finally:
                    times.append(time.perf_counter() - start)
                reached += 1
                R_got, p_got = robot.forward_kinematics(q).tip(tip)
                err = float(np.max(np.abs(p_got - p)))
                if pose:
                    err = max(err, float(np.linalg.norm(rotation_vector(np.ascontiguousarray(R @ R_got.T)))))
                rows = goal.rows(False)
                _, _, Vt = np.linalg.svd(robot.tip_jacobian(q, tip)[rows][:, free])
                null = Vt[len(rows) :]
                grad = float(np.linalg.norm(null @ (q[free + shift] - q0[free + shift]))) if len(null) else 0.0
                worst_e, worst_g = max(worst_e, err), max(worst_g, grad)
            median, worst = statistics.median(times) * 1e3, max(times) * 1e3
            print(
                f"{tip:6} {spread:6.1f} {reached:>4}/{args.targets:<3} {median:10.2f} {worst:9.2f} "
                f"{worst_e:9.1e} {worst_g:9.1e}"
            )


if __name__ == "__main__":
    main()
