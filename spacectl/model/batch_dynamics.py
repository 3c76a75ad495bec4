"""The dynamics kernels of :mod:`spacectl.model.dynamics` for K samples of one robot structure at once: H by
the CRBA (Eqs. 6-9), C by the RNEA (Eqs. 10-23) and q'' = H^-1 (F - C) (Eq. 4), in structure-of-arrays
layout with the sample index innermost, so that LLVM vectorises every hot loop across the samples (AVX2:
four samples per instruction).

The samples share the tree (``parent``, joint types and axes, fixed placements ``R_fix``/``p_fix``: the
robot's structure) and differ in the bodies' masses, CoMs and inertias (a payload Monte Carlo's draws) and
in their states. Each sample's result is, bit for bit, what the scalar kernel gives for that sample's Model:
every sample goes through the same floating-point operations in the same order (the kernels below are
:mod:`~spacectl.model.dynamics` and :mod:`~spacectl.model.kinematics` statement by statement, the sample
loop added innermost), and nothing reorders them: no ``fastmath`` (which would reassociate sums and fuse
multiply-adds, so that the vector and the scalar code round differently), cos and sin evaluated one sample
at a time by the same libm (a vector math library, Intel SVML when numba finds it, rounds differently), and
``error_model="numpy"`` so that a division is the plain IEEE one with no zero test to stop vectorisation.

API (every array C-contiguous float64, the sample index last; all callable from compiled code):

- ``stack(models) -> BatchModel``: K :class:`~spacectl.model.tree.Model` s of one structure (ValueError
  otherwise), their masses (nb, K), CoMs (nb, 3, K) and inertias (nb, 3, 3, K) stacked;
  ``put_sample(bmodel, k, model)`` replaces sample k's parameters by another Model's of the same structure.
- ``make_batch_data(bmodel, K=None) -> BatchData``: the workspace (allocate once; every call overwrites it);
  ``make_batch_workspace`` gives its arrays by name as well, to read the results in place from Python.
- ``forward_dynamics_batch(bmodel, bdata, q, v, F, active) -> ddq (nv, K)``: q (nq, K) (nq = 3 + n planar,
  7 + n spatial, the base quaternion [x, y, z, w]), v and F (nv, K), active (K,) bool. A sample whose H has
  no Cholesky factor gets a NaN ddq and ``bdata.status[k] = NOT_POSITIVE_DEFINITE`` (set only for an active
  sample; it stays set until the caller clears it, as ``data.status[0]``).
- ``mass_matrix_and_bias_batch(bmodel, bdata, q, v, active) -> (H (nv, nv, K), C (nv, K))``.

Every sample is computed, active or not (the vector instructions do four at once anyway): an inactive
sample's entries of the results are meaningless (a diverged state gives NaN, never an exception), and the
active samples' results do not depend on them. The returned arrays are bdata's own, overwritten by the next
call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from numba.core import types as nbtypes
from numba.experimental import structref

from . import jitcache as _jitcache  # noqa: F401  (numba's cache folder set before any kernel is compiled or loaded)
from .spatial import add, cross, dot, scale, sub
from .tree import (
    BASE_DOF,
    NOT_POSITIVE_DEFINITE,
    PLANAR,
    PLANAR_BASE_DOF,
    PLANAR_BASE_NQ,
    PRISMATIC,
    SPATIAL_BASE_NQ,
    Model,
)

__all__ = [
    "BatchData",
    "BatchModel",
    "forward_dynamics_batch",
    "make_batch_data",
    "make_batch_workspace",
    "mass_matrix_and_bias_batch",
    "put_sample",
    "stack",
]

jit = njit(cache=True, nogil=True, error_model="numpy")

STRUCTURE = ("kind", "parent", "joint_type", "axis", "R_fix", "p_fix", "v_index")
"""The Model fields every sample of a batch shares (compared exactly by :func:`stack`)."""
PARAMETERS = ("mass", "com", "inertia")
"""The Model fields that differ between samples, stacked with the sample index last."""

_BATCH_MODEL_ARRAYS = {"parent": (nbtypes.int64, 1), "joint_type": (nbtypes.int64, 1),
                       "axis": (nbtypes.float64, 2), "R_fix": (nbtypes.float64, 3), "p_fix": (nbtypes.float64, 2),
                       "v_index": (nbtypes.int64, 1), "mass": (nbtypes.float64, 2), "com": (nbtypes.float64, 3),
                       "inertia": (nbtypes.float64, 4)}  # fmt: skip
assert tuple(_BATCH_MODEL_ARRAYS) == (*STRUCTURE[1:], *PARAMETERS)


@structref.register
class BatchModelType(nbtypes.StructRef):
    """numba's type of :class:`BatchModel`."""

    def preprocess_fields(self, fields):
        return tuple((name, nbtypes.unliteral(typ)) for name, typ in fields)


