"""The multibody tree as the compiled kernels read it: a named Model (the robot, constant) and Data (the
workspace the kernels write), in the manner of Pinocchio's ``Model``/``Data`` and spatial_v2's ``model``.

Body 0 is the base; body b >= 1 is a link, turned by joint b - 1 of the joint vector theta about the z
axis of its own frame (a revolute DH joint, so the joint axis z_b of Table 1 is R_b e_z). ``parent[b] < b``
names the body it hangs from (``parent[0] = -1``): the kernels are one loop over the bodies in this order,
outward for positions and velocities and inward for forces, so a branched or longer tree needs no new
code. The arms of a robot file are packed arm after arm, each link's parent the one before it and an
arm's first link hanging from the base. The kernels take the Model as a :class:`ModelRef` (the same arrays
behind one pointer); Python reads the Model, a named tuple.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba.core import types as nbtypes
from numba.experimental import structref

from ..schema.robot import RobotFile
from .spatial import jit, rot_rpy

__all__ = [
    "PLANAR",
    "SPATIAL",
    "Data",
    "Model",
    "ModelRef",
    "dh_transform",
    "make_data",
    "make_workspace",
    "model_ref",
    "pack",
]

PLANAR = 0
SPATIAL = 1


class Model(NamedTuple):
    """The robot, immutable: ``kind`` (PLANAR or SPATIAL) and per-body and per-end-effector arrays."""

    kind: int
    parent: np.ndarray  # (nb,) int64: the parent body of body b, -1 for the base
    R_fix: np.ndarray  # (nb, 3, 3): rotation from the parent frame to body b's frame before its joint turns
    p_fix: np.ndarray  # (nb, 3): origin of body b's frame in the parent frame (an arm's mount folded in)
    mass: np.ndarray  # (nb,): m_b
    com: np.ndarray  # (nb, 3): CoM c_b in the body frame
    inertia: np.ndarray  # (nb, 3, 3): I_b about the CoM, in the body frame
    tip_body: np.ndarray  # (N,) int64: the body each end effector is fixed to
    tip_R: np.ndarray  # noqa: N815  (N, 3, 3): end-effector frame in that body's frame
    tip_p: np.ndarray  # (N, 3)
    v_index: np.ndarray  # (nv,) int64: the robot's velocity coordinates in [v_0 (3), omega_0 (3), dtheta]

    @property
    def n_bodies(self) -> int:
        return self.parent.shape[0]

    @property
    def n_joints(self) -> int:
        return self.parent.shape[0] - 1

    @property
    def n_base(self) -> int:
        """Number of base velocity coordinates: 3 (x, y, yaw) planar, 6 spatial."""
        return 3 if self.kind == PLANAR else 6


_MODEL_ARRAYS = {"parent": (nbtypes.int64, 1), "R_fix": (nbtypes.float64, 3), "p_fix": (nbtypes.float64, 2),
                 "mass": (nbtypes.float64, 1), "com": (nbtypes.float64, 2), "inertia": (nbtypes.float64, 3),
                 "tip_body": (nbtypes.int64, 1), "tip_R": (nbtypes.float64, 3), "tip_p": (nbtypes.float64, 2),
                 "v_index": (nbtypes.int64, 1)}  # fmt: skip
assert tuple(_MODEL_ARRAYS) == Model._fields[1:]


@structref.register
class ModelRefType(nbtypes.StructRef):
    """numba's type of :class:`ModelRef`."""

    def preprocess_fields(self, fields):
        return tuple((name, nbtypes.unliteral(typ)) for name, typ in fields)


class ModelRef(structref.StructRefProxy):
    """The Model as the kernels take it (:func:`model_ref`): the same named arrays behind one pointer. A
    named tuple is passed by value, its ten arrays copied and reference-counted at every call from one
    kernel to another, which cost 13 % of a forward dynamics; read the fields from the Model in Python."""


structref.define_proxy(ModelRef, ModelRefType, list(Model._fields))
MODEL_REF_TYPE = ModelRefType(
    [("kind", nbtypes.int64)]
    + [(name, nbtypes.Array(dtype, ndim, "C")) for name, (dtype, ndim) in _MODEL_ARRAYS.items()]
)


