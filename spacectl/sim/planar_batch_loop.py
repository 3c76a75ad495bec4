"""The closed loop of K runs of a planar robot in structure-of-arrays layout: every state, gain, memory and
workspace array has the run index innermost, and one compiled function steps the K runs in lockstep, each
statement a loop over the runs that LLVM vectorises (AVX2: four runs per instruction).

It is :func:`~spacectl.sim.loop._run` for the runs it takes (:func:`soa_inputs`): a plant and a nominal
model whose frames keep the plane (``plane_aligned``: their H and C by
:func:`~spacectl.model.planar_batch.planar_terms_batch`), one of the three built-in laws with per-DOF gains
(CTC, Eq. 25; CTC-SMC, Eqs. 29-35; TDE-SMC, Eqs. 36-40, 44), the quintic reference (delayed or not), Eq. 42's
disturbance (every run's table of one structure: the same DOFs, frames and shared signals) and neither
sensors nor actuators. Each statement is the single loop's, the same floating-point expression in the same
order per run, so every run's series, status, diverged_at, reason, signals and momentum residual are those of
:func:`~spacectl.sim.loop.closed_loop` bit for bit (``tests/test_planar_batch_loop.py``). The cost per run of
a call's arrays and of the Cholesky solves' latency chains is shared by the K runs. Each run is masked out
when it diverges or ends: its state is copied out then, and its lane goes on computing what nobody reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..control import ctc, ctc_smc, tde_smc
from ..control.switching import SAT
from ..model.batch_dynamics import cholesky_solve_batch, jit, stack
from ..model.planar_batch import planar_batch_work, planar_terms_batch
from ..model.tree import NOT_POSITIVE_DEFINITE, PLANAR
from . import disturbances as dist
from .disturbances import signals_into
from .loop import LoopInputs, Prepared
from .trajectory import quintic

__all__ = ["CTC", "CTC_SMC", "TDE_SMC", "SoaBatch", "disturbance_structure", "soa_group", "soa_inputs", "soa_loop"]

CTC, CTC_SMC, TDE_SMC = 0, 1, 2
_LAWS = {ctc.ctc_law: CTC, ctc_smc.ctc_smc_law: CTC_SMC, tde_smc.tde_smc_law: TDE_SMC}
_SIGNALS = {CTC: 1, CTC_SMC: 2, TDE_SMC: 3}
"""The rows of signals each law writes: ddq_cmd; s, in_layer; s, in_layer, N_hat."""
_GAINS = ("kp", "kd", "lambda_", "gain", "boundary_layer", "h_bar")
"""The laws' per-DOF gains, stacked (nv, K) in this order (a law's unused ones zero)."""


def soa_inputs(x: LoopInputs) -> bool:
    """Whether the structure-of-arrays loop takes a run of these inputs: planar models that keep the plane, a
    built-in law of per-DOF gains, neither sensors nor actuators."""
    params = x.controller.params
    return (
        x.plant.model.kind == PLANAR
        and bool(x.plant.model.plane_aligned)
        and bool(x.nominal.model.plane_aligned)
        and _LAWS.get(x.controller.law) is not None
        and len(x.controller.signals) == _SIGNALS[_LAWS[x.controller.law]]
        and all(np.ndim(getattr(params, g, np.zeros(1))) == 1 for g in _GAINS)
        and x.sensors is None
        and x.actuators is None
    )


def disturbance_structure(terms: np.ndarray) -> bytes:
    """What the runs' disturbance tables must share: each row's DOF, frame and shared signal."""
    return np.ascontiguousarray(terms[:, [dist.DOF, dist.FRAME, dist.SAME_AS]]).tobytes()


def soa_group(runs: Sequence[Prepared]) -> bool:
    """Whether the runs (of one :func:`~spacectl.sim.batch_loop.batch_key`) can be made together here."""
    if not all(soa_inputs(r.inputs) for r in runs):
        return False
    return len({disturbance_structure(r.inputs.disturbance[0]) for r in runs}) == 1


def _column(values: Sequence[np.ndarray], dtype=np.float64) -> np.ndarray:
    """The runs' arrays stacked with the run index last, C-contiguous."""
    return np.ascontiguousarray(np.stack([np.asarray(v, dtype=dtype) for v in values], axis=-1))


