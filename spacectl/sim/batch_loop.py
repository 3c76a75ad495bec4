"""The closed loop of K runs in lockstep: one compiled function per law steps K samples of one structure
together, each with its own plant, parameters, memory, reference, disturbance, sensors and actuators.

At every sampling instant t_k each run still going does what :func:`~spacectl.sim.loop._run` does (the
reference, e and the divergence test, the sensors, the law, the actuators, the record: the loop's own
:func:`~spacectl.sim.loop.sample_inputs` and :func:`~spacectl.sim.loop.sample_outputs`); then the plant of
every run still going is integrated over the period by RK4 (Eqs. 1-23 under f_D, Eq. 42), each stage's
forward dynamics of all of them in one call (:func:`plant_dynamics`), the arithmetic around it per run
exactly that of :func:`~spacectl.sim.integrators.rk4_step_into`. A run that diverges, whose law's F is not
finite or whose plant's H has no Cholesky factor is masked out from then on; it keeps what it recorded
and its diverged_at and reason are those the single run gives. So every run's result is bit for bit that
of :func:`~spacectl.sim.loop.closed_loop` on its own (``tests/test_batch_loop.py``).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence

import numba
import numpy as np
from numba import njit
from numba.extending import is_jitted
from numba.typed import List

from ..model.dynamics import forward_dynamics
from ..model.spatial import copy_into, jit
from ..model.tree import failed
from .disturbances import signals_into
from .integrators import rk4_combine_into, rk4_stage_state_into, stage_input_into, stage_output_into
from .lawbind import bound
from .loop import (
    Interrupted,
    LoopInputs,
    Prepared,
    Progress,
    RunResult,
    _is_compiled,
    chunk_samples,
    sample_count,
    sample_inputs,
    sample_outputs,
    warm_up,
)
from .planar_batch_loop import SoaBatch, soa_group, soa_inputs, soa_loop

try:  # the batched kernels (structure of arrays, the sample index innermost)
    from ..model.batch_dynamics import forward_dynamics_batch, make_batch_data, stack
except ImportError:  # not installed: each run's own forward dynamics
    forward_dynamics_batch = make_batch_data = stack = None

__all__ = ["batch_key", "batch_loop_for", "batchable", "closed_loop_batch", "plant_dynamics"]


@jit
def _dynamics_each(plants, datas, qk, vk, going, stage: int, batch) -> None:
    """:func:`plant_dynamics` without the batched kernels: each run's forward_dynamics of
    :mod:`spacectl.model.dynamics`, one after the other (``batch`` unused)."""
    for i in range(len(plants)):
        if going[i]:
            data = datas[i]
            if stage == 0:
                forward_dynamics(plants[i], data, qk[i], vk[i], data.F_net)
            else:
                forward_dynamics(plants[i], data, data.q_s, data.v_s, data.F_net)


@jit
def _dynamics_batched(plants, datas, qk, vk, going, stage: int, batch) -> None:
    """:func:`plant_dynamics` by :func:`~spacectl.model.batch_dynamics.forward_dynamics_batch`: the runs'
    stage states gathered into its structure-of-arrays layout (sample index last), its accelerations and
    failures scattered back into each run's data."""
    bmodel, bdata, Q, V, F = batch
    for i in range(len(plants)):
        if going[i]:
            data = datas[i]
            q, v = (qk[i], vk[i]) if stage == 0 else (data.q_s, data.v_s)
            for a in range(q.shape[0]):
                Q[a, i] = q[a]
            for a in range(v.shape[0]):
                V[a, i] = v[a]
                F[a, i] = data.F_net[a]
    ddq = forward_dynamics_batch(bmodel, bdata, Q, V, F, going)
    status = bdata.status
    for i in range(len(plants)):
        if going[i]:
            data = datas[i]
            for a in range(ddq.shape[0]):
                data.ddq[a] = ddq[a, i]
            if status[i] != 0:
                data.status[0] = status[i]


plant_dynamics = _dynamics_each if forward_dynamics_batch is None else _dynamics_batched
"""The plant's forward dynamics q'' = H^-1 (F_net - C) (Eq. 4) of every run still going (``going[i]``) at
RK4 stage ``stage``, into each run's data.ddq (and data.status when H has no Cholesky factor): the state
(qk[i], vk[i]) at stage 0, else the stage's (data.q_s, data.v_s), and data.F_net: one call for all runs,
the batched kernels of :mod:`spacectl.model.batch_dynamics` where they are installed."""


