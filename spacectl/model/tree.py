"""The multibody tree as the compiled kernels read it: a named Model (the robot, constant) and Data (the
workspace the kernels write), in the manner of Pinocchio's ``Model``/``Data`` and spatial_v2's ``model``.

Body 0 is the base; body b >= 1 is a link, moved by joint b - 1 of the joint vector theta: a revolute joint
turns the body's frame about ``axis[b]`` (a unit vector in that frame; e_z for the paper's DH joints, so
the joint axis z_b of Table 1 is R_b e_z), a prismatic one slides it along ``axis[b]``, from the frame's
placement (R_fix, p_fix) in its parent's frame at zero joint value. ``parent[b] < b``
names the body it hangs from (``parent[0] = -1``): the kernels are one loop over the bodies in this order,
outward for positions and velocities and inward for forces, so a branched or longer tree needs no new
code. The arms are packed arm after arm, each arm's links contiguous in list order, a link hanging from
the base where it hangs from its arm's mount frame. The kernels take the Model as a :class:`ModelRef` (the same arrays
behind one pointer); Python reads the Model, a named tuple.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba.core import types as nbtypes
from numba.experimental import structref

from .description import Overrides, RobotDescription
from .spatial import jit

__all__ = [
    "BASE_DOF",
    "NOT_POSITIVE_DEFINITE",
    "PLANAR",
    "PLANAR_BASE_DOF",
    "PLANAR_BASE_NQ",
    "PRISMATIC",
    "REVOLUTE",
    "SPATIAL",
    "SPATIAL_BASE_NQ",
    "Data",
    "Model",
    "ModelRef",
    "failed",
    "make_data",
    "make_workspace",
    "model_ref",
    "pack",
    "plane_aligned",
    "velocity_index",
]

PLANAR = 0
SPATIAL = 1

REVOLUTE = 0
PRISMATIC = 1
"""Joint types (``Model.joint_type``): a rotation about the body's ``axis``, a translation along it."""

BASE_DOF = 6
"""The base's coordinates in the full velocity [v_0 (3), omega_0 (3), dtheta]: joint b - 1's column of H_full
is BASE_DOF + b - 1 (:func:`full_column`)."""
PLANAR_BASE_DOF = 3
"""A planar base's own velocity coordinates: v_x, v_y, omega_z."""
SPATIAL_BASE_NQ = 7
"""A spatial base's configuration coordinates: r_0 (3) and the unit quaternion (4)."""
PLANAR_BASE_NQ = 3
"""A planar base's configuration coordinates: x, y, yaw."""

NOT_POSITIVE_DEFINITE = 1
"""``data.status[0]`` after a forward dynamics whose H had no Cholesky factor (0: every solve succeeded)."""


class Model(NamedTuple):
    """The robot, immutable: ``kind`` (PLANAR or SPATIAL) and per-body and per-end-effector arrays."""

    kind: int
    parent: np.ndarray  # (nb,) int64: the parent body of body b, -1 for the base
    R_fix: np.ndarray  # (nb, 3, 3): rotation from the parent frame to body b's frame before its joint moves
    p_fix: np.ndarray  # (nb, 3): origin of body b's frame in the parent frame at zero joint value (mount folded in)
    joint_type: np.ndarray  # (nb,) int64: REVOLUTE or PRISMATIC (the base's entry unused)
    axis: np.ndarray  # (nb, 3): unit joint axis in body b's frame
    mass: np.ndarray  # (nb,): m_b
    com: np.ndarray  # (nb, 3): CoM c_b in the body frame
    inertia: np.ndarray  # (nb, 3, 3): I_b about the CoM, in the body frame
    tip_body: np.ndarray  # (N,) int64: the body each end effector is fixed to
    tip_R: np.ndarray  # noqa: N815  (N, 3, 3): end-effector frame in that body's frame
    tip_p: np.ndarray  # (N, 3)
    v_index: np.ndarray  # (nv,) int64: the robot's velocity coordinates in [v_0 (3), omega_0 (3), dtheta]
    plane_aligned: bool = False  # planar with frames keeping the plane (:func:`plane_aligned`, set by pack)

    @property
    def n_bodies(self) -> int:
        return self.parent.shape[0]

    @property
    def n_joints(self) -> int:
        return self.parent.shape[0] - 1

    @property
    def n_base(self) -> int:
        """Number of base velocity coordinates: 3 (x, y, yaw) planar, 6 spatial."""
        return PLANAR_BASE_DOF if self.kind == PLANAR else BASE_DOF

    @property
    def n_full(self) -> int:
        """Size of the full velocity [v_0, omega_0, dtheta] the kernels work in."""
        return BASE_DOF + self.n_joints


