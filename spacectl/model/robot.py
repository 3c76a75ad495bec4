"""Robot: a base with N arms (kinematic trees), its coordinates and its dynamics (the public face of the kernels).

DOF names: ``base_x, base_y, base_yaw`` (planar) or ``base_x, base_y, base_z, base_rx, base_ry, base_rz``
(spatial), then the joints' names (``<arm>_j<i>`` unless a link names its joint), arm after arm; end
effectors (tips) are named too, a sole tip after its arm. Coordinates q = [r_0, yaw | quaternion
[x, y, z, w], theta]; velocity dq = [v_0, omega_0, dtheta], inertial, at the base CoM; forces F = [F_B, tau]:
the force at the base CoM and the moment about it, inertial, then the joint forces (a torque for a revolute
joint, a force for a prismatic one). A Robot is built from a
:class:`~spacectl.model.description.RobotDescription`, whatever file that came from
(:func:`spacectl.load_robot` reads a robot file).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import dynamics, kinematics
from .coordinates import PLANAR_BASE, SPATIAL_BASE
from .description import Overrides, RobotDescription
from .entry import entry_for
from .numba_compat import resolved
from .payload import RigidBody, combine
from .tree import NOT_POSITIVE_DEFINITE, PLANAR, Data, Model, ModelRef, make_workspace, model_ref, pack

__all__ = ["Kinematics", "NotPositiveDefiniteError", "Robot"]


class NotPositiveDefiniteError(ValueError):
    """The mass matrix H has no Cholesky factor at the given configuration (a body's inertia not physical)."""


@dataclass(frozen=True)
class Kinematics:
    """Poses of every body and end effector at one configuration, inertial frame.

    Body 0 is the base; body b >= 1 is link b of the arms in DOF order; ``joint_positions`` are the P_i and
    ``joint_axes`` the z_i of Table 1, ``coms`` the r_i; tips in ``tip_names`` order.
    """

    body_rotations: np.ndarray
    body_origins: np.ndarray
    coms: np.ndarray
    body_axes: np.ndarray
    tip_rotations: np.ndarray
    tip_positions: np.ndarray
    tip_names: tuple[str, ...]

    @property
    def joint_positions(self) -> np.ndarray:
        return self.body_origins[1:]

    @property
    def joint_axes(self) -> np.ndarray:
        """The joints' unit axes z_i (turned about if revolute, slid along if prismatic)."""
        return self.body_axes[1:]

    def tip(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(R_E, P_E) of an end effector (a sole tip is named after its arm)."""
        k = _tip_index(self.tip_names, name)
        return self.tip_rotations[k], self.tip_positions[k]

    def tip_attitude(self, name: str) -> float:
        """Planar end-effector attitude angle (rad, absolute), the theta_T of Section 4."""
        R, _ = self.tip(name)
        return float(np.arctan2(R[1, 0], R[0, 0]))


def _tip_index(tip_names: tuple[str, ...], name: str) -> int:
    try:
        return tip_names.index(name)
    except ValueError:
        raise KeyError(f"no tip {name!r} (tips: {', '.join(tip_names)})") from None


_FLOAT64 = np.dtype(np.float64)
_UNPICKLED = ("_local", "_entries", "_void_entries", "kernel_model")
_contiguous = np.ascontiguousarray  # bound once: the per-call cost of H is counted in hundreds of ns


def _f64(x, n: int) -> np.ndarray:
    """x as the contiguous float64 vector of length n the compiled kernels are typed for (x itself if it is
    one). The length is checked here because the kernels do not check bounds."""
    a = _contiguous(x, _FLOAT64)
    if a.ndim != 1 or len(a) != n:
        raise ValueError(f"expected a vector of length {n}, got an array of shape {a.shape}")
    return a


class Robot:
    """A base with N arms. Immutable; ``with_links`` gives a modified copy (a payload, say).

    Its methods call the compiled kernels on ``model`` and a per-thread :class:`~spacectl.model.tree.Data`.
    """

    def __init__(self, description: RobotDescription, overrides: Overrides | None = None):
        self.description = description
        self.overrides = dict(overrides or {})
        self.model: Model = pack(description, self.overrides)
        m = self.model
        self._local = threading.local()
        self._entries: dict[Callable, Callable] = {}  # the resolved entries returning the kernel's result
        self._void_entries: dict[Callable, Callable] = {}  # those of kernels writing it into the Data
        self.name = description.name
        self.kind = description.kind
        self.arm_names: tuple[str, ...] = description.arm_names
        self.tip_names: tuple[str, ...] = description.tip_names
        self.n_base = m.n_base
        self.n_joints = m.n_joints
        self.nv = self.n_base + self.n_joints
        self.nq = self.nv + (0 if m.kind == PLANAR else 1)

    # -- coordinates ------------------------------------------------------------------------------------
    @cached_property
    def dof_names(self) -> tuple[str, ...]:
        base = PLANAR_BASE if self.model.kind == PLANAR else SPATIAL_BASE
        return (*base, *self.description.joint_names)

    @cached_property
    def joint_types(self) -> tuple[str, ...]:
        """Each joint's type (``revolute`` or ``prismatic``), in DOF order after the base's."""
        return tuple(link.joint for arm in self.description.arms for link in arm.links)

    def tip_link(self, name: str) -> tuple[str, int]:
        """(arm name, 1-based link number) of the link a tip is fixed to, as :meth:`with_links` keys it."""
        for arm in self.description.arms:
            for tip in arm.tips:
                if tip.name == name:
                    return arm.name, tip.link + 1
        raise KeyError(f"robot {self.name!r} has no tip {name!r} (tips: {', '.join(self.tip_names)})")

    def tip_dofs(self, name: str) -> np.ndarray:
        """The velocity indices of the joints on the path from the base to a tip, in DOF order (add nq - nv
        for the configuration vector)."""
        k = _tip_index(self.tip_names, name)
        b, out = int(self.model.tip_body[k]), []
        while b > 0:
            out.append(self.n_base + b - 1)
            b = int(self.model.parent[b])
        return np.array(sorted(out), dtype=np.int64)

    def arm_dofs(self, arm: str) -> slice:
        """Where an arm's joints sit in the velocity vector (add nq - nv for the configuration vector)."""
        start = self.n_base
        for spec in self.description.arms:
            if spec.name == arm:
                return slice(start, start + len(spec.links))
            start += len(spec.links)
        raise KeyError(f"robot {self.name!r} has no arm {arm!r} (arms: {', '.join(self.arm_names)})")

    def configuration(self, base_position, base_attitude, joints: dict[str, np.ndarray]) -> np.ndarray:
        """q from a base position, a yaw (planar, rad) or quaternion [x, y, z, w] (spatial), joint angles."""
        att = np.atleast_1d(np.asarray(base_attitude, dtype=float))
        if self.model.kind == PLANAR:
            base = [*np.asarray(base_position, float)[:2], float(att[0])]
        else:
            base = [*np.asarray(base_position, float)[:3], *(att / np.linalg.norm(att))]
        theta = [np.asarray(joints[arm], dtype=float) for arm in self.arm_names]
        return np.concatenate([np.asarray(base, float), *theta])

    def __getstate__(self) -> dict:
        """Pickled without its per-thread workspaces, kernel model and resolved entry points (made again on
        use)."""
        return {k: v for k, v in self.__dict__.items() if k not in _UNPICKLED}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _local=threading.local(), _entries={}, _void_entries={})

    # -- calling the kernels ----------------------------------------------------------------------------
    @cached_property
    def kernel_model(self) -> ModelRef:
        """:attr:`model` as the kernels take it, ``kernel(robot.kernel_model, robot.data, ...)``."""
        return model_ref(self.model)

    @property
    def data(self) -> Data:
        """This thread's workspace for :attr:`model` (the kernels write into it)."""
        return self._workspace()[0]

    def _workspace(self) -> tuple[Data, dict[str, np.ndarray]]:
        try:
            return self._local.workspace
        except AttributeError:
            workspace = self._local.workspace = make_workspace(self.model, self.kernel_model)
            return workspace

    def _entry(self, kernel: Callable, result: bool, data: Data, args: tuple) -> Callable:
        """The kernel's compiled entry (:func:`spacectl.model.entry.entry_for`), its overload for these types
        resolved (compiled or loaded from the cache) at the first call
        (:func:`spacectl.model.numba_compat.resolved`): numba's per-call type dispatch costs more than H for 9
        DOF."""
        entries = self._entries if result else self._void_entries
        compiled = entries.get(kernel)
        if compiled is None:
            entry = entry_for(kernel, result=result)
            entry(data, args)  # compiles, or loads from the cache
            compiled = entries[kernel] = resolved(entry, data, args)
        return compiled

    def _call(self, kernel: Callable, *args):
        """kernel(model, data, *args) on this thread's workspace, its result as the kernel returns it."""
        data = self._workspace()[0]
        return self._entry(kernel, True, data, args)(data, args)

    def _into(self, field: str, kernel: Callable, *args) -> np.ndarray:
        """kernel(model, data, *args) on this thread's workspace, for a kernel that writes its result into a
        field of the Data: a copy of that field (the caller's own array, not the workspace's), made by
        Python, which is cheaper than boxing an array returned by compiled code. The one path of H, C and
        ddq, kept lean (the Python around the kernel is what Pinocchio's crba is compared on)."""
        try:
            data, arrays = self._local.workspace
        except AttributeError:
            data, arrays = self._workspace()
        compiled = self._void_entries.get(kernel) or self._entry(kernel, False, data, args)
        compiled(data, args)
        return arrays[field].copy()

    # -- dynamics (Eqs. 4-23) -------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """H(q), Eqs. 6-9, by the composite-rigid-body algorithm (:func:`spacectl.model.dynamics.crba`)."""
        return self._into("H", dynamics.mass_matrix, _f64(q, self.nq))

    def bias_forces(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, dq), Eqs. 10-23, by the recursive Newton-Euler algorithm (:func:`spacectl.model.dynamics.rnea_bias`)."""
        return self._into("C", dynamics.bias_forces, _f64(q, self.nq), _f64(dq, self.nv))

    def forward_dynamics(
        self, q: np.ndarray, dq: np.ndarray, F: np.ndarray, f_ext: np.ndarray | None = None
    ) -> np.ndarray:
        """ddq solving H ddq = F - C - f_ext (Eq. 28 with f_ext = f_D); raises
        :class:`NotPositiveDefiniteError` if H(q) is not positive definite."""
        F = _f64(F, self.nv)
        if f_ext is not None:
            F = F - _f64(f_ext, self.nv)
        status = self._workspace()[1]["status"]
        status[0] = 0
        ddq = self._into("ddq", dynamics.forward_dynamics, _f64(q, self.nq), _f64(dq, self.nv), F)
        if status[0] == NOT_POSITIVE_DEFINITE:
            raise NotPositiveDefiniteError(f"robot {self.name!r}: the mass matrix is not positive definite at q = {q}")
        return ddq

    def momentum(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """[P, L]: linear momentum and angular momentum about the inertial origin."""
        return self._call(dynamics.momentum, _f64(q, self.nq), _f64(dq, self.nv))

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """T of Eq. 1."""
        return self._call(dynamics.kinetic_energy, _f64(q, self.nq), _f64(dq, self.nv))

    # -- kinematics -----------------------------------------------------------------------------------
    def forward_kinematics(self, q: np.ndarray) -> Kinematics:
        R, o, r, z, Rt, pt = self._call(kinematics.forward_kinematics, _f64(q, self.nq))
        return Kinematics(R.copy(), o.copy(), r.copy(), z.copy(), Rt, pt, self.tip_names)

    def jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J_T (nb, 3, nv) of every CoM and J_R (nb, 3, nv) of every body (Eq. 9c-d with the base columns)."""
        return self._call(kinematics.body_jacobians, _f64(q, self.nq))

    def tip_jacobian(self, q: np.ndarray, name: str) -> np.ndarray:
        """The 6 x nv Jacobian [J_T; J_R] of an end-effector point (Eq. 9c-d): the columns of joints off the
        path to the tip (:meth:`tip_dofs`, a sibling branch's) are zero."""
        return self._call(kinematics.tip_jacobian, _f64(q, self.nq), _tip_index(self.tip_names, name))

    # -- variants -------------------------------------------------------------------------------------
    def with_links(self, overrides: Overrides) -> Robot:
        """A copy whose links (arm, 1-based number) take new mass / com / inertia: the true plant."""
        for arm, i in overrides:
            if arm not in self.arm_names or not 1 <= i <= len(self.description.arm(arm).links):
                raise KeyError(f"robot {self.name!r} has no link {arm}.{i}")
        return Robot(self.description, {**self.overrides, **overrides})

    def with_payloads(self, payloads: dict[str, RigidBody]) -> Robot:
        """A copy with a rigid body fixed to each named end effector's frame (CoM and inertia given in that
        frame; a sole tip is named after its arm), folded exactly into the link the tip is fixed to
        (:func:`spacectl.model.payload.combine`; two payloads on one link both)."""
        m, bodies = self.model, {}
        for name, payload in payloads.items():
            k = _tip_index(self.tip_names, name)
            key, b = self.tip_link(name), m.tip_body[k]
            link = bodies.get(key) or RigidBody(m.mass[b], m.com[b], m.inertia[b])
            bodies[key] = combine(link, payload.moved(m.tip_R[k], m.tip_p[k]))
        links = {key: {"mass": b.mass, "com": b.com.tolist(), "inertia": b.inertia} for key, b in bodies.items()}
        return self.with_links(links) if links else self

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, {self.kind}, arms={list(self.arm_names)}, nv={self.nv})"