class SoaBatch:
    """K prepared runs laid out for :func:`_run_soa`: built once, stepped chunk by chunk (:meth:`advance`), then
    each run's own arrays (final state, impulse, status) given back (:meth:`finish`), its series written in
    place all along (views of one stacked array per series)."""

    def __init__(self, runs: Sequence[Prepared], states: bool = True) -> None:
        self.runs = runs = list(runs)
        K, first = len(runs), runs[0]
        x0 = first.inputs
        nv, n = first.v.size, first.n_samples
        self.law = _LAWS[x0.controller.law]
        params = [r.inputs.controller.params for r in runs]
        self.gains = tuple(_column([getattr(p, g, np.zeros(nv)) for p in params]) for g in _GAINS)
        self.mode = np.array([int(getattr(p, "switching", SAT)) for p in params], dtype=np.int64)
        self.memory = (np.zeros((nv, K)), np.zeros((nv, K)), np.zeros(K, dtype=np.bool_))
        nominal = stack([r.inputs.nominal.model for r in runs])
        plant = stack([r.inputs.plant.model for r in runs])
        nb = x0.plant.model.parent.shape[0]
        self.models = (nominal, planar_batch_work(nb, K), plant, planar_batch_work(nb, K))
        self.solve = (np.zeros((nv, nv, K)), np.zeros(K), np.zeros(K, dtype=np.int64), np.zeros((nv, K)))
        self.status = np.zeros(K, dtype=np.int64)
        self.disturbance = self._disturbance(runs, K)
        refs = [r.reference() for r in runs]
        self.reference = (
            _column([r[0] for r in refs]), _column([r[1] for r in refs]),
            np.array([r[2] for r in refs]), np.array([r[3] for r in refs]),
        )  # fmt: skip
        q, v = _column([r.q for r in runs]), _column([r.v for r in runs])
        self.state = (q, v, np.zeros((6, K)), q.copy(), v.copy(), np.zeros((6, K)))
        self.max_error = np.array([float(r.inputs.max_error) for r in runs])
        n_signals = first.signals[1].shape[1]
        self.states = bool(states)
        m = n if states else 0  # t, F and e always; q, dq, q_d, dq_d and the signals when asked
        Q, V, QD, DQD = (np.empty((K, m, nv)) for _ in range(4))
        self.series = (np.empty((K, n)), Q, V, QD, DQD, np.empty((K, n, nv)), np.empty((K, n, nv)))
        self.series = (*self.series, np.zeros((K, m, n_signals, nv)))
        for i, run in enumerate(runs):  # each run's series are its rows of the stacked ones
            run.series = [s[i] for s in self.series[:7]]
            run.signals = (run.signals[0], self.series[7][i])
        self.count = np.zeros(K, dtype=np.int64)
        self.diverged_at = np.full(K, -1.0)

    @staticmethod
    def _disturbance(runs: Sequence[Prepared], K: int) -> tuple:
        """(shared, dof, base-frame flags, any base-frame term, the runs' tables (K, n, 11) and noise (K, m)):
        shared when every run has the same table and noise, whose signals are then evaluated once."""
        tables = [r.inputs.disturbance[0] for r in runs]
        noises = [r.inputs.disturbance[1] for r in runs]
        t0 = tables[0]
        shared = all(np.array_equal(t, t0) for t in tables) and all(np.array_equal(z, noises[0]) for z in noises)
        dof = t0[:, dist.DOF].astype(np.int64)
        base = (t0[:, dist.FRAME].astype(np.int64) == dist.BASE) & (dof < 3)
        width = max(1, max(z.size for z in noises))
        noise = np.zeros((K, width))
        for i, z in enumerate(noises):
            noise[i, : z.size] = z
        terms = np.ascontiguousarray(np.stack(tables)) if t0.shape[0] else np.zeros((K, 0, dist.TERM_COLS))
        return (bool(shared), dof, base, bool(base.any()), terms, noise, np.zeros((t0.shape[0], K)))

    def advance(self, k_begin: int, k_end: int, period: float, substeps: int, n_samples: int) -> None:
        """Samples k_begin <= k < k_end of every run still going."""
        _run_soa(
            self.law, self.gains, self.mode, self.memory, period, substeps, k_begin, k_end, n_samples, self.models,
            self.solve, self.status, self.disturbance, self.reference, self.state, self.max_error, self.series,
            self.states, self.count, self.diverged_at,
        )  # fmt: skip

    def going(self, k: int) -> bool:
        """Whether a run is still going at sample k."""
        return bool(np.any((self.count == k) & (self.diverged_at < 0.0)))

    def finish(self) -> None:
        """Each run's final state, impulse and plant status written back into its Prepared arrays."""
        q_out, v_out, impulse_out = self.state[3], self.state[4], self.state[5]
        for i, run in enumerate(self.runs):
            run.q[:] = q_out[:, i]
            run.v[:] = v_out[:, i]
            run.impulse[:] = impulse_out[:, i]
            run.plant_arrays["status"][0] = self.status[i]