@jit
def _new_model_ref(kind, parent, R_fix, p_fix, mass, com, inertia, tip_body, tip_R, tip_p, v_index) -> ModelRef:
    """A ModelRef holding the given arrays (compiled and cached, as :func:`_new_data`)."""
    m = structref.new(MODEL_REF_TYPE)
    m.kind, m.parent, m.R_fix, m.p_fix, m.mass, m.com = kind, parent, R_fix, p_fix, mass, com
    m.inertia, m.tip_body, m.tip_R, m.tip_p, m.v_index = inertia, tip_body, tip_R, tip_p, v_index
    return m


def model_ref(model: Model) -> ModelRef:
    """The kernels' handle on ``model`` (its arrays shared, not copied)."""
    return _new_model_ref(*model)


DATA_FIELDS = (
    "model",
    *("R", "o", "r", "I_w", "omega", "v_c", "domega", "dv_c", "f_R", "n_R", "f", "n", "bxf", "J_T"),
    *("H_full", "C_full", "H", "C", "L", "ddq"),
    *("k_q", "k_v", "k_p", "q_s", "v_s", "F_net", "w_B", "R_B", "r_B"),
)


@structref.register
class DataType(nbtypes.StructRef):
    """numba's type of :class:`Data`."""

    def preprocess_fields(self, fields):
        return tuple((name, nbtypes.unliteral(typ)) for name, typ in fields)


class Data(structref.StructRefProxy):
    """The kernels' workspace for one Model (:func:`make_data`); every array is overwritten by each call.

    Per body (inertial frame): R, o (frame origin: r_0 for the base, joint position P_i for a link),
    r (CoM), I_w = R I R^T, omega and v_c (Eqs. 10-11), domega and dv_c (Eqs. 12-13 with q'' = 0), f_R and
    n_R (Eqs. 16-17), f and n (the joint force and moment, Eqs. 18-19; while the inward pass runs, the sums
    over the children), bxf (sum over the children c of b_b x f_c), J_T (one Jacobian column per ancestor).
    H_full, C_full on the full velocity [v_0, omega_0, dtheta]; H, C on the robot's own (``v_index``);
    L (Cholesky factor) and ddq (the solution) for the forward dynamics. The integrator's scratch, so that
    a step allocates nothing: k_q, k_v, k_p (the four RK4 stage rates of q, v and the momentum), q_s, v_s
    (a stage's state), F_net (F - f_D), and the disturbance's base wrench w_B with R_B, r_B. ``model`` is
    the ModelRef of the Model it was made for: a call from Python (:mod:`spacectl.model.entry`) passes the Data
    alone, one pointer for numba to unbox.
    """


structref.define_proxy(Data, DataType, list(DATA_FIELDS))
_NDIM = {"R": 3, "I_w": 3, "C_full": 1, "C": 1, "ddq": 1, "q_s": 1, "v_s": 1, "F_net": 1, "w_B": 1, "r_B": 1}
_DATA_TYPE = DataType(
    [("model", MODEL_REF_TYPE)]
    + [(name, nbtypes.Array(nbtypes.float64, _NDIM.get(name, 2), "C")) for name in DATA_FIELDS[1:]]
)


@jit
def _new_data(
    model, R, o, r, I_w, omega, v_c, domega, dv_c, f_R, n_R, f, n, bxf, J_T, H_full, C_full, H, C, L, ddq,
    k_q, k_v, k_p, q_s, v_s, F_net, w_B, R_B, r_B,
) -> Data:  # fmt: skip
    """A Data for ``model`` holding the given arrays (compiled and cached: the proxy's own constructor
    compiles anew in every process)."""
    d = structref.new(_DATA_TYPE)
    d.model = model
    d.R, d.o, d.r, d.I_w, d.omega, d.v_c, d.domega, d.dv_c = R, o, r, I_w, omega, v_c, domega, dv_c
    d.f_R, d.n_R, d.f, d.n, d.bxf, d.J_T = f_R, n_R, f, n, bxf, J_T
    d.H_full, d.C_full, d.H, d.C, d.L, d.ddq = H_full, C_full, H, C, L, ddq
    d.k_q, d.k_v, d.k_p, d.q_s, d.v_s, d.F_net, d.w_B, d.R_B, d.r_B = k_q, k_v, k_p, q_s, v_s, F_net, w_B, R_B, r_B
    return d


