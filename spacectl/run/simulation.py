"""A resolved scenario simulated: one of its controllers in closed loop on its true plant.

The scenario layer only resolves (:class:`spacectl.scenario.resolve.Scenario` holds the robot, the plant,
the reference, f_D and the controllers); running it is this layer's. ``spacectl.simulate`` is
:func:`simulate`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.loop import Progress
    from ..sim.result import RunResult

__all__ = ["simulate"]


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
    from ..sim.loop import closed_loop  # numba and the kernels: only where a run is made

    if controller not in scenario.controllers:
        known = ", ".join(scenario.controllers)
        raise KeyError(f"scenario {scenario.name!r} has no controller {controller!r} (it has: {known})")
    law = scenario.controllers[controller]
    sim = scenario.spec.simulation
    return closed_loop(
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
        progress=progress,
        stop=stop,
    )