@jit
def _signals(disturbance, t: float) -> None:
    """Each run's Eq. 42 signals at time t into values (n_terms, K): once for all when the runs share them."""
    shared, _dof, _base, _any_base, terms, noise, values = disturbance
    n, K = values.shape[0], values.shape[1]
    if n == 0:
        return
    column = np.empty(n)
    for k in range(1 if shared else K):
        signals_into(terms[k], noise[k], t, column)
        for i in range(n):
            values[i, k] = column[i]
    if shared:
        for i in range(n):
            for k in range(1, K):
                values[i, k] = values[i, 0]


@jit
def _net_input(disturbance, q, F, F_net, wb) -> None:
    """F_net = F - f_D(t, q) for every run (disturbances.apply_into's statements, planar; wb (6, K) scratch)."""
    _shared, dof, base, any_base, _terms, _noise, values = disturbance
    nv, K = F.shape[0], F.shape[1]
    for i in range(nv):
        for k in range(K):
            F_net[i, k] = 0.0
    if values.shape[0] > 0:
        for i in range(6):
            for k in range(K):
                wb[i, k] = 0.0
        for i in range(values.shape[0]):
            d = dof[i]
            if base[i]:
                row = d if d < 2 else 5
                for k in range(K):
                    wb[row, k] += values[i, k]
            else:
                for k in range(K):
                    F_net[d, k] += values[i, k]
        if any_base:
            for k in range(K):  # R_0 of kinematics.base_pose, rows [c, -s, 0], [s, c, 0], [0, 0, 1]
                c, s = math.cos(q[2, k]), math.sin(q[2, k])
                ms = -s
                F_net[0, k] += c * wb[0, k] + ms * wb[1, k] + 0.0 * wb[2, k]
                F_net[1, k] += s * wb[0, k] + c * wb[1, k] + 0.0 * wb[2, k]
                F_net[2, k] += 0.0 * wb[3, k] + 0.0 * wb[4, k] + 1.0 * wb[5, k]
    for i in range(nv):
        for k in range(K):
            F_net[i, k] = F[i, k] - F_net[i, k]