def make_data(model: Model, ref: ModelRef | None = None) -> Data:
    """A fresh workspace for ``model`` (allocate once, reuse for every call); ``ref`` its ModelRef if made."""
    return make_workspace(model, ref)[0]


def make_workspace(model: Model, ref: ModelRef | None = None) -> tuple[Data, dict[str, np.ndarray]]:
    """(Data, its arrays by field name): the arrays are the Data's own buffers, so that Python reads a
    kernel's result (``H``, ``C``, ``ddq``) in place. The Data carries ``ref`` (made if not given)."""
    nb, n = model.n_bodies, model.v_index.shape[0]
    nfull = 5 + nb
    shapes = {"R": (nb, 3, 3), "I_w": (nb, 3, 3), "H_full": (nfull, nfull), "C_full": nfull}
    shapes.update(H=(n, n), C=n, L=(n, n), ddq=n)
    nq = n + (0 if model.kind == PLANAR else 1)
    shapes.update(k_q=(4, nq), k_v=(4, n), k_p=(4, 6), q_s=nq, v_s=n, F_net=n, w_B=6, R_B=(3, 3), r_B=3)
    arrays = {name: np.zeros(shapes.get(name, (nb, 3))) for name in DATA_FIELDS[1:]}
    return _new_data(model_ref(model) if ref is None else ref, *arrays.values()), arrays


def velocity_index(kind: int, n_joints: int) -> np.ndarray:
    """Positions of the robot's velocity coordinates inside the full [v_0 (3), omega_0 (3), dtheta] vector."""
    base = [0, 1, 5] if kind == PLANAR else [0, 1, 2, 3, 4, 5]
    return np.array(base + [6 + j for j in range(n_joints)], dtype=np.int64)


def dh_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Modified (Craig) DH: Rx(alpha) Tx(a) Rz(theta) Tz(d), as a 4x4 homogeneous transform."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def pack(spec: RobotFile, overrides: dict[tuple[str, int], dict] | None = None) -> Model:
    """Pack a robot file into a Model.

    ``overrides`` maps (arm name, 1-based link number) to replacements of ``mass``, ``com`` (3-vector) or
    ``inertia`` (3x3 matrix): the true plant of a scenario with an unknown payload.
    """
    overrides = overrides or {}
    parent, T_fix = [-1], [np.eye(4)]
    mass, com, inertia = [spec.base.mass], [np.zeros(3)], [spec.base.inertia.matrix()]
    tip_body, tip_T = [], []
    for arm_name, arm in spec.arms.items():
        mount = np.eye(4)
        mount[:3, :3] = rot_rpy(*np.radians(arm.mount.rpy_deg))
        mount[:3, 3] = arm.mount.position
        for i, link in enumerate(arm.links, start=1):
            T = dh_transform(math.radians(link.alpha_deg), link.a, link.d, math.radians(link.offset_deg))
            parent.append(0 if i == 1 else len(parent) - 1)
            T_fix.append(mount @ T if i == 1 else T)
            o = overrides.get((arm_name, i), {})
            mass.append(o.get("mass", link.mass))
            com.append(np.asarray(o.get("com", link.com), dtype=float))
            inertia.append(np.asarray(o.get("inertia", link.inertia.matrix()), dtype=float))
        tip = arm.tip
        tip_body.append(len(parent) - 1)
        tip_T.append(dh_transform(math.radians(tip.alpha_deg), tip.a, tip.d, math.radians(tip.offset_deg)))
    T_fix, tip_T = np.array(T_fix), np.array(tip_T).reshape(-1, 4, 4)
    kind = PLANAR if spec.base.kind == "planar" else SPATIAL
    return Model(
        kind=kind,
        parent=np.array(parent, dtype=np.int64),
        R_fix=np.ascontiguousarray(T_fix[:, :3, :3]),
        p_fix=np.ascontiguousarray(T_fix[:, :3, 3]),
        mass=np.array(mass, dtype=np.float64),
        com=np.ascontiguousarray(com, dtype=np.float64),
        inertia=np.ascontiguousarray(inertia, dtype=np.float64),
        tip_body=np.array(tip_body, dtype=np.int64),
        tip_R=np.ascontiguousarray(tip_T[:, :3, :3]),
        tip_p=np.ascontiguousarray(tip_T[:, :3, 3]),
        v_index=velocity_index(kind, len(parent) - 1),
    )