_MODEL_ARRAYS = {"parent": (nbtypes.int64, 1), "R_fix": (nbtypes.float64, 3), "p_fix": (nbtypes.float64, 2),
                 "joint_type": (nbtypes.int64, 1), "axis": (nbtypes.float64, 2),
                 "mass": (nbtypes.float64, 1), "com": (nbtypes.float64, 2), "inertia": (nbtypes.float64, 3),
                 "tip_body": (nbtypes.int64, 1), "tip_R": (nbtypes.float64, 3), "tip_p": (nbtypes.float64, 2),
                 "v_index": (nbtypes.int64, 1)}  # fmt: skip
assert tuple(_MODEL_ARRAYS) == Model._fields[1:-1]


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
    + [("plane_aligned", nbtypes.boolean)]
)


@jit
def full_column(b: int) -> int:
    """The column of body b's joint in the full velocity [v_0, omega_0, dtheta] (b >= 1)."""
    return BASE_DOF + b - 1


@jit
def _new_model_ref(
    kind, parent, R_fix, p_fix, joint_type, axis, mass, com, inertia, tip_body, tip_R, tip_p, v_index, aligned
) -> ModelRef:
    """A ModelRef holding the given arrays (compiled and cached, as :func:`_new_data`)."""
    m = structref.new(MODEL_REF_TYPE)
    m.plane_aligned = aligned
    m.kind, m.parent, m.R_fix, m.p_fix, m.mass, m.com = kind, parent, R_fix, p_fix, mass, com
    m.joint_type, m.axis = joint_type, axis
    m.inertia, m.tip_body, m.tip_R, m.tip_p, m.v_index = inertia, tip_body, tip_R, tip_p, v_index
    return m


def model_ref(model: Model) -> ModelRef:
    """The kernels' handle on ``model`` (its arrays shared, not copied)."""
    return _new_model_ref(*model)


def plane_aligned(model: Model) -> bool:
    """Whether ``model`` is planar with every frame keeping the plane's axes: each fixed rotation about z only
    (R_fix = [[P, 0], [0, +-1]]), each revolute axis (0, 0, 1) and each prismatic axis in the plane, in its
    body's frame. Such a robot's kernels run in planar algebra (:mod:`spacectl.model.planar_dynamics`)."""
    if model.kind != PLANAR:
        return False
    R, axis, links = model.R_fix[1:], model.axis[1:], slice(1, None)
    out_of_plane = np.concatenate([R[:, 0:2, 2], R[:, 2, 0:2]], axis=1)
    revolute = model.joint_type[links] != PRISMATIC
    along_z = (axis[:, 0] == 0.0) & (axis[:, 1] == 0.0) & (axis[:, 2] == 1.0)
    return bool(np.all(out_of_plane == 0.0) and np.all(np.where(revolute, along_z, axis[:, 2] == 0.0)))


