"""What the controllers read: the true (q, dq) measured through noise, quantisation, a velocity estimate and a
delay, at each sampling instant t_k (the scenario's ``sensors:`` section).

At sample k, per configuration coordinate: q + n_q,k (white, std per DOF, drawn ahead of the run, or
band-limited: white noise through a first-order low-pass, n_k = b n_k-1 + sqrt(1 - b^2) w_k, b = exp(-2 pi
f_n delta), the same std; on a spatial
base's attitude a rotation vector n applied in the inertial frame, quat_m = exp(n) quat, so that the error the
controller computes is e - n to first order), then quantised to the nearest multiple of its quantum (2 pi /
counts_per_rev on a rotation, ``resolution`` on a length); dq measured (+ n_dq,k), or the backward difference
(q_m,k - q_m,k-1) / delta of the measured q (the attitude's as the rotation vector of R_k R_k-1^T, as e is
taken; 0 at k = 0), then optionally low-passed, v_f,k = a v_f,k-1 + (1 - a) v_k with a = exp(-2 pi f_c delta)
(v_f,0 = v_0); then delayed by k_d whole periods (the measurement of t_0 before t = k_d delta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model.kinematics import configuration_error
from ..model.spatial import copy_into, jit
from ..model.tree import PLANAR

__all__ = ["SensorModel", "SensorState", "Sensors", "measure", "no_sensors", "noise_tables"]

SENSOR_STREAM = 0x5E45
"""The first spawn key of the sensors' noise streams (a disturbance's are (entry, DOF)): (this, 0 for q or 1
for dq, DOF)."""


class Sensors(NamedTuple):
    """The loop's sensor settings for one controller (its period): ``active`` False for none."""

    active: bool
    q_noise: np.ndarray  # (n_samples, nv), or (0, nv) for none
    dq_noise: np.ndarray
    quantum: np.ndarray  # (nq): per configuration coordinate, 0 for none
    difference: bool
    filter_a: float  # < 0: no filter
    delay: int  # whole periods


class SensorState(NamedTuple):
    """The pipeline's memory: the last k_d + 1 measurements (a ring), the previous measured q, the filter."""

    q_ring: np.ndarray
    v_ring: np.ndarray
    q_prev: np.ndarray
    v_filt: np.ndarray

    @classmethod
    def new(cls, sensors: Sensors, nq: int, nv: int) -> SensorState:
        slots = sensors.delay + 1
        return cls(np.zeros((slots, nq)), np.zeros((slots, nv)), np.zeros(nq), np.zeros(nv))


def no_sensors(nq: int, nv: int) -> Sensors:
    """The settings of a loop whose controllers read the true state (the pipeline skipped)."""
    return Sensors(False, np.zeros((0, nv)), np.zeros((0, nv)), np.zeros(nq), False, -1.0, 0)


@dataclass(frozen=True)
class SensorModel:
    """A resolved ``sensors:`` section: per DOF noise stds (nv), quanta per configuration coordinate (nq)."""

    q_std: np.ndarray
    dq_std: np.ndarray
    seed: int
    quantum: np.ndarray
    difference: bool
    filter_hz: float | None
    delay: float  # s, a whole number of every controller's periods
    bandwidth_hz: float | None = None  # band-limited noise's corner; None: white

    def settings(self, period: float, n_samples: int) -> Sensors:
        """The loop's settings at sampling period ``period``, the noise drawn for ``n_samples`` instants."""
        q_noise, dq_noise = noise_tables(self.seed, self.q_std, self.dq_std, n_samples)
        if self.bandwidth_hz is not None:
            b = math.exp(-2.0 * math.pi * self.bandwidth_hz * period)
            for table in (q_noise, dq_noise):
                _low_pass_into(table, b)
        a = -1.0 if self.filter_hz is None else math.exp(-2.0 * math.pi * self.filter_hz * period)
        delay = round(self.delay / period)
        return Sensors(True, q_noise, dq_noise, self.quantum.astype(float), self.difference, a, delay)


