"""The sampled-data closed loop: a controller sampling at its period delta, a zero-order hold, an RK4 plant.

At each sampling instant t_k = k delta the controller reads the measured (q, dq), the reference and its
memory and returns F_k; the plant (the true model, not the controllers' nominal one) is integrated over
[t_k, t_k + delta] by ``substeps`` RK4 steps with F_k held and the disturbance f_D(t, q) evaluated at every
stage. The run stops, with status ``diverged`` and the time, as soon as the state is not finite or the
tracking error leaves the scenario's bound, or at the RK4 step in which the plant's mass matrix had no
Cholesky factor (the result's ``reason`` says so). The loop is one compiled function per control law, built-in or
third-party (:func:`loop_for`: once per process, then from numba's cache); a plain-Python law runs the same
loop source uncompiled.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from numba import njit
from numba.extending import is_jitted

from ..control.base import Controller
from ..control.signals import record_into
from ..model.kinematics import configuration_error
from ..model.robot import Robot
from ..model.spatial import copy_into, jit
from ..model.tree import NOT_POSITIVE_DEFINITE, failed, make_data, make_workspace
from .actuators import ActuatorModel, ActuatorState, actuate, no_actuators
from .integrators import rk4_step_into
from .lawbind import bound
from .result import RunResult, SignalSeries, Status
from .sensors import SensorModel, SensorState, measure, no_sensors
from .trajectory import QuinticReference, quintic_sample

__all__ = [
    "Interrupted",
    "LoopInputs",
    "Prepared",
    "Progress",
    "RunResult",
    "Status",
    "closed_loop",
    "loop_for",
    "sample_count",
]


@jit
def _all_finite(x: np.ndarray) -> bool:
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(nogil=True, inline="always")
def _run(
    law, params, memory, period, substeps, k_begin, k_end, n_samples, nominal, nominal_data, plant, plant_data, terms,
    noise, reference, hardware, q, v, impulse, max_error, T, Q, V, QD, DQD, FF, E, law_signals,
):  # fmt: skip
    """Samples k_begin <= k < k_end of the loop, into rows k of the series T..E; q, v, memory and the base
    impulse carry the state from one call to the next (updated in place). Returns (samples recorded so
    far, diverged_at or -1). Compiled once per law, inlined into the law's own generated module
    (:func:`loop_for`), which numba caches: inlined, the law argument folds away, where a call would pass
    the law's dispatcher by value, a pointer numba does not cache. ``_run.py_func`` runs a plain-Python law.

    The controller receives the reference ``latency`` seconds late, q_d(t - latency) (the reference at 0
    before t = latency), and its e, de against it; the recorded e and q_d, dq_d stay against q_d(t) (Eq. 43).
    With ``sensors.active`` it reads the measurements (:func:`~spacectl.sim.sensors.measure`, recorded in
    QM, VM) instead of the true state; with ``actuators.active`` the plant receives, and FF records,
    :func:`~spacectl.sim.actuators.actuate` of the law's F (recorded in FC). ``reference`` is (q_start,
    q_goal, duration, latency), ``hardware`` (sensors, sensor_state, actuators, actuator_state, QM, VM, FC):
    ``law_signals`` (signals, SIG): the law writes its signals into ``signals`` (rows of n values, none for a
    law that declares none), recorded into ``SIG[k]``; every law is called with them (:func:`loop_for` adapts
    one that takes none). Tuples, as a Python call of more than 30 arguments (the generated ``run``'s call of
    this function) is compiled as ``f(*args)``, which numba cannot inline.
    """
    kind = nominal.kind
    h = period / substeps
    qk, vk = q.copy(), v.copy()
    values = np.empty(terms.shape[0])  # the disturbance's signals at a stage's time
    series, signals = (T, Q, V, QD, DQD, FF, E), law_signals[0]
    for k in range(k_begin, k_end):
        t = k * period
        diverged, r_d, dr_d, ddr_d, e_c, q_c, v_c, q_d, dq_d, e = sample_inputs(
            kind, k, period, reference, hardware, qk, vk, max_error
        )
        if diverged:
            return k, t
        F = law(params, memory, nominal, nominal_data, t, period, q_c, v_c, r_d, dr_d, ddr_d, e_c, dr_d - v_c, signals)
        finite, F = sample_outputs(k, t, hardware, F, qk, vk, q_d, dq_d, e, series, law_signals)
        if not finite:
            return k + 1, t
        if k == n_samples - 1:
            break
        for j in range(substeps):
            rk4_step_into(plant, plant_data, terms, noise, values, t + j * h, h, qk, vk, F, impulse)
            if failed(plant_data):  # H had no Cholesky factor in this step (NOT_POSITIVE_DEFINITE)
                return k + 1, t + j * h
    copy_into(q, qk)
    copy_into(v, vk)
    return k_end, -1.0


@njit(cache=True, nogil=True, inline="always")
def sample_inputs(kind, k, period, reference, hardware, qk, vk, max_error):
    """What the law of sample k receives: (diverged, r_d, dr_d, ddr_d, e_c, q_c, v_c) and the recorded q_d, dq_d,
    e against q_d(t); diverged (and nothing else meaningful) when the state is not finite or |e| > max_error."""
    q_start, q_goal, duration, latency = reference
    sensors, sensor_state, _actuators, _actuator_state, QM, VM, _FC = hardware
    t = k * period
    q_d, dq_d, ddq_d = quintic_sample(kind, q_start, q_goal, duration, t)
    e = configuration_error(kind, q_d, qk)
    if not (_all_finite(qk) and _all_finite(vk)) or np.max(np.abs(e)) > max_error:
        return True, q_d, dq_d, ddq_d, e, qk, vk, q_d, dq_d, e
    r_d, dr_d, ddr_d, e_c = q_d, dq_d, ddq_d, e  # what the controller receives
    if latency > 0.0:
        r_d, dr_d, ddr_d = quintic_sample(kind, q_start, q_goal, duration, t - latency)
        e_c = configuration_error(kind, r_d, qk)
    # sensors (sim/sensors.py): what the law reads, q_m and dq_m
    q_c, v_c = qk, vk
    if sensors.active:
        q_c, v_c = measure(sensors, sensor_state, kind, k, period, qk, vk)
        e_c = configuration_error(kind, r_d, q_c)
        copy_into(QM[k], q_c)
        copy_into(VM[k], v_c)
    return False, r_d, dr_d, ddr_d, e_c, q_c, v_c, q_d, dq_d, e


@njit(cache=True, nogil=True, inline="always")
def sample_outputs(k, t, hardware, F, qk, vk, q_d, dq_d, e, series, law_signals):
    """After the law of sample k: the actuators (the F the plant receives; F_cmd recorded), the record into row k
    of ``series`` (T, Q, V, QD, DQD, FF, E) and of the signals; (whether F is finite, the F the plant receives)."""
    _sensors, _sensor_state, actuators, actuator_state, _QM, _VM, FC = hardware
    signals, SIG = law_signals
    T, Q, V, QD, DQD, FF, E = series
    # actuators (sim/actuators.py): what the plant receives, F_applied (F_cmd recorded)
    F_cmd = F
    if actuators.active:
        copy_into(FC[k], F_cmd)
        if _all_finite(F_cmd):
            F = actuate(actuators, actuator_state, k, F_cmd)
    T[k] = t
    for dst, src in ((Q, qk), (QD, q_d), (V, vk), (DQD, dq_d), (FF, F), (E, e)):
        copy_into(dst[k], src)
    record_into(SIG, k, signals)  # the law's signals (control/signals.py)
    return _all_finite(F), F


def sample_count(duration: float, period: float) -> int:
    """Sampling instants t_k = k delta <= duration, k = 0, 1, ..."""
    return math.floor(duration / period + 1e-9) + 1


_LOOP_SOURCE = '''"""spacectl's closed loop compiled with the law {module}.{name} (generated by spacectl.sim.loop;
do not edit). The law's module and what its compiled code uses had the digest {digest}."""