@jit
def _rk4_step(plant, work, solve, status, going, disturbance, t, dt, q, v, F, impulse, rk) -> None:
    """integrators.rk4_step_into for every run (planar): (q, v) advanced by dt from t with F held, the base
    wrench's impulse added; status[k] = NOT_POSITIVE_DEFINITE for a going run whose H had no Cholesky factor."""
    kq, kv, kp, qs, vs, F_net, wb = rk
    L, inv, ok, ddq = solve
    H, C = work.H, work.C
    nv, K = q.shape[0], q.shape[1]
    _signals(disturbance, t)
    for s in range(4):  # stages 2 and 3 at t + dt/2 from k1 and k2, stage 4 at t + dt from k3
        qx, vx = q, v
        if s > 0:
            c = 0.5 * dt if s < 3 else dt
            for i in range(nv):
                for k in range(K):
                    qs[i, k] = q[i, k] + c * kq[s - 1, i, k]
                    vs[i, k] = v[i, k] + c * kv[s - 1, i, k]
            qx, vx = qs, vs
            if s != 2:
                _signals(disturbance, t + c)
        _net_input(disturbance, qx, F, F_net, wb)
        for i in range(nv):
            for k in range(K):
                kq[s, i, k] = vx[i, k]
        planar_terms_batch(plant, work, qx, vx, True)
        for i in range(nv):
            for k in range(K):
                C[i, k] = F_net[i, k] - C[i, k]
        cholesky_solve_batch(H, C, L, inv, ok, ddq)
        for k in range(K):
            if going[k] and ok[k] == 0:
                status[k] = NOT_POSITIVE_DEFINITE
        for i in range(nv):
            for k in range(K):
                kv[s, i, k] = ddq[i, k]
        for k in range(K):  # dynamics.base_wrench_into: [f, r_0 x f + n], f = (F_0, F_1, 0), n = (0, 0, F_2)
            f0, f1, x, y = F_net[0, k], F_net[1, k], qx[0, k], qx[1, k]
            kp[s, 0, k], kp[s, 1, k], kp[s, 2, k] = f0, f1, 0.0
            kp[s, 3, k] = (y * 0.0 - 0.0 * f1) + 0.0
            kp[s, 4, k] = (0.0 * f0 - x * 0.0) + 0.0
            kp[s, 5, k] = (x * f1 - y * f0) + F_net[2, k]
    w = dt / 6.0
    for i in range(nv):
        for k in range(K):
            q[i, k] = q[i, k] + w * (kq[0, i, k] + 2.0 * kq[1, i, k] + 2.0 * kq[2, i, k] + kq[3, i, k])
            v[i, k] = v[i, k] + w * (kv[0, i, k] + 2.0 * kv[1, i, k] + 2.0 * kv[2, i, k] + kv[3, i, k])
    for i in range(6):
        for k in range(K):
            impulse[i, k] += w * (kp[0, i, k] + 2.0 * kp[1, i, k] + 2.0 * kp[2, i, k] + kp[3, i, k])


@jit
def _reference(reference, t: float, q_d, dq_d, ddq_d, r_d, dr_d, ddr_d) -> None:
    """trajectory.quintic_sample (planar) of every run at t into (q_d, dq_d, ddq_d), and at t - latency, what
    the law receives, into (r_d, dr_d, ddr_d)."""
    q_start, q_goal, duration, latency = reference
    nv, K = q_start.shape[0], q_start.shape[1]
    s, ds, dds = np.empty(K), np.empty(K), np.empty(K)
    for late in range(2):
        for k in range(K):
            tk = t - latency[k] if late == 1 and latency[k] > 0.0 else t
            s[k], ds[k], dds[k] = quintic(tk / duration[k])
            ds[k] /= duration[k]
            dds[k] /= duration[k] * duration[k]
        x, dx, ddx = (r_d, dr_d, ddr_d) if late == 1 else (q_d, dq_d, ddq_d)
        for i in range(nv):
            for k in range(K):
                delta = q_goal[i, k] - q_start[i, k]
                x[i, k] = q_start[i, k] + s[k] * delta
                dx[i, k] = ds[k] * delta
                ddx[i, k] = dds[k] * delta


