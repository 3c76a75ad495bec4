"""Performance indicators of a run: the RMS of Eq. 43 per DOF, and peak error, final error, momentum drift.

All are pure functions of the sampled time series (one sample per control instant, N_S samples), so they
can be recomputed from a stored run. A diverged run has no indicators: its numbers would mean nothing. A
run whose indicators overflow (finite samples so large that the sum of squares of Eq. 43 is not a float)
has diverged too, at the first instant where that sum overflows (:func:`overflow_time`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from .result import RunResult, Status

__all__ = ["Metrics", "metrics", "overflow_time", "rms", "sci", "with_overflow"]


def sci(value: float | None) -> str:
    """Three significant digits in scientific notation, as in the paper's Table 4 (``4.09e-04``); ``-`` for none."""
    return "-" if value is None else f"{value:.2e}"


def rms(x: np.ndarray) -> np.ndarray:
    """sqrt(1/N_S sum_i x(i)^2) per column: Eq. 43a for the errors, 43b-c for the inputs."""
    x = np.asarray(x, dtype=float)
    return np.sqrt(np.mean(x * x, axis=0))


@dataclass(frozen=True)
class Metrics:
    """The indicators of one run; per-DOF dicts keyed by DOF name, ``None`` where the run diverged."""

    scenario: str
    controller: str
    status: Status
    diverged_at: float | None
    rms_error: dict[str, float] | None
    rms_input: dict[str, float] | None
    peak_error: dict[str, float] | None
    final_error: dict[str, float] | None
    momentum_drift: dict[str, float] | None
    samples: int

    def to_dict(self) -> dict:
        return asdict(self)


def overflow_time(run: RunResult) -> float | None:
    """The first sampling instant at which the running sum of squares of the error or the input (Eq. 43)
    is not finite; the last instant if only the momentum residual is not; None when every indicator is
    a number. Overflow here is expected, so numpy is told not to warn about it."""
    if len(run.t) == 0:
        return None
    first = len(run.t)
    with np.errstate(over="ignore", invalid="ignore"):
        for x in (run.e, run.F):
            sums = np.cumsum(np.square(np.asarray(x, dtype=float)), axis=0)
            bad = np.flatnonzero(~np.isfinite(sums).all(axis=1))
            if bad.size:
                first = min(first, int(bad[0]))
        residual_ok = np.isfinite(np.linalg.norm(run.momentum_residual[:3])) and np.isfinite(
            np.linalg.norm(run.momentum_residual[3:])
        )
    if first < len(run.t):
        return float(run.t[first])
    return None if residual_ok else float(run.t[-1])


def with_overflow(run: RunResult) -> RunResult:
    """``run``, marked diverged at :func:`overflow_time` if its indicators overflow (as it is stored)."""
    if run.status != Status.OK:
        return run
    at = overflow_time(run)
    return run if at is None else replace(run, status=Status.DIVERGED, diverged_at=at)


def metrics(run: RunResult) -> Metrics:
    """Eq. 43 and friends for a run. ``momentum_drift`` is the change of [P, L] not explained by the
    impulse of the base wrench (F_B and f_D on the base), linear (kg m/s) and angular (kg m^2/s): zero up
    to the integrator's error, since the joint torques are internal."""
    names = run.dof_names
    run = with_overflow(run)

    def per_dof(values: np.ndarray) -> dict[str, float]:
        return {name: float(v) for name, v in zip(names, values, strict=True)}

    if run.status != Status.OK:
        return Metrics(
            run.scenario, run.controller, run.status, run.diverged_at, None, None, None, None, None, len(run.t)
        )
    residual = run.momentum_residual
    return Metrics(
        scenario=run.scenario,
        controller=run.controller,
        status=run.status,
        diverged_at=None,
        rms_error=per_dof(rms(run.e)),
        rms_input=per_dof(rms(run.F)),
        peak_error=per_dof(np.max(np.abs(run.e), axis=0)),
        final_error=per_dof(np.abs(run.e[-1])),
        momentum_drift={"linear": float(np.linalg.norm(residual[:3])), "angular": float(np.linalg.norm(residual[3:]))},
        samples=len(run.t),
    )