class BatchModel(structref.StructRefProxy):
    """K samples of one robot structure as the batched kernels take them (:func:`stack`): the shared tree
    and the stacked parameters behind one pointer. Python reads ``template`` (the first sample's Model),
    ``n_samples`` and ``arrays`` (the stacked arrays by field name, the kernels' own buffers)."""


structref.define_proxy(BatchModel, BatchModelType, list(STRUCTURE + PARAMETERS))
_BATCH_MODEL_TYPE = BatchModelType(
    [("kind", nbtypes.int64)]
    + [(name, nbtypes.Array(dtype, ndim, "C")) for name, (dtype, ndim) in _BATCH_MODEL_ARRAYS.items()]
)


@jit
def _new_batch_model(kind, parent, joint_type, axis, R_fix, p_fix, v_index, mass, com, inertia) -> BatchModel:
    """A BatchModel holding the given arrays (compiled and cached, as tree.py's constructors)."""
    m = structref.new(_BATCH_MODEL_TYPE)
    m.kind, m.parent, m.joint_type, m.axis, m.R_fix, m.p_fix = kind, parent, joint_type, axis, R_fix, p_fix
    m.v_index, m.mass, m.com, m.inertia = v_index, mass, com, inertia
    return m


def _check_structure(template: Model, model: Model, k: int) -> None:
    """ValueError unless ``model`` has ``template``'s structure (sample k)."""
    for name in STRUCTURE:
        a, b = getattr(template, name), getattr(model, name)
        if name == "kind":
            same = a == b
        else:
            a, b = np.asarray(a), np.asarray(b)
            same = a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
        if not same:
            raise ValueError(f"sample {k}: its Model's {name} differs from sample 0's: a batch shares one structure")
    for name in PARAMETERS:
        if np.shape(getattr(model, name)) != np.shape(getattr(template, name)):
            raise ValueError(f"sample {k}: its Model's {name} has another shape than sample 0's")


def stack(models: Sequence[Model]) -> BatchModel:
    """The batch of ``models`` (K >= 1 Models of one structure: ValueError otherwise), sample k = models[k]."""
    models = list(models)
    if not models:
        raise ValueError("a batch needs at least one Model")
    template = models[0]
    for k, model in enumerate(models):
        _check_structure(template, model, k)
    arrays = {name: np.ascontiguousarray(getattr(template, name)) for name in STRUCTURE[1:]}
    for name in PARAMETERS:  # the sample index last: (nb, ..., K)
        arrays[name] = np.ascontiguousarray(np.stack([getattr(m, name) for m in models], axis=-1), dtype=np.float64)
    bmodel = _new_batch_model(int(template.kind), *arrays.values())
    bmodel.template, bmodel.n_samples, bmodel.arrays = template, len(models), arrays
    return bmodel


def put_sample(bmodel: BatchModel, k: int, model: Model) -> None:
    """Sample k's parameters replaced by ``model``'s (its structure the batch's: ValueError otherwise)."""
    if not 0 <= k < bmodel.n_samples:
        raise ValueError(f"sample {k} is not in a batch of {bmodel.n_samples}")
    _check_structure(bmodel.template, model, k)
    for name in PARAMETERS:
        bmodel.arrays[name][..., k] = getattr(model, name)


BATCH_DATA_FIELDS = (
    *("R", "o", "r", "I_w", "axis_w", "cos", "sin", "S", "I_h", "I_O", "Ic_m", "Ic_h", "Ic_O", "V", "A", "f"),
    *("F_i", "H_base", "H", "C", "L", "inv", "ddq", "ok", "status"),
)
_BATCH_NDIM = {"R": 4, "I_w": 4, "I_O": 4, "Ic_O": 4, "H_base": 3, "H": 3, "L": 3, "r": 3, "o": 3, "axis_w": 3}
_BATCH_NDIM.update(S=3, I_h=3, Ic_h=3, V=3, A=3, f=3, inv=1, ok=1, status=1)
_BATCH_INTEGER = ("ok", "status")


@structref.register
class BatchDataType(nbtypes.StructRef):
    """numba's type of :class:`BatchData`."""

    def preprocess_fields(self, fields):
        return tuple((name, nbtypes.unliteral(typ)) for name, typ in fields)