@jit
def _switch(s: float, psi: float, mode: int) -> float:
    """switching.switch of one element: sat(s, psi) (Eq. 35), sgn(s) (Eq. 32) when mode is SGN."""
    if mode == SAT and abs(s) <= psi:
        return s / psi
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@jit
def _law(law, gains, mode, memory, nominal, work, solve, delta, q, dq, q_d, dq_d, ddq_d, e, F, SIGk, alive) -> None:
    """The built-in law of code ``law`` for every run into F (nv, K) and its signals into SIGk (n_signals,
    nv, K) (ctc_law, ctc_smc_law, tde_smc_law's statements per run); de = dq_d - dq. The TDE memory of an
    ``alive`` run is updated."""
    kp, kd, lam, gain, psi, h_bar = gains
    F_prev, dq_prev, has_history = memory
    nv, K = q.shape[0], q.shape[1]
    de, u, sv = np.empty((nv, K)), np.empty((nv, K)), np.empty((nv, K))
    for i in range(nv):
        for k in range(K):
            de[i, k] = dq_d[i, k] - dq[i, k]
    if law != CTC:  # ctc_smc.sliding_terms: s = e' + Lambda e, u = q''_d + Lambda e', G sat(s, psi)
        for i in range(nv):
            for k in range(K):
                sv[i, k] = de[i, k] + lam[i, k] * e[i, k]
                u[i, k] = ddq_d[i, k] + lam[i, k] * de[i, k]
        for i in range(nv):
            for k in range(K):
                SIGk[0, i, k] = sv[i, k]
                SIGk[1, i, k] = 1.0 if abs(sv[i, k]) < psi[i, k] else 0.0
    if law == TDE_SMC:
        for i in range(nv):
            for k in range(K):
                robust = gain[i, k] * _switch(sv[i, k], psi[i, k], mode[k])
                N_hat = F_prev[i, k] - h_bar[i, k] * (dq[i, k] - dq_prev[i, k]) / delta if has_history[k] else 0.0
                F[i, k] = h_bar[i, k] * u[i, k] + N_hat + robust
                SIGk[2, i, k] = N_hat
        for k in range(K):
            if alive[k]:
                for i in range(nv):
                    F_prev[i, k] = F[i, k]
                    dq_prev[i, k] = dq[i, k]
                has_history[k] = True
        return
    H, C = work.H, work.C
    planar_terms_batch(nominal, work, q, dq, True)
    x = ddq_d if law == CTC else u
    for i in range(nv):  # spatial.matvec_n, then the law's sums left to right
        for k in range(K):
            acc = 0.0
            for j in range(nv):
                acc += H[i, j, k] * x[j, k]
            if law == CTC:
                F[i, k] = acc + C[i, k] + kp[i, k] * e[i, k] + kd[i, k] * de[i, k]
            else:
                F[i, k] = acc + C[i, k] + gain[i, k] * _switch(sv[i, k], psi[i, k], mode[k])
    if law == CTC:  # the commanded acceleration H^-1 (F - C) of the nominal model
        L, inv, ok, ddq = solve
        for i in range(nv):
            for k in range(K):
                C[i, k] = F[i, k] - C[i, k]
        cholesky_solve_batch(H, C, L, inv, ok, ddq)
        for i in range(nv):
            for k in range(K):
                SIGk[0, i, k] = ddq[i, k]


@jit
def _finite(x, k: int) -> bool:
    for i in range(x.shape[0]):
        if not np.isfinite(x[i, k]):
            return False
    return True


@jit
def _blocks(nv: int, K: int) -> np.ndarray:
    return np.empty((nv, K))


