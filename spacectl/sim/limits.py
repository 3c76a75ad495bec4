"""Bounds that keep every scenario that validates finite in time and memory, checked before anything runs.

A run preallocates its time series (one row of ``2 nq + 5 nv + 1`` floats per sampling instant; with a
``sensors:`` section ``nq + 3 nv`` more, the measurements and their noise tables, with ``actuators:`` ``nv``), takes
``substeps`` RK4 steps per control period and tabulates its noise disturbances in advance; each is a
product of scenario numbers that a typo makes astronomically large (``max_step: 1e-12``, ``duration: 1e5``,
a noise ``dt: 1e-8``). The checks here compute what a scenario would need and report, at the field to
change, every need over its limit, with the number. The defaults (``simulation.limits``) leave the paper's
scenarios a margin of about 40x (its largest run: 40,001 samples, 2.6e6 floats, 4e4 RK4 steps) and are
raised there when a user means it.

The same pass refuses numbers that would run but mean nothing: a controller that samples fewer than
:data:`MIN_PERIODS` times over the simulation, a reference that reaches its goal in fewer than
:data:`MIN_PERIODS` of its periods (a step: an RMS of exactly zero, or a division by t_f ~ 0), positions
that overflow the inverse kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterator, Mapping

from ..schema.scenario import ScenarioFile
from .loop import sample_count

__all__ = ["MAX_POSITION", "MIN_PERIODS", "noise_problems", "position_problems", "run_problems"]

MIN_PERIODS = 10
"""Fewest control periods in a simulation and in the trajectory's rest-to-rest time."""

MAX_POSITION = 1.0e6
"""Largest |coordinate| of a base position or grasp target (m): 1000 km, far past any workspace."""

Loc = tuple[Hashable, ...]
Problems = list[tuple[Loc, str]]


def position_problems(spec: ScenarioFile) -> Problems:
    """Base-position and grasp-target coordinates too far out for the IK to stay finite."""
    return [
        (loc, f"{x:.3g} m is more than {MAX_POSITION:.0e} m from the origin")
        for loc, x in _positions(spec)
        if abs(x) > MAX_POSITION
    ]


def noise_problems(spec: ScenarioFile) -> Problems:
    """Noise tables over ``simulation.limits.noise_values`` in total, found before they are drawn."""
    if spec.disturbances is None or spec.simulation is None:
        return []
    limit, total = spec.simulation.limits.noise_values, 0
    for i, d in enumerate(spec.disturbances):
        if d.noise is None:
            continue
        total += (math.ceil(spec.simulation.duration / d.noise.dt) + 1) * len(d.dofs)
        if total > limit:
            message = f"noise tables would hold {total:.3g} values, over the limit {limit:.3g}"
            return [(("disturbances", i, "noise", "dt"), _raise(message, "noise_values"))]
    return []


def run_problems(spec: ScenarioFile, periods: Mapping[str, float], nq: int, nv: int) -> Problems:
    """Each controller's samples, RK4 steps and recorded floats against the limits, and durations too short
    to measure; ``periods`` maps controller names to their delta. One problem per field and kind, for the
    controller that needs the most."""
    sim, limits = spec.simulation, spec.simulation.limits
    worst: dict[tuple[Loc, str], tuple[float, str]] = {}

    def need(loc: Loc, kind: str, amount: float, message: str) -> None:
        if (loc, kind) not in worst or amount > worst[(loc, kind)][0]:
            worst[(loc, kind)] = (amount, message)

    row = 2 * nq + 5 * nv + 1
    # q_m, dq_m and the sensors' noise tables on q and dq (drawn ahead, one row per sample); F_cmd
    row += (nq + 3 * nv if spec.sensors is not None else 0) + (nv if spec.actuators is not None else 0)
    for name, period in periods.items():
        if period > sim.duration:
            message = f"period {period:g} s is longer than the simulation ({sim.duration:g} s)"
            need(("controllers", name, "period"), "period", period, message)
            continue
        few = f"is fewer than {MIN_PERIODS} periods of controller {name!r} ({period:g} s)"
        if sim.duration < MIN_PERIODS * period:
            need(("simulation", "duration"), "short", period, f"{sim.duration:g} s {few}: too few samples to measure")
        if spec.trajectory.duration < MIN_PERIODS * period:
            message = f"{spec.trajectory.duration:g} s {few}: the reference would be a step"
            need(("trajectory", "duration"), "short", period, message)
        n, substeps = sample_count(sim.duration, period), sim.substeps_for(period)
        if substeps > limits.substeps:
            message = f"controller {name!r} would take {substeps:.3g} RK4 steps per period, over {limits.substeps}"
            need(("simulation", "max_step"), "substeps", substeps, _raise(message, "substeps"))
        elif n * substeps > limits.steps:
            message = f"controller {name!r} would take {n * substeps:.3g} RK4 steps, over {limits.steps:.3g}"
            need(("simulation", "duration"), "steps", n * substeps, _raise(message, "steps"))
        if n * row > limits.floats:
            message = (
                f"controller {name!r} would record {n} samples x {row} = {n * row:.3g} floats, over {limits.floats:.3g}"
            )
            need(("simulation", "duration"), "floats", n * row, _raise(message, "floats"))
    return [(loc, message) for (loc, _), (_, message) in worst.items()]


def _raise(message: str, limit: str) -> str:
    return f"{message} (raise simulation.limits.{limit} if you mean it)"


def _positions(spec: ScenarioFile) -> Iterator[tuple[Loc, float]]:
    """(location, value) of every base-position and grasp-target coordinate."""
    if spec.initial is not None:
        for j, x in enumerate(spec.initial.base.position):
            yield ("initial", "base", "position", j), x
    for arm, goal in (spec.trajectory.goals if spec.trajectory is not None else {}).items():
        for j, x in enumerate(goal.tip or []):
            yield ("trajectory", "goals", arm, "tip", j), x
