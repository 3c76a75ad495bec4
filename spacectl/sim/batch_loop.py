"""Several runs of one structure simulated together (:func:`closed_loop_batch`): those the structure-of-arrays
loop takes (:mod:`spacectl.sim.planar_batch_loop`: a planar robot under a built-in law) step in lockstep in
one compiled loop, the run index innermost; every other run is made by the single loop
(:func:`~spacectl.sim.loop.closed_loop`). Either way each run's result is bit for bit the single loop's
(``tests/test_planar_batch_loop.py``, ``tests/test_batch_loop.py``). :func:`batch_key` says what runs must
share to be given to one call, :func:`batchable` which runs a sweep gives in batches.

A lockstep loop of runs each in its own layout (per run the sample and the RK4 arithmetic, the plant's
dynamics of all runs in one batched call) was measured no faster than the runs alone (payload_mc's 144
runs on 2 workers: 30.8 s alone, 35.1 s in batches of 16): gathering each run's state and binding its
arrays cost what the batched kernels saved. It was removed for the structure-of-arrays loop, whose every
array holds all the runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numba
from numba.extending import is_jitted

from .loop import (
    Interrupted,
    LoopInputs,
    Prepared,
    Progress,
    RunResult,
    chunk_samples,
    closed_loop,
    sample_count,
    warm_up,
)
from .planar_batch_loop import SoaBatch, disturbance_structure, soa_inputs, soa_loop

__all__ = ["BATCH_BYTES", "batch_key", "batchable", "closed_loop_batch", "runs_in_memory"]


def batchable(inputs: LoopInputs) -> bool:
    """Whether a sweep makes this run in a batch: its law is compiled and the structure-of-arrays loop takes
    it (:func:`~spacectl.sim.planar_batch_loop.soa_inputs`); any other run is made alone."""
    return is_jitted(inputs.controller.law) and soa_inputs(inputs)


STRUCTURE = ("parent", "joint_type", "axis", "R_fix", "p_fix", "v_index")
"""The plant's Model fields the runs of a batch share (the batched kernels stack the rest: masses, CoMs,
inertias)."""


def batch_key(inputs: LoopInputs) -> tuple:
    """What runs must share to be made in one batch: the law and its signals, the sampling period, the RK4
    substeps and the number of samples, the robot's structure (the tree, joint types and coordinates, which
    a batched kernel stacks) and the types of everything the compiled loop takes per run (the parameters'
    form, a matrix or per-DOF gain, say). Sensors, actuators, disturbances, payloads and gains may differ."""
    c, model = inputs.controller, inputs.plant.model
    n_samples = sample_count(inputs.duration, c.period)
    structure = (model.kind, *(getattr(model, f).tobytes() for f in STRUCTURE))
    types = (numba.typeof(c.params), numba.typeof(c.new_memory()))
    return (c.law, bool(c.signals), c.period, int(inputs.substeps), n_samples, structure, types)


BATCH_BYTES = 256 * 2**20
"""The recorded series one batch holds at most (every run's, until the batch ends): t, e and F of a sweep's
runs measured and not kept, 6.1 MB for a 10 s CTC run of the paper's robot at 0.25 ms (a batch of 42 at most),
1.5 MB at 1 ms."""


def runs_in_memory(inputs: LoopInputs, states: bool = False) -> int:
    """How many runs like ``inputs`` one batch may hold (:data:`BATCH_BYTES` of their series: t, e and F, and
    with ``states`` q, dq, q_d, dq_d and the law's signals too), at least 1."""
    nq, nv = inputs.q0.size, inputs.dq0.size
    n = sample_count(inputs.duration, inputs.controller.period)
    per_sample = 1 + 2 * nv + (2 * nq + 2 * nv + len(inputs.controller.signals) * nv if states else 0)
    return max(1, BATCH_BYTES // (8 * n * per_sample))


def closed_loop_batch(
    runs: Sequence[LoopInputs],
    *,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    states: bool = True,
) -> list[RunResult]:
    """Simulate the runs, each :class:`RunResult` bit for bit :func:`~spacectl.sim.loop.closed_loop`'s for it:
    the runs the structure-of-arrays loop takes in lockstep (one call per group whose disturbance tables
    share their structure), the others one after the other. The runs must share :func:`batch_key`
    (ValueError otherwise). The loops return to Python every :data:`~spacectl.sim.loop.STEPS_PER_CHUNK` RK4
    steps of a run: ``progress`` is told the simulated time reached and, if ``stop()`` is true, the batch ends
    with :class:`~spacectl.sim.loop.Interrupted` (nothing of it kept). A lockstep result's wall_time is its
    share of its group's (the group's over K), its compile_time the group's. ``states=False``: the lockstep
    runs record t, e and F alone (a sweep's run measured and not kept), their q, dq, q_d, dq_d and signals
    with no rows; the same t, e and F, bit for bit."""
    if not runs:
        return []
    if len({batch_key(x) for x in runs}) > 1:
        raise ValueError("the runs of a batch must share their law, period, substeps, duration and structure")
    results: list[RunResult | None] = [None] * len(runs)
    groups: dict[bytes, list[int]] = {}
    for i, x in enumerate(runs):
        if batchable(x):  # a group shares its disturbance's structure: soa_group holds for it
            groups.setdefault(disturbance_structure(x.disturbance[0]), []).append(i)
    for where in (w for w in groups.values() if len(w) > 1):
        prepared = [Prepared(runs[i], True) for i in where]
        for i, result in zip(where, _closed_loop_soa(prepared, progress, stop, states), strict=True):
            results[i] = result
    for i, x in enumerate(runs):
        if results[i] is None:
            fields = {name: getattr(x, name) for name in x.__dataclass_fields__}
            results[i] = closed_loop(**fields, progress=progress, stop=stop)
    return [r for r in results if r is not None]


def _closed_loop_soa(prepared: list[Prepared], progress: Progress | None, stop, states: bool) -> list[RunResult]:
    """The runs by the structure-of-arrays loop (:class:`~spacectl.sim.planar_batch_loop.SoaBatch`)."""
    first = prepared[0]
    n_samples, period, substeps = first.n_samples, first.inputs.controller.period, int(first.inputs.substeps)
    soa = SoaBatch(prepared, states)

    def call(k_begin: int, k_end: int) -> None:
        soa.advance(k_begin, k_end, period, substeps, n_samples)

    start = time.perf_counter()
    warm_up(soa_loop, progress, lambda: call(0, 0))  # compiles, or loads; an empty range changes nothing
    compiled = time.perf_counter()
    chunk = chunk_samples(substeps)
    k = 0
    while k < n_samples and soa.going(k):
        k_end = min(n_samples, k + chunk)
        call(k, k_end)
        k = k_end
        if progress is not None:
            progress("running", min(k, n_samples - 1) * period)
        if stop is not None and k < n_samples and stop():
            name = first.inputs.controller.name
            raise Interrupted(f"a batch of {len(prepared)} runs of {name} stopped at t = {k * period:g} s")
    soa.finish()
    wall = (time.perf_counter() - compiled) / len(prepared)
    return [
        run.result(int(soa.count[i]), float(soa.diverged_at[i]), wall, compiled - start)
        for i, run in enumerate(prepared)
    ]