class BatchData(structref.StructRefProxy):
    """The batched kernels' workspace (:func:`make_batch_data`), the arrays of :class:`~spacectl.model.tree.Data`
    with the sample index last: per body R, o, r, I_w, axis_w, cos and sin of its joint, S, I_h, I_O, the
    composite inertias Ic_m, Ic_h, Ic_O, the RNEA's V, A, f; F_i (Ic_i S_i in the CRBA), H_base (the base's
    6 x 6 block on [v_0, omega_0]), H and C on the robot's own velocity, L and inv (the Cholesky factor and
    its pivots' reciprocals), ddq, ok (scratch: 1 while a sample's factorisation succeeds) and status (K,)
    (NOT_POSITIVE_DEFINITE once a sample's factorisation failed). Python reads ``arrays`` (by field name,
    the kernels' own buffers)."""


structref.define_proxy(BatchData, BatchDataType, list(BATCH_DATA_FIELDS))
_BATCH_DATA_TYPE = BatchDataType(
    [
        (
            name,
            nbtypes.Array(nbtypes.int64 if name in _BATCH_INTEGER else nbtypes.float64, _BATCH_NDIM.get(name, 2), "C"),
        )
        for name in BATCH_DATA_FIELDS
    ]
)


@jit
def _new_batch_data(R, o, r, I_w, axis_w, cos, sin, S, I_h, I_O, Ic_m, Ic_h, Ic_O, V, A, f, F_i, H_base, H, C, L, inv,
                    ddq, ok, status) -> BatchData:  # fmt: skip
    """A BatchData holding the given arrays (compiled and cached)."""
    d = structref.new(_BATCH_DATA_TYPE)
    d.R, d.o, d.r, d.I_w, d.axis_w, d.cos, d.sin, d.S = R, o, r, I_w, axis_w, cos, sin, S
    d.I_h, d.I_O, d.Ic_m, d.Ic_h, d.Ic_O, d.V, d.A, d.f = I_h, I_O, Ic_m, Ic_h, Ic_O, V, A, f
    d.F_i, d.H_base, d.H, d.C, d.L, d.inv, d.ddq, d.ok, d.status = F_i, H_base, H, C, L, inv, ddq, ok, status
    return d


def make_batch_workspace(bmodel: BatchModel, K: int | None = None) -> tuple[BatchData, dict[str, np.ndarray]]:
    """(BatchData, its arrays by field name) for ``bmodel``'s K samples (``K``, if given, must be that)."""
    template, n_samples = bmodel.template, bmodel.n_samples
    if K is not None and n_samples != K:
        raise ValueError(f"a workspace of {K} samples for a batch of {n_samples}")
    K, nb, n = n_samples, template.n_bodies, template.v_index.shape[0]
    shapes = {"R": (nb, 3, 3, K), "I_w": (nb, 3, 3, K), "I_O": (nb, 3, 3, K), "Ic_O": (nb, 3, 3, K)}
    shapes.update(cos=(nb, K), sin=(nb, K), Ic_m=(nb, K), S=(nb, 6, K), V=(nb, 6, K), A=(nb, 6, K), f=(nb, 6, K))
    shapes.update(
        F_i=(6, K), H_base=(6, 6, K), H=(n, n, K), C=(n, K), L=(n, n, K), inv=(K,), ddq=(n, K), ok=(K,), status=(K,)
    )
    arrays = {
        name: np.zeros(shapes.get(name, (nb, 3, K)), dtype=np.int64 if name in _BATCH_INTEGER else np.float64)
        for name in BATCH_DATA_FIELDS
    }
    bdata = _new_batch_data(*arrays.values())
    bdata.arrays = arrays
    return bdata, arrays


def make_batch_data(bmodel: BatchModel, K: int | None = None) -> BatchData:
    """A fresh workspace for ``bmodel``'s K samples (allocate once, reuse for every call)."""
    return make_batch_workspace(bmodel, K)[0]


@jit
def _at(a: np.ndarray, b: int, k: int):
    """a[b, 0:3, k] of an (nb, 3, K) array as a 3-tuple."""
    return (a[b, 0, k], a[b, 1, k], a[b, 2, k])


@jit
def _put(a: np.ndarray, b: int, k: int, v) -> None:
    """a[b, 0:3, k] = v."""
    a[b, 0, k], a[b, 1, k], a[b, 2, k] = v[0], v[1], v[2]


@jit
def _matvec_at(M: np.ndarray, b: int, k: int, a):
    """M[b, :, :, k] a for an (nb, 3, 3, K) array M (spatial.matvec_at, sample k)."""
    return (
        M[b, 0, 0, k] * a[0] + M[b, 0, 1, k] * a[1] + M[b, 0, 2, k] * a[2],
        M[b, 1, 0, k] * a[0] + M[b, 1, 1, k] * a[1] + M[b, 1, 2, k] * a[2],
        M[b, 2, 0, k] * a[0] + M[b, 2, 1, k] * a[1] + M[b, 2, 2, k] * a[2],
    )


