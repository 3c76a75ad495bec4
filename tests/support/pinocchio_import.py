"""Pinocchio's dynamics of a URDF file in the coordinates of the robot spacectl imports from it, joints matched by
name: the oracle of tests/test_urdf_import.py.

Pinocchio, ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``: the free flyer moves the root link's
frame, q_p = [p_r, quat, joints...], v_p = [R^T v_r, R^T w0, ...], the twist of the root frame in the root frame
(Pinocchio's local convention). spacectl's base frame has the root frame's orientation R, at the base CoM,
offset c (in the root frame) from the root frame's origin: p_r = p0 - R c and v_r = v0 - w0 x (R c), so
v_p = [R^T v0 + [c]x R^T w0, R^T w0, P dtheta] = J v (P: spacectl's DOF order to Pinocchio's by joint name).
Jdot v = [-R^T (w0 x v0), 0, 0] as for c = 0 (c is constant in the body). A continuous joint's q_p is
(cos theta, sin theta). H = J^T H_p J, C = J^T (C_p + H_p Jdot v), tau_p = J^-T F (see pinocchio_frames.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from spacectl.model.robot import Robot
from spacectl.model.spatial import quat_to_rot

from .conventions import to_pinocchio
from .pinocchio_frames import pin_mass_matrix


class PinImport:
    """A Pinocchio model of a URDF file and the map from the imported robot's coordinates to its own."""

    def __init__(self, path: Path, robot: Robot, com: np.ndarray, lock: tuple[str, ...] = (), rename=None):
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        if lock:
            ids = [model.getJointId(name) for name in lock]
            model = pin.buildReducedModel(model, ids, pin.neutral(model))
        model.gravity.setZero()
        self.model, self.data, self.robot = model, model.createData(), robot
        self.com = np.asarray(com, float)
        rename = rename or (lambda name: name)
        names = {rename(model.names[j]): j for j in range(2, model.njoints)}
        nb = robot.n_base
        assert model.nv == robot.nv and sorted(names) == sorted(robot.dof_names[nb:])
        self.P = np.zeros((model.nv, robot.nv))
        self.P[:6, :6] = np.eye(6)
        self.joints = []  # (spacectl velocity index, Pinocchio q index, nq)
        for i, name in enumerate(robot.dof_names[nb:], start=nb):
            joint = model.joints[names[name]]
            self.P[joint.idx_v, i] = 1.0
            self.joints.append((i, joint.idx_q, joint.nq))

    def q(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration of spacectl's q (spatial base)."""
        R = quat_to_rot(*q[3:7])
        out = pin.neutral(self.model)
        out[:3] = q[:3] - R @ self.com
        out[3:7] = q[3:7] / np.linalg.norm(q[3:7])
        for i, iq, nq in self.joints:
            theta = q[i + 1]  # spacectl's q has one more base coordinate (the quaternion) than its v
            out[iq : iq + nq] = [np.cos(theta), np.sin(theta)] if nq == 2 else [theta]
        return out

    def J(self, q: np.ndarray) -> np.ndarray:
        """v_p = J v: conventions.to_pinocchio's T at the base CoM offset, in Pinocchio's DOF order."""
        return self.P @ to_pinocchio(q, np.zeros(self.robot.nv), self.com)[2]

    def jdot_v(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return to_pinocchio(q, dq, self.com)[3]

    def h_c(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's H and C in spacectl's coordinates."""
        J, qp = self.J(q), self.q(q)
        Hp = pin_mass_matrix(self.model, self.data, qp)
        Cp = pin.rnea(self.model, self.data, qp, J @ dq, np.zeros(self.model.nv))
        return J.T @ Hp @ J, J.T @ (Cp + Hp @ self.jdot_v(q, dq))

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, F: np.ndarray) -> np.ndarray:
        J, qp = self.J(q), self.q(q)
        a_p = pin.aba(self.model, self.data, qp, J @ dq, np.linalg.solve(J.T, F))
        return np.linalg.solve(J, a_p - self.jdot_v(q, dq))