def _batch(prepared: list[Prepared]) -> tuple:
    """What :func:`plant_dynamics` takes besides the runs: the stacked plants, their workspace and the
    structure-of-arrays buffers (q, v, F_net), or (0,) without the batched kernels."""
    if forward_dynamics_batch is None:
        return (0,)
    K = len(prepared)
    bmodel = stack([run.inputs.plant.model for run in prepared])
    nq, nv = prepared[0].q.size, prepared[0].v.size
    return (bmodel, make_batch_data(bmodel, K), np.zeros((nq, K)), np.zeros((nv, K)), np.zeros((nv, K)))


@njit(nogil=True, inline="always")
def _columns(samples):
    """The runs' entries as one typed list per field (reading a field of one run then touches that field
    alone, where taking a run's whole entry counts a reference to each of its arrays). Inlined: a cached
    function of its own would keep every law's parameter types in one cache index, which a process that
    has not built those types cannot read."""
    params = List()
    memory = List()
    nominal = List()
    nominal_data = List()
    plant = List()
    plant_data = List()
    terms = List()
    noise = List()
    reference = List()
    hardware = List()
    q = List()
    v = List()
    impulse = List()
    series = List()
    law_signals = List()
    qk = List()
    vk = List()
    values = List()
    max_error = np.empty(len(samples))
    for i in range(len(samples)):
        x = samples[i]
        params.append(x[0])
        memory.append((x[1], 0))  # a law without memory has an empty tuple: a typed list of those has no size
        nominal.append(x[2])
        nominal_data.append(x[3])
        plant.append(x[4])
        plant_data.append(x[5])
        terms.append(x[6])
        noise.append(x[7])
        reference.append(x[8])
        hardware.append(x[9])
        q.append(x[10])
        v.append(x[11])
        impulse.append(x[12])
        max_error[i] = x[13]
        series.append(x[14])
        law_signals.append(x[15])
        qk.append(x[16])
        vk.append(x[17])
        values.append(x[18])
    return (
        params, memory, nominal, nominal_data, plant, plant_data, terms, noise, reference, hardware, q, v, impulse,
        max_error, series, law_signals, qk, vk, values,
    )  # fmt: skip


@njit(nogil=True, inline="always")
def _rk4_step_batch(
    plants, datas, terms, noise, values, impulse, qk, vk, going, F_hold, t: float, dt: float, batch
) -> None:
    """One RK4 step of length dt from t of every run still going, F_hold[i] held: per run exactly
    :func:`~spacectl.sim.integrators.rk4_step_into`'s arithmetic, each stage's dynamics in one
    :func:`plant_dynamics` call."""
    n = len(plants)
    for stage in range(4):  # stages 2 and 3 at t + dt/2 from k1 and k2, stage 4 at t + dt from k3
        for i in range(n):
            if not going[i]:
                continue
            plant, data, terms_i, noise_i, values_i = plants[i], datas[i], terms[i], noise[i], values[i]
            if stage == 0:
                signals_into(terms_i, noise_i, t, values_i)
                stage_input_into(plant, data, terms_i, values_i, qk[i], vk[i], F_hold[i], data.k_q, 0)
            else:
                c = rk4_stage_state_into(data, stage, dt, qk[i], vk[i])
                if stage != 2:  # stage 3 is at stage 2's time: the same signals
                    signals_into(terms_i, noise_i, t + c, values_i)
                stage_input_into(plant, data, terms_i, values_i, data.q_s, data.v_s, F_hold[i], data.k_q, stage)
        plant_dynamics(plants, datas, qk, vk, going, stage, batch)
        for i in range(n):
            if not going[i]:
                continue
            data = datas[i]
            q = qk[i] if stage == 0 else data.q_s
            stage_output_into(plants[i].kind, q, data.ddq, data.F_net, data.k_v, data.k_p, stage)
    for i in range(n):
        if going[i]:
            rk4_combine_into(plants[i].kind, datas[i], dt, qk[i], vk[i], impulse[i])