DATA_FIELDS = (
    "model",
    *("R", "o", "r", "I_w", "axis_w", "omega", "v_c", "S", "I_h", "I_O", "Ic_m", "Ic_h", "Ic_O", "V", "A", "f"),
    *("H_full", "C_full", "H", "C", "L", "ddq", "status"),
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
    r (CoM), I_w = R I R^T, axis_w (the joint axis z_i = R_i axis_i), omega and v_c (Eqs. 10-11). Spatial
    quantities (angular part first) are taken about the base CoM r_0 with inertial axes: S (the joint's
    motion subspace), the body's spatial inertia (mass, I_h = m (r - r_0), I_O = the rotational inertia about
    r_0), the composite inertias Ic_m, Ic_h, Ic_O of the CRBA, and V, A, f (spatial velocity, bias
    acceleration and force) of the RNEA. H_full, C_full on the full velocity [v_0, omega_0, dtheta]; H, C on
    the robot's own (``v_index``); L (Cholesky factor) and ddq (the solution) for the forward dynamics, and
    status[0] (NOT_POSITIVE_DEFINITE once a factorisation failed; 0 otherwise, set back by the caller). The
    integrator's scratch, so that a step allocates nothing: k_q, k_v, k_p (the four RK4 stage rates of q, v
    and the momentum), q_s, v_s (a stage's state), F_net (F - f_D), and the disturbance's base wrench w_B with
    R_B, r_B. ``model`` is the ModelRef of the Model it was made for: a call from Python
    (:mod:`spacectl.model.entry`) passes the Data alone, one pointer for numba to unbox.
    """


structref.define_proxy(Data, DataType, list(DATA_FIELDS))
_NDIM = {"R": 3, "I_w": 3, "I_O": 3, "Ic_O": 3, "Ic_m": 1, "C_full": 1, "C": 1, "ddq": 1, "status": 1}
_NDIM.update(q_s=1, v_s=1, F_net=1, w_B=1, r_B=1)
_INTEGER = ("status",)
_DATA_TYPE = DataType(
    [("model", MODEL_REF_TYPE)]
    + [
        (name, nbtypes.Array(nbtypes.int64 if name in _INTEGER else nbtypes.float64, _NDIM.get(name, 2), "C"))
        for name in DATA_FIELDS[1:]
    ]
)


@jit
def _new_data(
    model, R, o, r, I_w, axis_w, omega, v_c, S, I_h, I_O, Ic_m, Ic_h, Ic_O, V, A, f, H_full, C_full, H, C, L, ddq,
    status, k_q, k_v, k_p, q_s, v_s, F_net, w_B, R_B, r_B,
) -> Data:  # fmt: skip
    """A Data for ``model`` holding the given arrays (compiled and cached: the proxy's own constructor
    compiles anew in every process)."""
    d = structref.new(_DATA_TYPE)
    d.model = model
    d.R, d.o, d.r, d.I_w, d.axis_w, d.omega, d.v_c = R, o, r, I_w, axis_w, omega, v_c
    d.S, d.I_h, d.I_O, d.Ic_m, d.Ic_h, d.Ic_O, d.V, d.A, d.f = S, I_h, I_O, Ic_m, Ic_h, Ic_O, V, A, f
    d.H_full, d.C_full, d.H, d.C, d.L, d.ddq, d.status = H_full, C_full, H, C, L, ddq, status
    d.k_q, d.k_v, d.k_p, d.q_s, d.v_s, d.F_net, d.w_B, d.R_B, d.r_B = k_q, k_v, k_p, q_s, v_s, F_net, w_B, R_B, r_B
    return d


@jit
def failed(data: Data) -> bool:
    """Whether a kernel reported a failure in data.status (a forward dynamics whose H had no Cholesky
    factor): a function, so that the loop reads it the same way compiled and in plain Python."""
    return data.status[0] != 0


def make_data(model: Model, ref: ModelRef | None = None) -> Data:
    """A fresh workspace for ``model`` (allocate once, reuse for every call); ``ref`` its ModelRef if made."""
    return make_workspace(model, ref)[0]


def make_workspace(model: Model, ref: ModelRef | None = None) -> tuple[Data, dict[str, np.ndarray]]:
    """(Data, its arrays by field name): the arrays are the Data's own buffers, so that Python reads a
    kernel's result (``H``, ``C``, ``ddq``) in place. The Data carries ``ref`` (made if not given)."""
    nb, n, nfull = model.n_bodies, model.v_index.shape[0], model.n_full
    shapes = {"R": (nb, 3, 3), "I_w": (nb, 3, 3), "S": (nb, 6), "I_O": (nb, 3, 3), "Ic_m": nb, "Ic_O": (nb, 3, 3)}
    shapes.update(V=(nb, 6), A=(nb, 6), f=(nb, 6), H_full=(nfull, nfull), C_full=nfull)
    shapes.update(H=(n, n), C=n, L=(n, n), ddq=n, status=1)
    nq = n + (0 if model.kind == PLANAR else 1)
    shapes.update(k_q=(4, nq), k_v=(4, n), k_p=(4, 6), q_s=nq, v_s=n, F_net=n, w_B=6, R_B=(3, 3), r_B=3)
    arrays = {
        name: np.zeros(shapes.get(name, (nb, 3)), dtype=np.int64 if name in _INTEGER else np.float64)
        for name in DATA_FIELDS[1:]
    }
    return _new_data(model_ref(model) if ref is None else ref, *arrays.values()), arrays


def velocity_index(kind: int, n_joints: int) -> np.ndarray:
    """Positions of the robot's velocity coordinates inside the full [v_0 (3), omega_0 (3), dtheta] vector."""
    base = [0, 1, 5] if kind == PLANAR else list(range(BASE_DOF))
    return np.array(base + [BASE_DOF + j for j in range(n_joints)], dtype=np.int64)


def pack(description: RobotDescription, overrides: Overrides | None = None) -> Model:
    """The kernels' Model of a robot: the base as body 0, then the arms' links arm after arm in list order, each
    link's parent its arm's link ``parent`` (the base for a link on the mount frame, its mount folded into
    its placement), and one end-effector entry per tip, arm after arm.

    ``overrides`` maps (arm name, 1-based link number) to replacements of ``mass``, ``com`` or ``inertia``:
    the true plant of a scenario with an unknown payload.
    """
    overrides = overrides or {}
    base = description.base
    parent, T_fix, joint_type, axis = [-1], [np.eye(4)], [REVOLUTE], [np.array([0.0, 0.0, 1.0])]
    mass, com, inertia = [base.mass], [np.zeros(3)], [base.inertia]
    tip_body, tip_T = [], []
    for arm in description.arms:
        first = len(parent)  # the body of the arm's link 0
        for i, (link, p) in enumerate(zip(arm.links, arm.parents, strict=True)):
            parent.append(0 if p < 0 else first + p)
            T_fix.append(arm.mount @ link.placement if p < 0 else link.placement)
            joint_type.append(PRISMATIC if link.joint == "prismatic" else REVOLUTE)
            axis.append(link.axis)
            body = link.inertial.replaced(overrides.get((arm.name, i + 1), {}))
            mass.append(body.mass)
            com.append(body.com)
            inertia.append(body.inertia)
        for tip in arm.tips:
            tip_body.append(first + tip.link)
            tip_T.append(tip.pose)
    T_fix, tip_T = np.array(T_fix), np.array(tip_T).reshape(-1, 4, 4)
    kind = PLANAR if description.kind == "planar" else SPATIAL
    model = Model(
        kind=kind,
        parent=np.array(parent, dtype=np.int64),
        R_fix=np.ascontiguousarray(T_fix[:, :3, :3]),
        p_fix=np.ascontiguousarray(T_fix[:, :3, 3]),
        joint_type=np.array(joint_type, dtype=np.int64),
        axis=np.ascontiguousarray(axis, dtype=np.float64),
        mass=np.array(mass, dtype=np.float64),
        com=np.ascontiguousarray(com, dtype=np.float64),
        inertia=np.ascontiguousarray(inertia, dtype=np.float64),
        tip_body=np.array(tip_body, dtype=np.int64),
        tip_R=np.ascontiguousarray(tip_T[:, :3, :3]),
        tip_p=np.ascontiguousarray(tip_T[:, :3, 3]),
        v_index=velocity_index(kind, len(parent) - 1),
    )
    return model._replace(plane_aligned=plane_aligned(model))