@jit
def _angular(S: np.ndarray, b: int, k: int):
    """The angular half (rows 0-2) of a spatial (nb, 6, K) array at body b, sample k."""
    return (S[b, 0, k], S[b, 1, k], S[b, 2, k])


@jit
def _linear(S: np.ndarray, b: int, k: int):
    """The linear half (rows 3-5) of a spatial (nb, 6, K) array at body b, sample k."""
    return (S[b, 3, k], S[b, 4, k], S[b, 5, k])


@jit
def _trig(bmodel: BatchModel, bdata: BatchData, q: np.ndarray) -> None:
    """cos and sin of every revolute joint's angle (and of a planar base's yaw, in row 0), one sample at a
    time: the scalar kernels' libm, never a vector math library."""
    parent, joint_type, cs, sn = bmodel.parent, bmodel.joint_type, bdata.cos, bdata.sin
    K = q.shape[1]
    nq0 = PLANAR_BASE_NQ if bmodel.kind == PLANAR else SPATIAL_BASE_NQ
    for b in range(parent.shape[0]):
        if b == 0:
            if bmodel.kind != PLANAR:
                continue
            row = 2
        elif joint_type[b] == PRISMATIC:
            continue
        else:
            row = nq0 + b - 1
        for k in range(K):
            th = q[row, k]
            cs[b, k] = math.cos(th)
            sn[b, k] = math.sin(th)


@jit
def _base_pose(bmodel: BatchModel, bdata: BatchData, q: np.ndarray) -> None:
    """R_0 and r_0 (kinematics.base_pose per sample; spatial.quat_to_rot for a spatial base)."""
    R, o, K = bdata.R, bdata.o, q.shape[1]
    if bmodel.kind == PLANAR:
        cs, sn = bdata.cos, bdata.sin
        for k in range(K):
            c, s = cs[0, k], sn[0, k]
            R[0, 0, 0, k], R[0, 0, 1, k], R[0, 0, 2, k] = c, -s, 0.0
            R[0, 1, 0, k], R[0, 1, 1, k], R[0, 1, 2, k] = s, c, 0.0
            R[0, 2, 0, k], R[0, 2, 1, k], R[0, 2, 2, k] = 0.0, 0.0, 1.0
            o[0, 0, k], o[0, 1, k], o[0, 2, k] = q[0, k], q[1, k], 0.0
        return
    for k in range(K):
        x, y, z, w = q[3, k], q[4, k], q[5, k], q[6, k]
        n = np.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / n, y / n, z / n, w / n
        R[0, 0, 0, k] = 1.0 - 2.0 * (y * y + z * z)
        R[0, 0, 1, k] = 2.0 * (x * y - z * w)
        R[0, 0, 2, k] = 2.0 * (x * z + y * w)
        R[0, 1, 0, k] = 2.0 * (x * y + z * w)
        R[0, 1, 1, k] = 1.0 - 2.0 * (x * x + z * z)
        R[0, 1, 2, k] = 2.0 * (y * z - x * w)
        R[0, 2, 0, k] = 2.0 * (x * z - y * w)
        R[0, 2, 1, k] = 2.0 * (y * z + x * w)
        R[0, 2, 2, k] = 1.0 - 2.0 * (x * x + y * y)
        o[0, 0, k], o[0, 1, k], o[0, 2, k] = q[0, k], q[1, k], q[2, k]


@jit
def _origins(R: np.ndarray, o: np.ndarray, b: int, p: int, p_fix: np.ndarray, K: int) -> None:
    """o_b = o_p + R_p p_fix for every sample (the placement of body b's frame origin)."""
    p0, p1, p2 = p_fix[b, 0], p_fix[b, 1], p_fix[b, 2]
    for i in range(3):
        for k in range(K):
            o[b, i, k] = o[p, i, k] + R[p, i, 0, k] * p0 + R[p, i, 1, k] * p1 + R[p, i, 2, k] * p2


