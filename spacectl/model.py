"""The multibody tree packed into a few flat arrays, the form the compiled kernels read.

Body 0 is the base; bodies 1..n_A are the arm links, arm after arm, so that link body b carries joint b-1
of the joint vector theta. Each row of ``body`` holds, for body b:

    R_fix (9, row major), p_fix (3)  the fixed transform from the parent frame to body b's frame before
                                      its joint turns (identity for the base); for an arm's first link the
                                      parent frame is the base frame and the mount is folded in
    m (1), c (3), I (9)               mass, CoM in the body frame, inertia about the CoM in the body frame

``arms[k] = (first body, link count)``; ``tips[k]`` is the fixed transform (R 9, p 3) from arm k's last link
frame to its end-effector frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .robot_file import RobotFile
from .spatial import rot_rpy

__all__ = ["BODY_COLS", "PLANAR", "SPATIAL", "Model", "dh_transform", "pack"]

PLANAR = 0
SPATIAL = 1

R_FIX = 0  # 9 entries
P_FIX = 9  # 3 entries
MASS = 12
COM = 13  # 3 entries
INERTIA = 16  # 9 entries
BODY_COLS = 25

TIP_R = 0
TIP_P = 9
TIP_COLS = 12


@dataclass(frozen=True)
class Model:
    """Immutable arrays of a robot; ``kind`` is PLANAR or SPATIAL."""

    kind: int
    arms: np.ndarray  # (N, 2) int64
    body: np.ndarray  # (1 + n_A, BODY_COLS) float64
    tips: np.ndarray  # (N, TIP_COLS) float64

    @property
    def n_joints(self) -> int:
        return self.body.shape[0] - 1

    @property
    def n_base(self) -> int:
        """Number of base velocity coordinates: 3 (x, y, yaw) planar, 6 spatial."""
        return 3 if self.kind == PLANAR else 6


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


def _row(T: np.ndarray, mass: float, com, inertia: np.ndarray) -> np.ndarray:
    row = np.zeros(BODY_COLS)
    row[R_FIX : R_FIX + 9] = T[:3, :3].ravel()
    row[P_FIX : P_FIX + 3] = T[:3, 3]
    row[MASS] = mass
    row[COM : COM + 3] = com
    row[INERTIA : INERTIA + 9] = inertia.ravel()
    return row


def pack(spec: RobotFile, overrides: dict[tuple[str, int], dict] | None = None) -> Model:
    """Pack a robot file into a Model.

    ``overrides`` maps (arm name, 1-based link number) to replacements of ``mass``, ``com`` (3-vector) or
    ``inertia`` (3x3 matrix): the true plant of a scenario with an unknown payload.
    """
    overrides = overrides or {}
    rows = [_row(np.eye(4), spec.base.mass, [0.0, 0.0, 0.0], spec.base.inertia.matrix())]
    arms, tips = [], []
    for arm_name, arm in spec.arms.items():
        mount = np.eye(4)
        mount[:3, :3] = rot_rpy(*np.radians(arm.mount.rpy_deg))
        mount[:3, 3] = arm.mount.position
        arms.append((len(rows), len(arm.links)))
        for i, link in enumerate(arm.links, start=1):
            T = dh_transform(math.radians(link.alpha_deg), link.a, link.d, math.radians(link.offset_deg))
            if i == 1:
                T = mount @ T
            o = overrides.get((arm_name, i), {})
            mass = o.get("mass", link.mass)
            com = o.get("com", link.com)
            inertia = np.asarray(o.get("inertia", link.inertia.matrix()), dtype=float)
            rows.append(_row(T, mass, com, inertia))
        tip = arm.tip
        Tt = dh_transform(math.radians(tip.alpha_deg), tip.a, tip.d, math.radians(tip.offset_deg))
        tips.append(np.concatenate([Tt[:3, :3].ravel(), Tt[:3, 3]]))
    kind = PLANAR if spec.base.kind == "planar" else SPATIAL
    return Model(
        kind=kind,
        arms=np.array(arms, dtype=np.int64),
        body=np.ascontiguousarray(rows, dtype=np.float64),
        tips=np.ascontiguousarray(tips, dtype=np.float64),
    )