from numba import njit

from spacectl.sim.loop import _run
from {module} import {name} as {imported}
{adapter}


@njit(cache=True, nogil=True)
def run({params}):
    return _run(law, {params})
'''


def loop_for(law: Callable, signals: bool = False) -> Callable:
    """The loop bound to ``law`` (``loop(params, memory, ...)``, :func:`_run` without its first argument),
    made once per law and process (:func:`~spacectl.sim.lawbind.bound`: a generated module that numba caches
    on disk for a compiled law importable by its name); ``signals``: whether the law takes the ``signals``
    argument (its type declares signals), else it is called through an adapter that drops it."""
    return bound(_run, law, signals, _LOOP_SOURCE, "loop")


class Interrupted(Exception):  # noqa: N818  (what happened, not an error of the run)
    """The run was stopped between two chunks of samples, at the caller's request; nothing of it is kept."""


Progress = Callable[[str, float], None]
"""``progress(phase, t)``: phase ``"compiling"`` or ``"loading"`` (t = 0) before the process's first run
compiles the loop or loads it from numba's cache, then ``"running"`` with the simulated time reached,
after every chunk of samples."""

STEPS_PER_CHUNK = 2000
"""RK4 steps between two returns of the compiled loop to Python (progress, stop requests): tens of ms."""

_log = logging.getLogger("spacectl")


def _dispatcher(loop) -> Callable:
    """The function a loop of :func:`loop_for` calls: the generated one, or :func:`_run` (compiled or not)."""
    return loop.func if isinstance(loop, functools.partial) else loop


def _is_compiled(loop) -> bool:
    """Whether a loop of :func:`loop_for` runs compiled (and takes the models as ModelRefs)."""
    return is_jitted(_dispatcher(loop))


def _compiled_marker(loop) -> Path | None:
    """The file that says a cached loop's machine code is on disk (beside its generated module), None for a
    loop that numba does not cache."""
    if isinstance(loop, functools.partial):
        return None
    module = loop.py_func.__module__
    path = getattr(sys.modules.get(module), "__file__", None)
    if path is None:
        return None
    if module.startswith("spacectl."):  # a kernel of the package: in the cache folder, which its sources name
        return Path(numba.config.CACHE_DIR) / f"{module}.{loop.py_func.__qualname__}.compiled"
    return Path(path).with_suffix(".compiled")


def _announce_compile(loop) -> str | None:
    """Before the first call of ``loop`` in this process: log, and return, whether it is about to be compiled
    (``"compiling"``: not compiled on disk yet) or loaded from numba's cache (``"loading"``); None after."""
    if not _is_compiled(loop) or _dispatcher(loop).signatures:
        return None
    marker = _compiled_marker(loop)
    if marker is None or not marker.exists():
        _log.warning(
            "compiling spacectl's simulation kernels for this environment (once per control law; later "
            "processes load them from %s)",
            numba.config.CACHE_DIR,
        )
        return "compiling"
    _log.info("loading spacectl's compiled kernels from %s", numba.config.CACHE_DIR)
    return "loading"


def _mark_compiled(loop) -> None:
    """After the first call of a cached loop: numba has written its machine code, say so for the next process."""
    marker = _compiled_marker(loop)
    if marker is not None and not marker.exists():
        with contextlib.suppress(OSError):
            marker.touch()


@dataclass(frozen=True)
class LoopInputs:
    """What one run of the closed loop is made of (:func:`closed_loop`'s arguments, which see)."""

    scenario: str
    controller: Controller
    nominal: Robot
    plant: Robot
    reference: QuinticReference
    disturbance: tuple[np.ndarray, np.ndarray]
    q0: np.ndarray
    dq0: np.ndarray
    duration: float
    substeps: int
    max_error: float
    reference_latency: float = 0.0
    sensors: SensorModel | None = None
    actuators: ActuatorModel | None = None


class Prepared:
    """One run's arrays, made ready for the compiled loop: its state, memory, workspaces, hardware pipelines and
    series (allocated for every sample); :meth:`arguments` the loop's arguments after ``k_begin, k_end``,
    :meth:`result` the :class:`RunResult` of the samples recorded."""

    def __init__(self, inputs: LoopInputs, compiled: bool) -> None:
        x = inputs
        nominal, plant, controller = x.nominal, x.plant, x.controller
        if nominal.model.kind != plant.model.kind or nominal.nv != plant.nv:
            raise ValueError("the plant and the nominal model must have the same structure")
        self.inputs = x
        self.n_samples = n_samples = sample_count(x.duration, controller.period)
        self.q, self.v = np.array(x.q0, dtype=float), np.array(x.dq0, dtype=float)
        q, v = self.q, self.v
        self.memory, self.impulse = controller.new_memory(), np.zeros(6)
        self.nominal_data = make_data(nominal.model, nominal.kernel_model)
        self.plant_data, self.plant_arrays = make_workspace(plant.model, plant.kernel_model)
        # the compiled loop takes the models as the kernels do; a plain-Python law gets the named tuples it can read
        self.models = (nominal.kernel_model, plant.kernel_model) if compiled else (nominal.model, plant.model)
        series = [np.empty(n_samples), *(np.empty((n_samples, n)) for n in (q.size, v.size, q.size, v.size, v.size))]
        series.append(np.empty((n_samples, v.size)))
        self.series = series
        self.sensing = (
            no_sensors(q.size, v.size) if x.sensors is None else x.sensors.settings(controller.period, n_samples)
        )
        self.acting = no_actuators(v.size) if x.actuators is None else x.actuators.settings(controller.period)
        rows = (n_samples if self.sensing.active else 0, n_samples if self.acting.active else 0)
        self.measured = [np.empty((rows[0], q.size)), np.empty((rows[0], v.size)), np.empty((rows[1], v.size))]
        n_signals = len(controller.signals)
        self.signals = (np.zeros((n_signals, v.size)), np.zeros((n_samples, n_signals, v.size)))
        self.pipelines = (SensorState.new(self.sensing, q.size, v.size), ActuatorState.new(self.acting, v.size))
        self.M0 = plant.momentum(q, v)

    def reference(self) -> tuple:
        """(q_start, q_goal, duration, latency), as the loop takes the reference."""
        r = self.inputs.reference
        return (r.q_start, r.q_goal, r.duration, float(self.inputs.reference_latency))

    def arguments(self, state: tuple | None = None) -> tuple:
        """The loop's arguments of this run after k_begin and k_end; ``state`` (memory, q, v, impulse,
        pipelines) instead of the run's own: copies, for a call that must change nothing of the run."""
        memory, q, v, impulse, pipelines = state or (self.memory, self.q, self.v, self.impulse, self.pipelines)
        x = self.inputs
        terms, noise = x.disturbance
        hardware = (self.sensing, pipelines[0], self.acting, pipelines[1], *self.measured)
        head = (x.controller.params, memory, x.controller.period, int(x.substeps))
        models = (self.models[0], self.nominal_data, self.models[1], self.plant_data, terms, noise)
        return head, models, (self.reference(), hardware, q, v, impulse, float(x.max_error), *self.series, self.signals)

    def copies(self) -> tuple:
        """A fresh state (memory, q, v, impulse, pipelines) for a call that must change nothing of the run."""
        q, v = self.q.copy(), self.v.copy()
        pipelines = (SensorState.new(self.sensing, q.size, v.size), ActuatorState.new(self.acting, v.size))
        return (self.inputs.controller.new_memory(), q, v, self.impulse.copy(), pipelines)

    def result(self, count: int, diverged_at: float, wall: float, compile_time: float) -> RunResult:
        """The run's result once the loop has recorded ``count`` samples (diverged at ``diverged_at`` >= 0)."""
        x = self.inputs
        controller, nominal, series, signals = x.controller, x.nominal, self.series, self.signals
        residual = x.plant.momentum(self.q, self.v) - self.M0 - self.impulse
        t, q_, dq, q_d, dq_d, F, e = (np.ascontiguousarray(a[:count]) for a in series[:7])
        q_m, dq_m, F_cmd = (np.ascontiguousarray(a[:count]) if a.shape[0] else None for a in self.measured)
        recorded = tuple(
            SignalSeries(
                s.name,
                np.ascontiguousarray(signals[1][:count, i, :] if s.per_dof else signals[1][:count, i, 0]),
                s.units,
            )
            for i, s in enumerate(controller.signals)
        )
        diverged = diverged_at >= 0.0
        reason = None
        if diverged and self.plant_arrays["status"][0] == NOT_POSITIVE_DEFINITE:
            reason = f"mass matrix not positive definite at t={diverged_at:g} s"
        return RunResult(
            scenario=x.scenario,
            controller=controller.name,
            dof_names=nominal.dof_names,
            prismatic=nominal.prismatic_dofs,
            period=controller.period,
            substeps=int(x.substeps),
            status=Status.DIVERGED if diverged else Status.OK,
            diverged_at=float(diverged_at) if diverged else None,
            reason=reason,
            t=t,
            q=q_,
            dq=dq,
            q_d=q_d,
            dq_d=dq_d,
            F=F,
            e=e,
            q_m=q_m,
            dq_m=dq_m,
            F_cmd=F_cmd,
            signals=recorded,
            momentum_residual=residual,
            wall_time=wall,
            compile_time=compile_time,
        )


def chunk_samples(substeps: int) -> int:
    """Samples per call of the compiled loop: :data:`STEPS_PER_CHUNK` RK4 steps (chunks start at multiples)."""
    return max(1, STEPS_PER_CHUNK // max(1, int(substeps)))


def warm_up(loop, progress: Progress | None, call: Callable[[], object]) -> None:
    """Before a loop's first call in this process: say whether it compiles or loads (``progress``), make
    ``call()`` (one that changes nothing of the run), and mark it compiled on disk."""
    if _is_compiled(loop):
        phase = _announce_compile(loop)
        if progress is not None and phase is not None:
            progress(phase, 0.0)
        call()
        _mark_compiled(loop)


def closed_loop(
    *,
    scenario: str,
    controller: Controller,
    nominal: Robot,
    plant: Robot,
    reference: QuinticReference,
    disturbance: tuple[np.ndarray, np.ndarray],
    q0: np.ndarray,
    dq0: np.ndarray,
    duration: float,
    substeps: int,
    max_error: float,
    reference_latency: float = 0.0,
    sensors: SensorModel | None = None,
    actuators: ActuatorModel | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> RunResult:
    """Simulate ``controller`` on ``plant`` for ``duration`` seconds (samples at 0, delta, ..., duration).

    ``reference_latency`` (s) delays the reference the controller receives, not the one e is measured
    against. ``sensors`` (:mod:`~spacectl.sim.sensors`): what the law reads instead of the true state, recorded
    as ``q_m``, ``dq_m``; ``actuators`` (:mod:`~spacectl.sim.actuators`): what the plant receives of the law's
    F, recorded as ``F`` with the law's as ``F_cmd``; None: neither. The compiled loop returns every
    :data:`STEPS_PER_CHUNK` RK4 steps: then ``progress`` is told the simulated time and, if ``stop()`` is
    true, the run ends with :class:`Interrupted`.
    """
    inputs = LoopInputs(
        scenario, controller, nominal, plant, reference, disturbance, q0, dq0, duration, substeps, max_error,
        reference_latency, sensors, actuators,
    )  # fmt: skip
    loop = loop_for(controller.law, bool(controller.signals))
    run = Prepared(inputs, _is_compiled(loop))
    n_samples = run.n_samples

    def call(k_begin: int, k_end: int, state: tuple | None = None):
        head, models, rest = run.arguments(state)
        return loop(*head, k_begin, k_end, n_samples, *models, *rest)

    start = time.perf_counter()
    warm_up(loop, progress, lambda: call(0, 1, run.copies()))  # compiles, or loads
    compiled = time.perf_counter()
    chunk = chunk_samples(substeps)
    count, diverged_at = 0, -1.0
    while count < n_samples and diverged_at < 0.0:
        count, diverged_at = call(count, min(n_samples, count + chunk))
        if progress is not None:
            progress("running", min(count, n_samples - 1) * controller.period)
        if stop is not None and count < n_samples and stop():
            raise Interrupted(f"{scenario}/{controller.name} stopped at t = {count * controller.period:g} s")
    return run.result(count, diverged_at, time.perf_counter() - compiled, compiled - start)