@jit
def frames_batch(bmodel: BatchModel, bdata: BatchData, q: np.ndarray) -> None:
    """kinematics.frames for every sample: R_b, o_b and z_b outward over the tree. Each loop over the
    samples writes one array (or two), so that LLVM needs few run-time checks that arrays do not overlap
    (beyond eight, it does not vectorise the loop)."""
    R, o, z, R_fix, p_fix = bdata.R, bdata.o, bdata.axis_w, bmodel.R_fix, bmodel.p_fix
    parent, axis, joint_type, cs, sn = bmodel.parent, bmodel.axis, bmodel.joint_type, bdata.cos, bdata.sin
    K = q.shape[1]
    _trig(bmodel, bdata, q)
    _base_pose(bmodel, bdata, q)
    nq0 = PLANAR_BASE_NQ if bmodel.kind == PLANAR else SPATIAL_BASE_NQ
    for b in range(1, parent.shape[0]):
        p = parent[b]
        row = nq0 + b - 1
        ax, ay, az = axis[b, 0], axis[b, 1], axis[b, 2]
        revolute = joint_type[b] != PRISMATIC
        F00, F01, F02 = R_fix[b, 0, 0], R_fix[b, 0, 1], R_fix[b, 0, 2]
        F10, F11, F12 = R_fix[b, 1, 0], R_fix[b, 1, 1], R_fix[b, 1, 2]
        F20, F21, F22 = R_fix[b, 2, 0], R_fix[b, 2, 1], R_fix[b, 2, 2]
        if revolute and ax == 0.0 and ay == 0.0 and az == 1.0:  # a DH joint: E = Rz(theta), z_b = R_b e_z
            for i in range(3):
                for k in range(K):
                    c, s = cs[b, k], sn[b, k]
                    Rp0, Rp1, Rp2 = R[p, i, 0, k], R[p, i, 1, k], R[p, i, 2, k]
                    a0 = Rp0 * F00 + Rp1 * F10 + Rp2 * F20
                    a1 = Rp0 * F01 + Rp1 * F11 + Rp2 * F21
                    R[b, i, 2, k] = Rp0 * F02 + Rp1 * F12 + Rp2 * F22
                    R[b, i, 0, k] = a0 * c + a1 * s
                    R[b, i, 1, k] = -a0 * s + a1 * c
                for k in range(K):
                    z[b, i, k] = R[b, i, 2, k]
            _origins(R, o, b, p, p_fix, K)
            continue
        for i in range(3):
            for k in range(K):
                c, s = (cs[b, k], sn[b, k]) if revolute else (1.0, 0.0)
                t = 1.0 - c
                E00, E11, E22 = c + t * ax * ax, c + t * ay * ay, c + t * az * az
                E01, E10 = t * ax * ay - s * az, t * ax * ay + s * az
                E02, E20 = t * ax * az + s * ay, t * ax * az - s * ay
                E12, E21 = t * ay * az - s * ax, t * ay * az + s * ax
                Rp0, Rp1, Rp2 = R[p, i, 0, k], R[p, i, 1, k], R[p, i, 2, k]
                a0 = Rp0 * F00 + Rp1 * F10 + Rp2 * F20
                a1 = Rp0 * F01 + Rp1 * F11 + Rp2 * F21
                a2 = Rp0 * F02 + Rp1 * F12 + Rp2 * F22
                R[b, i, 0, k] = a0 * E00 + a1 * E10 + a2 * E20
                R[b, i, 1, k] = a0 * E01 + a1 * E11 + a2 * E21
                R[b, i, 2, k] = a0 * E02 + a1 * E12 + a2 * E22
        _origins(R, o, b, p, p_fix, K)
        for k in range(K):
            _put(z, b, k, _matvec_at(R, b, k, (ax, ay, az)))
        if not revolute:
            for k in range(K):
                _put(o, b, k, add(_at(o, b, k), scale(q[row, k], _at(z, b, k))))


