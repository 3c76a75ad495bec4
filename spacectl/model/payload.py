"""Rigid bodies fixed together: a payload held in an end-effector frame, folded into the link the tip is on.

A body is (m, c, I_c): mass, CoM and inertia about the CoM, both in some frame. Expressed in another frame
whose pose (R, p) is given in the new one, c' = R c + p and I_c' = R I_c R^T. Two bodies fixed together are
one body (exactly, for the dynamics of Eqs. 6-23): m = m_1 + m_2, c = (m_1 c_1 + m_2 c_2) / m and
I_c = sum_k I_k + m_k (|d_k|^2 1 - d_k d_k^T), d_k = c_k - c (the parallel-axis theorem).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RigidBody", "combine", "parallel_axis"]


@dataclass(frozen=True)
class RigidBody:
    """Mass (kg), CoM (m) and inertia about the CoM (kg m^2), in one frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def moved(self, R: np.ndarray, p: np.ndarray) -> RigidBody:
        """The same body expressed in the frame in which this body's frame has pose (R, p)."""
        R = np.asarray(R, dtype=float)
        return RigidBody(self.mass, R @ np.asarray(self.com, float) + np.asarray(p, float), R @ self.inertia @ R.T)


def parallel_axis(mass: float, d: np.ndarray) -> np.ndarray:
    """m (|d|^2 1 - d d^T): the inertia of a point mass m at offset d, added when moving the axis by d."""
    d = np.asarray(d, dtype=float)
    return mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


def combine(a: RigidBody, b: RigidBody) -> RigidBody:
    """The one rigid body made of ``a`` and ``b`` fixed together (both in the same frame)."""
    mass = a.mass + b.mass
    com = (a.mass * np.asarray(a.com, float) + b.mass * np.asarray(b.com, float)) / mass
    inertia = (
        np.asarray(a.inertia, float)
        + parallel_axis(a.mass, np.asarray(a.com, float) - com)
        + np.asarray(b.inertia, float)
        + parallel_axis(b.mass, np.asarray(b.com, float) - com)
    )
    return RigidBody(mass, com, inertia)