@njit(nogil=True, inline="always")
def _run_batch(law, samples, period, substeps, k_begin, k_end, n_samples, count, diverged_at, F_hold, batch):
    """Samples k_begin <= k < k_end of every run of ``samples`` still going (count[i] == k_begin and
    diverged_at[i] < 0), into rows k of its series; each run's q, v, memory and impulse carry its state from
    one call to the next, as :func:`~spacectl.sim.loop._run`'s do (q and v left at the chunk's start for a run
    that ends in it). Updates count[i] (samples recorded) and diverged_at[i] (>= 0 once diverged).

    ``samples[i]``: (params, memory, nominal, nominal_data, plant, plant_data, terms, noise, reference,
    hardware, q, v, impulse, max_error, series, law_signals, qk, vk, values), :func:`~spacectl.sim.loop._run`'s
    arguments of run i with its working state qk, vk and the disturbance's scratch; F_hold (K, nv): the input
    each run holds over the period; ``batch``: :func:`plant_dynamics`'s (:func:`_batch`). Inlined into the law's
    generated module, as :func:`_run` is."""
    columns = _columns(samples)
    params, memory, nominal, nominal_data, plants, datas, terms, noise, reference, hardware = columns[:10]
    q, v, impulse, max_error, series, law_signals, qk, vk, values = columns[10:]
    n = len(samples)
    h = period / substeps
    going = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if count[i] == k_begin and diverged_at[i] < 0.0 and k_begin < k_end:
            going[i] = True
            copy_into(qk[i], q[i])
            copy_into(vk[i], v[i])
    for k in range(k_begin, k_end):
        t = k * period
        stepping = False
        for i in range(n):
            if not going[i]:
                continue
            nominal_i, q_i, v_i = nominal[i], qk[i], vk[i]
            hardware_i, series_i, law_signals_i = hardware[i], series[i], law_signals[i]
            diverged, r_d, dr_d, ddr_d, e_c, q_c, v_c, q_d, dq_d, e = sample_inputs(
                nominal_i.kind, k, period, reference[i], hardware_i, q_i, v_i, max_error[i]
            )
            if diverged:
                going[i], count[i], diverged_at[i] = False, k, t
                continue
            F = law(
                params[i], memory[i][0], nominal_i, nominal_data[i], t, period, q_c, v_c, r_d, dr_d, ddr_d, e_c,
                dr_d - v_c, law_signals_i[0],
            )  # fmt: skip
            finite, F = sample_outputs(k, t, hardware_i, F, q_i, v_i, q_d, dq_d, e, series_i, law_signals_i)
            if not finite:
                going[i], count[i], diverged_at[i] = False, k + 1, t
                continue
            if k == n_samples - 1:  # the last sample: done, as the single loop breaks here
                going[i], count[i] = False, k_end
                copy_into(q[i], q_i)
                copy_into(v[i], v_i)
                continue
            copy_into(F_hold[i], F)
            stepping = True
        if not stepping:
            continue
        for j in range(substeps):
            _rk4_step_batch(plants, datas, terms, noise, values, impulse, qk, vk, going, F_hold, t + j * h, h, batch)
            for i in range(n):
                if going[i] and failed(datas[i]):  # H had no Cholesky factor in this step
                    going[i], count[i], diverged_at[i] = False, k + 1, t + j * h
    for i in range(n):
        if going[i]:
            count[i] = k_end
            copy_into(q[i], qk[i])
            copy_into(v[i], vk[i])


_BATCH_SOURCE = '''"""spacectl's batched closed loop compiled with the law {module}.{name} (generated by
spacectl.sim.batch_loop; do not edit). The law's module and what its compiled code uses had the digest {digest}."""

from numba import njit
from numba.typed import List

from spacectl.sim.batch_loop import _run_batch
from {module} import {name} as {imported}
{adapter}


@njit(cache=True, nogil=True)
def run({params}):
    return _run_batch(law, {params})


@njit(cache=True, nogil=True)
def new_list(item):
    items = List()
    items.append(item)
    return items


@njit(cache=True, nogil=True)
def append(items, item):
    items.append(item)
'''


def batch_loop_for(law: Callable, signals: bool = False) -> Callable:
    """The batched loop bound to ``law`` (:func:`_run_batch` without its first argument), made once per law
    and process as :func:`~spacectl.sim.loop.loop_for` makes the single one."""
    return bound(_run_batch, law, signals, _BATCH_SOURCE, "batch")


@njit(nogil=True)
def _new_list(item):
    """A typed list of one item (compiled: a typed list built from Python compiles its methods anew in every
    process; cached in the law's generated module, whose cache holds that law's types alone)."""
    items = List()
    items.append(item)
    return items


@njit(nogil=True)
def _append(items, item) -> None:
    items.append(item)


def _list_makers(loop) -> tuple[Callable, Callable]:
    """(new_list, append) for the runs' entries: the cached ones of the loop's generated module, else
    compiled in this process."""
    module = sys.modules.get(getattr(getattr(loop, "py_func", None), "__module__", ""))
    if module is not None and hasattr(module, "new_list"):
        return module.new_list, module.append
    return _new_list, _append


def batchable(inputs: LoopInputs) -> bool:
    """Whether a sweep makes this run in a batch: the structure-of-arrays loop takes it
    (:func:`~spacectl.sim.planar_batch_loop.soa_inputs`). Any other run is made alone: the lockstep loop of
    runs each in its own layout, which :func:`closed_loop_batch` keeps for them, is no faster than the single
    loop (payload_mc's 144 runs: 30.8 s alone, 35.1 s in batches of 16)."""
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