@jit
def body_state_batch(bmodel: BatchModel, bdata: BatchData, q: np.ndarray) -> None:
    """dynamics.body_state for every sample: frames, CoMs, I_w = R I R^T, the spatial inertias (I_h, I_O)
    and the motion subspaces S (a loop over the samples per array written, as in :func:`frames_batch`)."""
    frames_batch(bmodel, bdata, q)
    R, I, Iw, o, r, z, Ih, IO, S = (
        bdata.R,
        bmodel.inertia,
        bdata.I_w,
        bdata.o,
        bdata.r,
        bdata.axis_w,
        bdata.I_h,
        bdata.I_O,
        bdata.S,
    )
    mass, com, joint_type = bmodel.mass, bmodel.com, bmodel.joint_type
    K = q.shape[1]
    for b in range(bmodel.parent.shape[0]):
        for k in range(K):  # kinematics.body_coms
            _put(r, b, k, add(_at(o, b, k), _matvec_at(R, b, k, _at(com, b, k))))
        for i in range(3):
            for k in range(K):
                Ri0, Ri1, Ri2 = R[b, i, 0, k], R[b, i, 1, k], R[b, i, 2, k]
                t0 = Ri0 * I[b, 0, 0, k] + Ri1 * I[b, 1, 0, k] + Ri2 * I[b, 2, 0, k]  # row i of R_b I_b
                t1 = Ri0 * I[b, 0, 1, k] + Ri1 * I[b, 1, 1, k] + Ri2 * I[b, 2, 1, k]
                t2 = Ri0 * I[b, 0, 2, k] + Ri1 * I[b, 1, 2, k] + Ri2 * I[b, 2, 2, k]
                for j in range(3):
                    Iw[b, i, j, k] = t0 * R[b, j, 0, k] + t1 * R[b, j, 1, k] + t2 * R[b, j, 2, k]
        for k in range(K):
            _put(Ih, b, k, scale(mass[b, k], sub(_at(r, b, k), _at(o, 0, k))))
        for k in range(K):
            m = mass[b, k]
            c = sub(_at(r, b, k), _at(o, 0, k))
            cc = dot(c, c)
            for i in range(3):
                for j in range(3):
                    IO[b, i, j, k] = Iw[b, i, j, k] - m * c[i] * c[j]
                IO[b, i, i, k] += m * cc
        if b == 0:
            continue
        if joint_type[b] == PRISMATIC:
            for i in range(3):
                for k in range(K):
                    S[b, i, k] = 0.0
                    S[b, 3 + i, k] = z[b, i, k]
            continue
        for k in range(K):
            zb = _at(z, b, k)
            u = cross(sub(_at(o, b, k), _at(o, 0, k)), zb)
            for i in range(3):
                S[b, i, k] = zb[i]
                S[b, 3 + i, k] = u[i]


@jit
def _inertia_times(m: float, h, I_O: np.ndarray, b: int, k: int, w, u):
    """dynamics._inertia_times for sample k: the spatial inertia (m, h, I_O[b]) times the motion (w; u)."""
    n = add(_matvec_at(I_O, b, k, w), cross(h, u))
    f = sub(scale(m, u), cross(h, w))
    return n, f


@jit
def _own(kind: int, full: int) -> int:
    """The robot's own velocity coordinate of a full one ([v_0, omega_0, dtheta]), -1 for none (a planar
    base's v_z, omega_x, omega_y)."""
    if kind != PLANAR or full >= BASE_DOF:
        return full - (BASE_DOF - PLANAR_BASE_DOF if kind == PLANAR else 0)
    return 0 if full == 0 else (1 if full == 1 else (2 if full == 5 else -1))


@jit
def crba_batch(bmodel: BatchModel, bdata: BatchData) -> np.ndarray:
    """dynamics.crba for every sample: H (nv, nv, K) of Eqs. 6-9 from the body state in bdata (the entries
    of two joints on different branches never written: zero since :func:`make_batch_data`)."""
    parent, nb, kind = bmodel.parent, bmodel.parent.shape[0], bmodel.kind
    Icm, Ich, IcO, H, Hb, S, Ih, IO = (
        bdata.Ic_m,
        bdata.Ic_h,
        bdata.Ic_O,
        bdata.H,
        bdata.H_base,
        bdata.S,
        bdata.I_h,
        bdata.I_O,
    )
    mass, Fi = bmodel.mass, bdata.F_i
    K = mass.shape[1]
    for b in range(nb):
        for k in range(K):
            Icm[b, k] = mass[b, k]
        for i in range(3):
            for k in range(K):
                Ich[b, i, k] = Ih[b, i, k]
            for j in range(3):
                for k in range(K):
                    IcO[b, i, j, k] = IO[b, i, j, k]
    for i in range(nb - 1, 0, -1):  # inward: Ic_parent += Ic_i
        p = parent[i]
        for k in range(K):
            Icm[p, k] += Icm[i, k]
        for a in range(3):
            for k in range(K):
                Ich[p, a, k] += Ich[i, a, k]
            for c in range(3):
                for k in range(K):
                    IcO[p, a, c, k] += IcO[i, a, c, k]
    base = _own(kind, BASE_DOF)  # the own column of joint 1 (body 1)
    for i in range(1, nb):
        ci = base + i - 1
        for k in range(K):
            n, f = _inertia_times(Icm[i, k], _at(Ich, i, k), IcO, i, k, _angular(S, i, k), _linear(S, i, k))
            for a in range(3):
                Fi[a, k], Fi[3 + a, k] = n[a], f[a]  # F = Ic_i S_i
        j = i
        while j > 0:  # H_ii, then H_ij for every ancestor joint j
            cj = base + j - 1
            for k in range(K):
                n, f = (Fi[0, k], Fi[1, k], Fi[2, k]), (Fi[3, k], Fi[4, k], Fi[5, k])
                H[ci, cj, k] = H[cj, ci, k] = dot(_angular(S, j, k), n) + dot(_linear(S, j, k), f)
            j = parent[j]
        for a in range(3):  # S_0^T F: the base's velocity [v_0, omega_0] is its spatial velocity (omega_0; v_0)
            ra, rn = _own(kind, a), _own(kind, 3 + a)
            if ra >= 0:
                for k in range(K):
                    H[ra, ci, k] = H[ci, ra, k] = Fi[3 + a, k]
            if rn >= 0:
                for k in range(K):
                    H[rn, ci, k] = H[ci, rn, k] = Fi[a, k]
    for k in range(K):  # Ic_0 in the base's coordinates: [[M 1, -h~], [h~, I_O]]
        M, h = Icm[0, k], _at(Ich, 0, k)
        for a in range(3):
            for c in range(3):
                Hb[a, c, k] = 0.0
                Hb[3 + a, 3 + c, k] = IcO[0, a, c, k]
            Hb[a, a, k] = M
        Hb[0, 4, k], Hb[0, 5, k], Hb[1, 5, k] = h[2], -h[1], h[0]
        Hb[1, 3, k], Hb[2, 3, k], Hb[2, 4, k] = -h[2], h[1], -h[0]
        Hb[0, 3, k] = Hb[1, 4, k] = Hb[2, 5, k] = 0.0
        for a in range(3):
            for c in range(3):
                Hb[3 + c, a, k] = Hb[a, 3 + c, k]
    for a in range(BASE_DOF):
        ra = _own(kind, a)
        if ra < 0:
            continue
        for c in range(BASE_DOF):
            rc = _own(kind, c)
            if rc >= 0:
                for k in range(K):
                    H[ra, rc, k] = Hb[a, c, k]
    return H