def noise_tables(seed: int, q_std: np.ndarray, dq_std: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """White noise on q and dq for n samples, std per DOF, each DOF its own stream ``SeedSequence(seed,
    spawn_key=(SENSOR_STREAM, 0 | 1, dof))``: the same whatever the thread, the process or the other DOFs;
    (0, nv) where every std is 0."""
    tables = []
    for channel, std in enumerate((q_std, dq_std)):
        table = np.zeros((n, std.size) if std.any() else (0, std.size))
        for i in np.flatnonzero(std):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(SENSOR_STREAM, channel, int(i))))
            table[:, i] = std[i] * rng.standard_normal(n)
        tables.append(table)
    return tables[0], tables[1]


@jit
def _low_pass_into(table: np.ndarray, b: float) -> None:
    """Each column of white noise through x_k = b x_k-1 + sqrt(1 - b^2) w_k from x_0 = w_0, in place: a
    first-order low-pass (the exact discretisation of one driven by white noise) of the same stationary std."""
    gain = math.sqrt(1.0 - b * b)
    for k in range(1, table.shape[0]):
        for i in range(table.shape[1]):
            table[k, i] = b * table[k - 1, i] + gain * table[k, i]


@jit
def _rotate_quaternion(q: np.ndarray, j: int, n0: float, n1: float, n2: float) -> None:
    """q[j:j+4] (x, y, z, w) <- exp(n) q[j:j+4]: the attitude turned by the rotation vector n (inertial)."""
    angle = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    if angle == 0.0:
        return
    s = math.sin(0.5 * angle) / angle
    px, py, pz, pw = s * n0, s * n1, s * n2, math.cos(0.5 * angle)
    x, y, z, w = q[j], q[j + 1], q[j + 2], q[j + 3]
    q[j] = pw * x + w * px + (py * z - pz * y)
    q[j + 1] = pw * y + w * py + (pz * x - px * z)
    q[j + 2] = pw * z + w * pz + (px * y - py * x)
    q[j + 3] = pw * w - (px * x + py * y + pz * z)


@jit
def measure(s: Sensors, m: SensorState, kind: int, k: int, period: float, q: np.ndarray, v: np.ndarray):
    """The measurement (q_m, dq_m) the controller reads at sample k (views into the ring of ``m``, which
    this updates), from the true q, v."""
    slots = s.delay + 1
    qm, vm = m.q_ring[k % slots], m.v_ring[k % slots]
    copy_into(qm, q)
    copy_into(vm, v)
    if s.q_noise.shape[0] > 0:
        noise = s.q_noise[k]
        if kind == PLANAR:
            for i in range(v.shape[0]):
                qm[i] += noise[i]
        else:
            for i in range(v.shape[0]):
                if not 3 <= i < 6:
                    qm[i if i < 3 else i + 1] += noise[i]
            _rotate_quaternion(qm, 3, noise[3], noise[4], noise[5])
    if s.dq_noise.shape[0] > 0:
        for i in range(v.shape[0]):
            vm[i] += s.dq_noise[k, i]
    for i in range(q.shape[0]):
        if s.quantum[i] > 0.0:
            qm[i] = math.floor(qm[i] / s.quantum[i] + 0.5) * s.quantum[i]
    if s.difference:
        if k == 0:
            vm[:] = 0.0
        else:
            d = configuration_error(kind, qm, m.q_prev)
            for i in range(v.shape[0]):
                vm[i] = d[i] / period
        copy_into(m.q_prev, qm)
    if s.filter_a >= 0.0:
        if k > 0:
            for i in range(v.shape[0]):
                m.v_filt[i] = s.filter_a * m.v_filt[i] + (1.0 - s.filter_a) * vm[i]
        else:
            copy_into(m.v_filt, vm)
        copy_into(vm, m.v_filt)
    j = max(k - s.delay, 0) % slots
    return m.q_ring[j], m.v_ring[j]
