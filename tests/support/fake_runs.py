"""Synthetic runs for the store tests: a RunResult with seeded random series (as the closed loop returns it),
the scenario document it is stored with, a provenance record, and the pid of a writer that has died."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from spacectl.sim.loop import RunResult
from spacectl.store.provenance import provenance, utc_now

PLANAR_DOFS = ("base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2")
SPATIAL_DOFS = ("base_x", "base_y", "base_z", "base_rx", "base_ry", "base_rz", "arm1_j1")
DOC = {"name": "synthetic", "robot": "/robots/r.yaml", "simulation": {"duration": 1.0}}


def fake_run(dofs=PLANAR_DOFS, nq: int | None = None, n: int = 40, diverged_at: float | None = None) -> RunResult:
    """A RunResult with random series (seeded), as closed_loop returns it."""
    rng = np.random.default_rng(7)
    nv = len(dofs)
    nq = nv if nq is None else nq

    def series(width: int) -> np.ndarray:
        return rng.normal(size=(n, width))

    return RunResult(
        scenario="synthetic",
        controller="ctl",
        dof_names=tuple(dofs),
        period=1e-3,
        substeps=4,
        status="ok" if diverged_at is None else "diverged",
        diverged_at=diverged_at,
        t=np.arange(n) * 1e-3,
        q=series(nq),
        dq=series(nv),
        q_d=series(nq),
        dq_d=series(nv),
        F=series(nv),
        e=series(nv) * 1e-4,
        momentum_residual=rng.normal(size=6) * 1e-14,
        wall_time=0.5,
    )


def prov() -> dict:
    """The provenance of a synthetic run of :data:`DOC`, stored by ``spacectl run``."""
    return provenance(DOC, wall_time=0.5, started_at=utc_now(), command=["spacectl", "run"])


def dead_pid() -> int:
    """The pid of a process of this host that has exited: a writer whose leftovers in a store are stale."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid
