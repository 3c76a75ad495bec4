"""A resolved scenario simulated: one of its controllers in closed loop on its true plant.

The scenario layer only resolves (:class:`spacectl.scenario.resolve.Scenario` holds the robot, the plant,
the reference, f_D and the controllers); running it is this layer's. ``spacectl.simulate`` is
:func:`simulate`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import LoopInputs, Progress
    from ..sim.result import RunResult

__all__ = ["loop_inputs", "simulate", "simulate_batch"]


def loop_inputs(scenario: Scenario, controller: str) -> LoopInputs:
    """What the closed loop of the scenario's controller ``controller`` on its true plant is made of (the law
    at its period, Eqs. 25-40, the plant Eqs. 1-23 under f_D, Eq. 42). Raises :class:`KeyError` for a
    controller the scenario does not have."""
    from ..sim.loop import LoopInputs  # numba and the kernels: only where a run is made

    if controller not in scenario.controllers:
        known = ", ".join(scenario.controllers)
        raise KeyError(f"scenario {scenario.name!r} has no controller {controller!r} (it has: {known})")
    law = scenario.controllers[controller]
    sim = scenario.spec.simulation
    return LoopInputs(
        scenario=scenario.name,
        controller=law,
        nominal=scenario.robot,
        plant=scenario.plant,
        reference=scenario.reference,
        disturbance=scenario.disturbance,
        q0=scenario.q0,
        dq0=scenario.dq0,
        duration=sim.duration,
        substeps=sim.substeps_for(law.period),
        max_error=sim.max_error,
        reference_latency=scenario.spec.trajectory.reference_latency,
        sensors=scenario.sensors,
        actuators=scenario.actuators,
    )


def simulate(
    scenario: Scenario,
    controller: str,
    *,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> RunResult:
    """Run the scenario's controller ``controller`` in closed loop on the true plant (the sampled-data loop
    of :func:`~spacectl.sim.loop.closed_loop`: the law at its period, Eqs. 25-40, the plant Eqs. 1-23 under
    f_D, Eq. 42). ``progress`` and ``stop``: see :func:`~spacectl.sim.loop.closed_loop`. Raises
    :class:`KeyError` for a controller the scenario does not have."""
    from ..sim.loop import closed_loop

    inputs = loop_inputs(scenario, controller)
    return closed_loop(
        **{f.name: getattr(inputs, f.name) for f in dataclasses.fields(inputs)}, progress=progress, stop=stop
    )


def simulate_batch(
    runs: Sequence[tuple[Scenario, str]],
    *,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    states: bool = True,
) -> list[RunResult]:
    """:func:`simulate` of each (scenario, controller) of ``runs``, in lockstep in one compiled loop
    (:func:`~spacectl.sim.batch_loop.closed_loop_batch`: the same result for each, bit for bit); the runs
    must share :func:`~spacectl.sim.batch_loop.batch_key`. ``states=False``: the lockstep runs record t, e
    and F alone (what their indicators need), their q, dq, q_d, dq_d and signals left with no rows."""
    from ..sim.batch_loop import closed_loop_batch

    return closed_loop_batch([loop_inputs(s, c) for s, c in runs], progress=progress, stop=stop, states=states)
