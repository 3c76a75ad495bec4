"""Microseconds per sample of the batched dynamics kernels (spacectl.model.batch_dynamics) beside the scalar
kernels they reproduce bit for bit, on the paper's robot and the servicer, for batch sizes K = 1 ... 128.

Run by ``make bench``. Both are timed from compiled code, as the closed loop calls them: the scalar side is a
numba loop calling ``forward_dynamics`` (or ``mass_matrix_and_bias``) on each of K states in turn, the
batched side one call of ``forward_dynamics_batch`` (or ``mass_matrix_and_bias_batch``) on the K states at
once, each repeated until it takes about MIN_SECONDS; the samples' masses, CoMs and inertias differ (drawn as
a payload Monte Carlo would). The two are interleaved, round after round, on the process's CPU time (so that
other work on a shared machine counts less), and each figure is the median over the rounds. The speedup
is scalar / batched per sample; the best K is the one of the least batched time per sample.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit

from spacectl import Robot, load_robot
from spacectl.model import batch_dynamics, dynamics
from spacectl.model.draws import drawn

HERE = Path(__file__).resolve().parent
ROBOTS = [HERE.parent / "scenarios" / "robots" / name for name in ("paper_dual_arm.yaml", "servicer_ur5_panda.yaml")]
SIZES = (1, 4, 8, 16, 32, 64, 128)
ROUNDS = 7
MIN_SECONDS = 0.05  # per timing


@njit(cache=True, nogil=True)
def _scalar(fd: bool, model, data, q, v, F, reps: int) -> float:
    """reps times the scalar kernel on each of the K states (columns of q, v, F) in turn."""
    nq, nv, K = q.shape[0], v.shape[0], q.shape[1]
    qs, vs, Fs = np.empty(nq), np.empty(nv), np.empty(nv)
    acc = 0.0
    for _ in range(reps):
        for k in range(K):
            for i in range(nq):
                qs[i] = q[i, k]
            for i in range(nv):
                vs[i], Fs[i] = v[i, k], F[i, k]
            if fd:
                acc += dynamics.forward_dynamics(model, data, qs, vs, Fs)[0]
            else:
                H, C = dynamics.mass_matrix_and_bias(model, data, qs, vs)
                acc += H[0, 0] + C[0]
    return acc


@njit(cache=True, nogil=True)
def _batched(fd: bool, bmodel, bdata, q, v, F, active, reps: int) -> float:
    """reps calls of the batched kernel on the K states at once."""
    acc = 0.0
    for _ in range(reps):
        if fd:
            acc += batch_dynamics.forward_dynamics_batch(bmodel, bdata, q, v, F, active)[0, 0]
        else:
            H, C = batch_dynamics.mass_matrix_and_bias_batch(bmodel, bdata, q, v, active)
            acc += H[0, 0, 0] + C[0, 0]
    return acc


def states(robot: Robot, K: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q (nq, K), v (nv, K), F (nv, K)) at random states (unit quaternions for a spatial base)."""
    q = rng.uniform(-np.pi, np.pi, (robot.nq, K))
    if robot.kind == "spatial":
        quat = rng.normal(size=(4, K))
        q[3:7] = quat / np.linalg.norm(quat, axis=0)
    return q, rng.normal(size=(robot.nv, K)), 10.0 * rng.normal(size=(robot.nv, K))


def cpu_seconds(fn: Callable[[int], object], reps: int) -> float:
    start = time.process_time()
    fn(reps)
    return time.process_time() - start


def per_sample(robot: Robot, K: int, rounds: int) -> dict[str, tuple[float, float]]:
    """{kernel: (scalar us, batched us) per sample}, medians over interleaved rounds."""
    rng = np.random.default_rng(K)
    bmodel = batch_dynamics.stack([drawn(robot.model, rng) for _ in range(K)])
    bdata = batch_dynamics.make_batch_data(bmodel)
    q, v, F = states(robot, K, rng)
    active = np.ones(K, dtype=np.bool_)
    out = {}
    for name, fd in (("forward_dynamics", True), ("mass_matrix_and_bias", False)):
        scalar = lambda reps, fd=fd: _scalar(fd, robot.kernel_model, robot.data, q, v, F, reps)  # noqa: E731
        batched = lambda reps, fd=fd: _batched(fd, bmodel, bdata, q, v, F, active, reps)  # noqa: E731
        scalar(1), batched(1)  # compiled (or loaded from the cache) before any timing
        reps = max(1, int(MIN_SECONDS / max(cpu_seconds(scalar, 20) / 20, 1e-7)))
        a, b = [], []
        for _ in range(rounds):  # A, B, A, B, ...: the machine's load shared between the two
            a.append(cpu_seconds(scalar, reps))
            b.append(cpu_seconds(batched, reps))
        out[name] = (1e6 * statistics.median(a) / (reps * K), 1e6 * statistics.median(b) / (reps * K))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=ROUNDS, help="interleaved timings per figure (median)")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="batch sizes K")
    args = parser.parse_args(argv)
    header = f"{'robot':<20} {'nv':>3} {'kernel':<22} {'K':>4}  {'scalar us':>9}  {'batched us':>10}  {'speedup':>7}"
    print(header)
    print("-" * len(header))
    best: dict[tuple[str, str], tuple[float, int, float]] = {}
    for path in ROBOTS:
        robot = load_robot(path)
        for K in args.sizes:
            for name, (us_scalar, us_batch) in per_sample(robot, K, args.rounds).items():
                speedup = us_scalar / us_batch
                row = f"{robot.name:<20} {robot.nv:>3} {name:<22} {K:>4}  {us_scalar:>9.2f}  {us_batch:>10.2f}"
                print(f"{row}  {speedup:>6.2f}x")
                key = (robot.name, name)
                if key not in best or us_batch < best[key][0]:
                    best[key] = (us_batch, K, speedup)
    print(f"(per sample, CPU time, median of {args.rounds} interleaved rounds; speedup = scalar / batched)")
    print()
    for (robot_name, name), (us, K, speedup) in best.items():
        print(f"best K for {name} on {robot_name}: {K} ({us:.2f} us per sample, {speedup:.2f}x the scalar kernel)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