@jit
def rnea_bias_batch(bmodel: BatchModel, bdata: BatchData, v: np.ndarray) -> np.ndarray:
    """dynamics.rnea_bias for every sample: C (nv, K) of Eqs. 10-23 from the body state in bdata."""
    parent, nb, kind = bmodel.parent, bmodel.parent.shape[0], bmodel.kind
    V, A, fs, C, S, Ih, IO, mass = bdata.V, bdata.A, bdata.f, bdata.C, bdata.S, bdata.I_h, bdata.I_O, bmodel.mass
    K = v.shape[1]
    nv0 = PLANAR_BASE_DOF if kind == PLANAR else BASE_DOF
    for k in range(K):  # the base: V_0 = (omega_0; v_0), A_0 = (0; -omega_0 x v_0) (kinematics.base_twist)
        if kind == PLANAR:
            V[0, 0, k], V[0, 1, k], V[0, 2, k], V[0, 3, k], V[0, 4, k], V[0, 5, k] = (
                0.0,
                0.0,
                v[2, k],
                v[0, k],
                v[1, k],
                0.0,
            )
        else:
            V[0, 0, k], V[0, 1, k], V[0, 2, k], V[0, 3, k], V[0, 4, k], V[0, 5, k] = (
                v[3, k],
                v[4, k],
                v[5, k],
                v[0, k],
                v[1, k],
                v[2, k],
            )
    for k in range(K):
        a0 = scale(-1.0, cross(_angular(V, 0, k), _linear(V, 0, k)))
        A[0, 0, k], A[0, 1, k], A[0, 2, k], A[0, 3, k], A[0, 4, k], A[0, 5, k] = 0.0, 0.0, 0.0, a0[0], a0[1], a0[2]
    for b in range(nb):
        if b > 0:
            p = parent[b]
            dof = nv0 + b - 1
            for a in range(6):  # V_i = V_p + S_i dtheta_i
                for k in range(K):
                    V[b, a, k] = V[p, a, k] + v[dof, k] * S[b, a, k]
            for k in range(K):  # A_i = A_p + V_i x S_i dtheta_i: (w x sw; w x su + u x sw)
                sw, su = scale(v[dof, k], _angular(S, b, k)), scale(v[dof, k], _linear(S, b, k))
                w, u = _angular(V, b, k), _linear(V, b, k)
                dw = add(_angular(A, p, k), cross(w, sw))
                du = add(_linear(A, p, k), add(cross(w, su), cross(u, sw)))
                for a in range(3):
                    A[b, a, k], A[b, 3 + a, k] = dw[a], du[a]
        for k in range(K):
            w, u, dw, du = _angular(V, b, k), _linear(V, b, k), _angular(A, b, k), _linear(A, b, k)
            h = _at(Ih, b, k)
            m = mass[b, k]
            na, fa = _inertia_times(m, h, IO, b, k, dw, du)  # I_i A_i
            nv, fv = _inertia_times(m, h, IO, b, k, w, u)  # I_i V_i
            n = add(na, add(cross(w, nv), cross(u, fv)))  # + V_i x* I_i V_i: (w x n + u x f; w x f)
            f = add(fa, cross(w, fv))
            for a in range(3):
                fs[b, a, k], fs[b, 3 + a, k] = n[a], f[a]
    for i in range(nb - 1, 0, -1):  # inward
        p = parent[i]
        ci = nv0 + i - 1
        for k in range(K):
            C[ci, k] = dot(_angular(S, i, k), _angular(fs, i, k)) + dot(_linear(S, i, k), _linear(fs, i, k))
        for a in range(6):
            for k in range(K):
                fs[p, a, k] += fs[i, a, k]
    for a in range(3):
        ra, rn = _own(kind, a), _own(kind, 3 + a)
        if ra >= 0:
            for k in range(K):
                C[ra, k] = fs[0, 3 + a, k]
        if rn >= 0:
            for k in range(K):
                C[rn, k] = fs[0, a, k]
    return C