def _item(run: Prepared) -> tuple:
    """Run ``run``'s entry of the batched loop's ``samples`` (see :func:`_run_batch`)."""
    head, models, rest = run.arguments()
    params, memory = head[0], head[1]
    nominal, nominal_data, plant, plant_data, terms, noise = models
    reference, hardware, q, v, impulse, max_error, *series, law_signals = rest
    values = np.empty(terms.shape[0])
    return (
        params, memory, nominal, nominal_data, plant, plant_data, terms, noise, reference, hardware, q, v, impulse,
        max_error, tuple(series), law_signals, q.copy(), v.copy(), values,
    )  # fmt: skip


def closed_loop_batch(
    runs: Sequence[LoopInputs],
    *,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> list[RunResult]:
    """Simulate the runs in lockstep, one compiled loop for all; each run's :class:`RunResult` is bit for bit
    :func:`~spacectl.sim.loop.closed_loop`'s for it. The runs must share :func:`batch_key` (ValueError
    otherwise). The loop returns to Python every :data:`~spacectl.sim.loop.STEPS_PER_CHUNK` RK4 steps of a
    run: ``progress`` is told the simulated time reached and, if ``stop()`` is true, the batch ends with
    :class:`~spacectl.sim.loop.Interrupted` (nothing of it kept). Each result's wall_time is its share of
    the batch's (the batch's over K), its compile_time the batch's."""
    if not runs:
        return []
    keys = {batch_key(x) for x in runs}
    if len(keys) > 1:
        raise ValueError("the runs of a batch must share their law, period, substeps, duration and structure")
    first = runs[0]
    controller = first.controller
    prepared = [Prepared(x, True) for x in runs]
    if soa_group(prepared):
        return _closed_loop_soa(prepared, progress, stop)
    loop = batch_loop_for(controller.law, bool(controller.signals))
    if not _is_compiled(loop):
        raise ValueError(f"the law of {controller.name!r} is not compiled: run it alone (closed_loop)")
    new_list, append = _list_makers(loop)
    samples = new_list(_item(prepared[0]))
    for run in prepared[1:]:
        append(samples, _item(run))
    K, n_samples, period = len(prepared), prepared[0].n_samples, controller.period
    nv = prepared[0].v.size
    count, diverged_at, F_hold = np.zeros(K, dtype=np.int64), np.full(K, -1.0), np.zeros((K, nv))
    substeps = int(first.substeps)

    batch = _batch(prepared)

    def call(k_begin: int, k_end: int) -> None:
        loop(samples, period, substeps, k_begin, k_end, n_samples, count, diverged_at, F_hold, batch)

    start = time.perf_counter()
    warm_up(loop, progress, lambda: call(0, 0))  # compiles, or loads; an empty range changes nothing
    compiled = time.perf_counter()
    _chunks(call, lambda k: bool(np.any((count == k) & (diverged_at < 0.0))), prepared, progress, stop)
    wall = (time.perf_counter() - compiled) / K
    return [run.result(int(count[i]), float(diverged_at[i]), wall, compiled - start) for i, run in enumerate(prepared)]


def _chunks(call, going, prepared: list[Prepared], progress: Progress | None, stop) -> None:
    """``call(k_begin, k_end)`` chunk after chunk while ``going(k)`` (a run is still going at sample k), telling
    ``progress`` and asking ``stop()`` between chunks (:class:`~spacectl.sim.loop.Interrupted`)."""
    first = prepared[0]
    n_samples, period, substeps = first.n_samples, first.inputs.controller.period, int(first.inputs.substeps)
    chunk = chunk_samples(substeps)
    k = 0
    while k < n_samples and going(k):
        k_end = min(n_samples, k + chunk)
        call(k, k_end)
        k = k_end
        if progress is not None:
            progress("running", min(k, n_samples - 1) * period)
        if stop is not None and k < n_samples and stop():
            name = first.inputs.controller.name
            raise Interrupted(f"a batch of {len(prepared)} runs of {name} stopped at t = {k * period:g} s")


def _closed_loop_soa(prepared: list[Prepared], progress: Progress | None, stop) -> list[RunResult]:
    """:func:`closed_loop_batch` by the structure-of-arrays loop (:mod:`.planar_batch_loop`)."""
    first = prepared[0]
    n_samples, period, substeps = first.n_samples, first.inputs.controller.period, int(first.inputs.substeps)
    soa = SoaBatch(prepared)

    def call(k_begin: int, k_end: int) -> None:
        soa.advance(k_begin, k_end, period, substeps, n_samples)

    start = time.perf_counter()
    warm_up(soa_loop, progress, lambda: call(0, 0))  # an empty range changes nothing
    compiled = time.perf_counter()
    _chunks(call, soa.going, prepared, progress, stop)
    soa.finish()
    wall = (time.perf_counter() - compiled) / len(prepared)
    return [
        run.result(int(soa.count[i]), float(soa.diverged_at[i]), wall, compiled - start)
        for i, run in enumerate(prepared)
    ]
