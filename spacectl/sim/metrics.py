"""Performance indicators of a run: the RMS of Eq. 43 per DOF, and peak error, final error, momentum drift;
and what a sliding-mode study is judged by (:data:`INDICATORS`): chattering, control energy, peak input,
time at saturation, the RMS error after the transient.

All are pure functions of the sampled time series (one sample per control instant, N_S samples, t_k = k
delta, T = t_{N_S-1} the simulated time), so they can be recomputed from a stored run. The input F (the
stored ``F.*``: what the plant received) is held over each period, so F[0..N_S-2] is the input over [0, T)
exactly, and the indicators of the input are of that held signal:

- ``input_tv``: TV_i = sum_{k=0}^{N_S-2} |F_i[k+1] - F_i[k]| / T, every change of the input (N/s); the
  commanded input's (``F_cmd.*``, when the run has one) as ``input_tv_cmd``;
- ``input_hf_power``: the fraction of the input's power above f_c (``indicators.chattering_hz``), from the
  periodogram |X_m|^2 of the held values F_i[0..N_S-2] (rectangular window, the mean kept: the power is
  mean(F_i^2)), bins m/T > f_c over all bins up to the Nyquist rate 1/(2 delta), the one-sided bins counted
  twice; the images of the hold above the Nyquist rate are the period's, not the law's, and not counted;
- ``input_energy``: E_i = int_0^T F_i^2 dt = delta sum_{k=0}^{N_S-2} F_i[k]^2 (N^2 s);
- ``peak_input``: max_k |F_i[k]|;
- ``saturated_time``: delta times the number of k <= N_S-2 with |F_i[k]| >= F_max,i (s): the time the
  held input spent at the actuator's bound (``actuators.f_max``; none: 0 s);
- ``rms_error_settled``: Eq. 43a over the samples with t_k >= ``indicators.settled_after`` (the final sample
  alone if none is).

A diverged run has no indicators: its numbers would mean nothing. A
run whose indicators overflow (finite samples so large that the sum of squares of Eq. 43 is not a float)
has diverged too, at the first instant where that sum overflows (:func:`overflow_time`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .result import RunResult, Status

if TYPE_CHECKING:
    from ..schema.scenario import ScenarioFile

__all__ = [
    "DEFAULT_CHATTERING_HZ",
    "INDICATORS",
    "Indicator",
    "IndicatorSettings",
    "Metrics",
    "high_frequency_fraction",
    "indicator",
    "indicator_problems",
    "indicator_settings",
    "input_energy",
    "metrics",
    "overflow_time",
    "rms",
    "saturated_time",
    "sci",
    "total_variation_rate",
    "with_overflow",
]

DEFAULT_CHATTERING_HZ = 10.0
"""f_c when a scenario sets none: a decade above the paper's sliding-surface bandwidth (Lambda = 5 rad/s,
0.8 Hz) and its fastest disturbance (7.85 rad/s, 1.25 Hz), a decade below the Nyquist rate of its slowest
controller (4 ms: 125 Hz); fixed, not a fraction of the Nyquist rate, so that runs at different periods (Case
D, a sweep of delta) are judged on the same band."""


@dataclass(frozen=True)
class Indicator:
    """One indicator of ``metrics.json``: its name, what it is, and its unit by kind (``position``: m or
    rad; ``force``: N or N m; ``force/s``, ``force^2 s``; ``s``; ``1``)."""

    name: str
    title: str
    kind: str
    optional: bool = False  # absent from runs that do not have what it needs (input_tv_cmd: F_cmd.*)

    def unit(self, linear: bool) -> str:
        """The unit on a DOF that is a length (``linear``) or a rotation."""
        force = "N" if linear else "N m"
        return {
            "position": "m" if linear else "rad",
            "force": force,
            "force/s": f"{force}/s",
            "force^2 s": f"{force}^2 s" if linear else "N^2 m^2 s",
        }.get(self.kind, self.kind)


INDICATORS: tuple[Indicator, ...] = (
    Indicator("rms_error", "RMS tracking error (Eq. 43a)", "position"),
    Indicator("rms_input", "RMS input (Eq. 43b-c)", "force"),
    Indicator("peak_error", "peak |tracking error|", "position"),
    Indicator("final_error", "final |tracking error|", "position"),
    Indicator("rms_error_settled", "RMS tracking error after the transient (Eq. 43a from settled_after)", "position"),
    Indicator("peak_input", "peak |input|", "force"),
    Indicator("input_energy", "control energy, integral of F^2 dt", "force^2 s"),
    Indicator("input_tv", "chattering: total variation of the applied input per second", "force/s"),
    Indicator("input_tv_cmd", "chattering: total variation of the commanded input per second", "force/s", True),
    Indicator("input_hf_power", "chattering: fraction of the input's power above chattering_hz", "1"),
    Indicator("saturated_time", "time at saturation, |F| >= F_max", "s"),
)
"""The per-DOF indicators of ``metrics.json``, in the order they are stored, listed and tabulated."""


def indicator(name: str) -> Indicator:
    """The indicator named ``name`` (:class:`KeyError` if there is none)."""
    for ind in INDICATORS:
        if ind.name == name:
            return ind
    raise KeyError(name)


@dataclass(frozen=True)
class IndicatorSettings:
    """What the indicators of a run are computed with (:func:`indicator_settings` reads a scenario's):
    f_c (Hz), the start of the settled window (s; None: half the run), F_max per DOF (a number for every
    DOF, a list in DOF order or a mapping by DOF name; None: no bound)."""

    chattering_hz: float = DEFAULT_CHATTERING_HZ
    settled_after: float | None = None
    saturation: float | Sequence[float] | Mapping[str, float] | None = None


def indicator_settings(document: Mapping[str, Any]) -> IndicatorSettings:
    """The settings of a resolved scenario document: its ``indicators:`` section (``chattering_hz``,
    ``settled_after``) and its actuators' bound (``actuators.f_max``, else ``actuators.saturation``).
    ``settled_after`` defaults to the end of the reference's motion t_f when it ends within the first half of
    the run (the error then is the steady state under the disturbances), else to half the run (the paper's t_f
    is its whole 10 s: the second half, past the reaching phase of its laws, which lasts about 1/Lambda =
    0.2 s)."""
    section = document.get("indicators") or {}
    settled = section.get("settled_after")
    if settled is None:
        duration = (document.get("simulation") or {}).get("duration")
        t_f = (document.get("trajectory") or {}).get("duration")
        if duration is not None:
            settled = 0.5 * float(duration) if t_f is None else min(float(t_f), 0.5 * float(duration))
    actuators = document.get("actuators") or {}
    saturation = actuators.get("f_max", actuators.get("saturation"))  # hw's name, the contract's
    hz = section.get("chattering_hz")
    return IndicatorSettings(
        chattering_hz=DEFAULT_CHATTERING_HZ if hz is None else float(hz),
        settled_after=None if settled is None else float(settled),
        saturation=saturation,
    )


def indicator_problems(spec: ScenarioFile, periods: Mapping[str, float]) -> list[tuple[tuple, str]]:
    """The ``indicators:`` section against the run it measures: ``settled_after`` before the end of the
    simulation, ``chattering_hz`` below the Nyquist rate 1/(2 delta) of every controller (``periods``: name ->
    delta), located at the field."""
    section, sim = spec.indicators, spec.simulation
    if section is None or sim is None:
        return []
    problems: list[tuple[tuple, str]] = []
    if section.settled_after is not None and section.settled_after >= sim.duration:
        message = f"{section.settled_after:g} s is not before the end of the simulation ({sim.duration:g} s)"
        problems.append((("indicators", "settled_after"), message))
    if section.chattering_hz is not None and periods:
        name, period = max(periods.items(), key=lambda item: item[1])
        if section.chattering_hz >= 0.5 / period:
            message = (
                f"{section.chattering_hz:g} Hz is not below the Nyquist rate of controller {name!r} "
                f"({0.5 / period:g} Hz at {period:g} s): its sampled input has no power above it"
            )
            problems.append((("indicators", "chattering_hz"), message))
    return problems


def total_variation_rate(F: np.ndarray, duration: float) -> np.ndarray:
    """TV_i / T: sum_k |F_i[k+1] - F_i[k]| over the samples, per second of ``duration``, per column."""
    F = np.asarray(F, dtype=float)
    if duration <= 0.0 or len(F) < 2:
        return np.zeros(F.shape[1:])
    return np.sum(np.abs(np.diff(F, axis=0)), axis=0) / duration


def input_energy(F: np.ndarray, period: float) -> np.ndarray:
    """int_0^T F_i^2 dt of the input held over each period: delta sum_{k <= N_S-2} F_i[k]^2, per column."""
    F = np.asarray(F, dtype=float)[:-1]
    return period * np.sum(F * F, axis=0)


def high_frequency_fraction(F: np.ndarray, period: float, f_c: float) -> np.ndarray:
    """The fraction of the power of the held values F_i[0..N_S-2] at frequencies above ``f_c``: their
    periodogram (rectangular window, mean kept), one-sided bins counted twice; 0 for an input that is 0."""
    F = np.asarray(F, dtype=float)[:-1]
    n = len(F)
    if n < 2:
        return np.zeros(F.shape[1:])
    scale = np.max(np.abs(F), axis=0)
    scale[scale == 0.0] = 1.0  # the fraction does not depend on the scale: |X|^2 kept from overflowing
    power = np.abs(np.fft.rfft(F / scale, axis=0)) ** 2
    weight = np.full(power.shape[0], 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0  # the Nyquist bin is its own mirror
    power *= weight[:, None]
    above = np.fft.rfftfreq(n, period) > f_c
    total = power.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = power[above].sum(axis=0) / total
    return np.where(total > 0.0, fraction, 0.0)


def saturated_time(F: np.ndarray, period: float, F_max: np.ndarray) -> np.ndarray:
    """delta times the count of held values with |F_i[k]| >= F_max,i (k <= N_S-2), per column."""
    F = np.asarray(F, dtype=float)[:-1]
    return period * np.count_nonzero(np.abs(F) >= np.asarray(F_max, dtype=float), axis=0).astype(float)


def _bounds(saturation: object, names: Sequence[str]) -> np.ndarray:
    """F_max per DOF from a number, a list in DOF order or a mapping by name; inf where none is given."""
    if saturation is None:
        return np.full(len(names), np.inf)
    if isinstance(saturation, Mapping):
        return np.array([np.inf if saturation.get(n) is None else float(saturation[n]) for n in names])
    if isinstance(saturation, int | float):
        return np.full(len(names), float(saturation))
    values = [np.inf if v is None else float(v) for v in saturation]  # type: ignore[union-attr]
    if len(values) != len(names):
        raise ValueError(f"actuators.f_max: {len(values)} values for {len(names)} DOFs")
    return np.array(values)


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
    rms_error_settled: dict[str, float] | None = None
    peak_input: dict[str, float] | None = None
    input_energy: dict[str, float] | None = None
    input_tv: dict[str, float] | None = None
    input_tv_cmd: dict[str, float] | None = None  # only for a run that records F_cmd
    input_hf_power: dict[str, float] | None = None
    saturated_time: dict[str, float] | None = None
    chattering_hz: float | None = None  # the settings the indicators were computed with
    settled_after: float | None = None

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


def metrics(run: RunResult, settings: IndicatorSettings | None = None) -> Metrics:
    """Eq. 43 and friends for a run, the indicators of :data:`INDICATORS` with ``settings`` (default:
    :class:`IndicatorSettings`'s). ``momentum_drift`` is the change of [P, L] not explained by the
    impulse of the base wrench (F_B and f_D on the base), linear (kg m/s) and angular (kg m^2/s): zero up
    to the integrator's error, since the joint torques are internal."""
    settings = IndicatorSettings() if settings is None else settings
    names = run.dof_names
    run = with_overflow(run)

    def per_dof(values: np.ndarray) -> dict[str, float]:
        return {name: float(v) for name, v in zip(names, values, strict=True)}

    if run.status != Status.OK:
        return Metrics(
            run.scenario, run.controller, run.status, run.diverged_at, None, None, None, None, None, len(run.t)
        )
    residual = run.momentum_residual
    T = float(run.t[-1] - run.t[0]) if len(run.t) else 0.0
    settled_after = 0.5 * T if settings.settled_after is None else settings.settled_after
    settled = run.t >= settled_after
    if not settled.any():
        settled[-1:] = True  # the final sample at least
    F_cmd = getattr(run, "F_cmd", None)  # what the law asked for, where actuators stand between it and F
    if F_cmd is not None and np.shape(F_cmd) != np.shape(run.F):
        F_cmd = None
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
        rms_error_settled=per_dof(rms(run.e[settled])),
        peak_input=per_dof(np.max(np.abs(run.F), axis=0)),
        input_energy=per_dof(input_energy(run.F, run.period)),
        input_tv=per_dof(total_variation_rate(run.F, T)),
        input_tv_cmd=None if F_cmd is None else per_dof(total_variation_rate(F_cmd, T)),
        input_hf_power=per_dof(high_frequency_fraction(run.F, run.period, settings.chattering_hz)),
        saturated_time=per_dof(saturated_time(run.F, run.period, _bounds(settings.saturation, names))),
        chattering_hz=float(settings.chattering_hz),
        settled_after=float(settled_after),
    )