@jit
def cholesky_solve_batch(
    A: np.ndarray, b: np.ndarray, L: np.ndarray, inv: np.ndarray, ok: np.ndarray, x: np.ndarray
) -> None:
    """dynamics.cholesky_solve_into for every sample: x = A^-1 b (A (n, n, K) symmetric positive definite),
    L and inv (K,) scratch; ok[k] = 1 if sample k's A had a Cholesky factor, else 0 and x[:, k] NaN."""
    n, K = b.shape[0], b.shape[1]
    for k in range(K):
        ok[k] = 1
    for j in range(n):  # A = L L^T, column by column (only the lower triangle of A is read)
        for k in range(K):
            L[j, j, k] = A[j, j, k]
        for m in range(j):
            for k in range(K):
                L[j, j, k] -= L[j, m, k] * L[j, m, k]
        for k in range(K):
            s = L[j, j, k]
            if not s > 0.0:
                ok[k] = 0
            d = np.sqrt(s)
            L[j, j, k] = d
            inv[k] = 1.0 / d
        for i in range(j + 1, n):
            for k in range(K):
                L[i, j, k] = A[i, j, k]
            for m in range(j):
                for k in range(K):
                    L[i, j, k] -= L[i, m, k] * L[j, m, k]
            for k in range(K):
                L[i, j, k] = L[i, j, k] * inv[k]
    for i in range(n):  # L y = b, then L^T x = y
        for k in range(K):
            x[i, k] = b[i, k]
        for m in range(i):
            for k in range(K):
                x[i, k] -= L[i, m, k] * x[m, k]
        for k in range(K):
            x[i, k] = x[i, k] / L[i, i, k]
    for i in range(n - 1, -1, -1):
        for m in range(i + 1, n):
            for k in range(K):
                x[i, k] -= L[m, i, k] * x[m, k]
        for k in range(K):
            x[i, k] = x[i, k] / L[i, i, k]
    for k in range(K):
        if ok[k] == 0:
            for i in range(n):
                x[i, k] = np.nan


@jit
def mass_matrix_and_bias_batch(
    bmodel: BatchModel, bdata: BatchData, q: np.ndarray, v: np.ndarray, active: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """dynamics.mass_matrix_and_bias for every sample: (H (nv, nv, K), C (nv, K)) at (q, v) (bdata's arrays;
    an inactive sample's entries meaningless)."""
    body_state_batch(bmodel, bdata, q)
    return crba_batch(bmodel, bdata), rnea_bias_batch(bmodel, bdata, v)


@jit
def forward_dynamics_batch(
    bmodel: BatchModel, bdata: BatchData, q: np.ndarray, v: np.ndarray, F: np.ndarray, active: np.ndarray
) -> np.ndarray:
    """dynamics.forward_dynamics for every sample: q'' = H^-1 (F - C) (Eq. 4), bdata.ddq (nv, K). An active
    sample whose H has no Cholesky factor gets NaN and bdata.status[k] = NOT_POSITIVE_DEFINITE (kept until
    the caller clears it)."""
    body_state_batch(bmodel, bdata, q)
    H = crba_batch(bmodel, bdata)
    C = rnea_bias_batch(bmodel, bdata, v)
    K = C.shape[1]
    for i in range(C.shape[0]):
        for k in range(K):
            C[i, k] = F[i, k] - C[i, k]
    ok, status = bdata.ok, bdata.status
    cholesky_solve_batch(H, C, bdata.L, bdata.inv, ok, bdata.ddq)
    for k in range(K):
        if active[k] and ok[k] == 0:
            status[k] = NOT_POSITIVE_DEFINITE
    return bdata.ddq