@jit
def _run_soa(
    law, gains, mode, memory, period, substeps, k_begin, k_end, n_samples, models, solve, status, disturbance,
    reference, state, max_error, series, states, count, diverged_at,
) -> None:  # fmt: skip
    """Samples k_begin <= k < k_end of every run still going (count[k] == k_begin, diverged_at[k] < 0), as
    loop._run makes them for one run: the reference, e and the divergence test, the law, the record into row
    k of the run's series, then ``substeps`` RK4 steps of the plant with F held. A run that ends (its last
    sample, a divergence, a non-finite F, an H with no Cholesky factor) gets its count and diverged_at as
    _run returns them, and its state (q_out, v_out: as _run leaves q and v) and impulse copied out. ``states``:
    q, dq, q_d, dq_d and the signals recorded too (t, F and e always)."""
    nominal, nominal_work, plant, plant_work = models
    q, v, impulse, q_out, v_out, impulse_out = state
    T, Q, V, QD, DQD, FF, E, SIG = series
    nv, K = q.shape[0], q.shape[1]
    h = period / substeps
    going = np.zeros(K, dtype=np.bool_)
    alive = np.zeros(K, dtype=np.bool_)
    for k in range(K):
        going[k] = count[k] == k_begin and diverged_at[k] < 0.0 and k_begin < k_end
    q_d, dq_d, ddq_d, r_d, dr_d, ddr_d = (
        _blocks(nv, K),
        _blocks(nv, K),
        _blocks(nv, K),
        _blocks(nv, K),
        _blocks(nv, K),
        _blocks(nv, K),
    )
    e, e_c, F = _blocks(nv, K), _blocks(nv, K), _blocks(nv, K)
    n_sig = SIG.shape[2]
    SIGk = np.zeros((n_sig, nv, K))
    rk = (np.empty((4, nv, K)), np.empty((4, nv, K)), np.empty((4, 6, K)), np.empty((nv, K)), np.empty((nv, K)))
    rk = (*rk, np.empty((nv, K)), np.empty((6, K)))
    plant_solve = (np.empty((nv, nv, K)), np.empty(K), np.empty(K, dtype=np.int64), np.empty((nv, K)))
    for ks in range(k_begin, k_end):
        t = ks * period
        _reference(reference, t, q_d, dq_d, ddq_d, r_d, dr_d, ddr_d)
        for i in range(nv):
            for k in range(K):
                e[i, k] = q_d[i, k] - q[i, k]
                e_c[i, k] = r_d[i, k] - q[i, k]
        stepping = False
        for k in range(K):  # loop.sample_inputs' divergence test
            alive[k] = going[k]
            if not going[k]:
                continue
            worst = 0.0
            for i in range(nv):
                worst = max(worst, abs(e[i, k]))
            if not (_finite(q, k) and _finite(v, k)) or worst > max_error[k]:
                going[k], alive[k], count[k], diverged_at[k] = False, False, ks, t
                for i in range(6):
                    impulse_out[i, k] = impulse[i, k]
        _law(
            law, gains, mode, memory, nominal, nominal_work, solve, period, q, v, r_d, dr_d, ddr_d, e_c, F, SIGk, alive
        )
        for k in range(K):  # loop.sample_outputs: the record, then the run's end if F is not finite or k is last
            if not alive[k]:
                continue
            T[k, ks] = t
            for i in range(nv):
                FF[k, ks, i], E[k, ks, i] = F[i, k], e[i, k]
            if states:
                for i in range(nv):
                    Q[k, ks, i], QD[k, ks, i], V[k, ks, i], DQD[k, ks, i] = q[i, k], q_d[i, k], v[i, k], dq_d[i, k]
                for a in range(n_sig):
                    for i in range(nv):
                        SIG[k, ks, a, i] = SIGk[a, i, k]
            if not _finite(F, k):
                going[k], count[k], diverged_at[k] = False, ks + 1, t
            elif ks == n_samples - 1:
                going[k], count[k] = False, k_end
                for i in range(nv):
                    q_out[i, k], v_out[i, k] = q[i, k], v[i, k]
            else:
                stepping = True
            if not going[k]:
                for i in range(6):
                    impulse_out[i, k] = impulse[i, k]
        if not stepping:
            continue
        for j in range(substeps):
            _rk4_step(plant, plant_work, plant_solve, status, going, disturbance, t + j * h, h, q, v, F, impulse, rk)
            for k in range(K):
                if going[k] and status[k] != 0:  # H had no Cholesky factor in this step
                    going[k], count[k], diverged_at[k] = False, ks + 1, t + j * h
                    for i in range(6):
                        impulse_out[i, k] = impulse[i, k]
    for k in range(K):
        if going[k]:
            count[k] = k_end
            for i in range(nv):
                q_out[i, k], v_out[i, k] = q[i, k], v[i, k]
            for i in range(6):
                impulse_out[i, k] = impulse[i, k]


soa_loop = _run_soa
"""The compiled loop (one for the three laws: the law is an argument), as :func:`~spacectl.sim.loop.warm_up`
takes a loop."""
