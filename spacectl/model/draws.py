"""Models of one structure whose inertial parameters differ: each body's mass, CoM and inertia drawn around
the nominal ones, as a payload Monte Carlo varies them; what the batched dynamics kernels
(:mod:`spacectl.model.batch_dynamics`) take K of, for their tests and their benchmark."""

from __future__ import annotations

import numpy as np

from .tree import Model

__all__ = ["drawn"]


def drawn(
    model: Model, rng: np.random.Generator, *, mass: float = 0.2, com: float = 0.01, inertia: float = 0.2
) -> Model:
    """``model`` with every body's mass m_b scaled by a factor drawn from U(1 - ``mass``, 1 + ``mass``), its CoM
    c_b moved by N(0, ``com``^2) on each axis (m, body frame) and its inertia I_b scaled by a factor from
    U(1 - ``inertia``, 1 + ``inertia``) (a positive factor keeps it symmetric positive definite); drawn in
    that order from ``rng``. The structure (tree, joints, placements) is the model's."""
    nb = model.n_bodies
    return model._replace(
        mass=model.mass * rng.uniform(1.0 - mass, 1.0 + mass, nb),
        com=model.com + rng.normal(scale=com, size=(nb, 3)),
        inertia=model.inertia * rng.uniform(1.0 - inertia, 1.0 + inertia, (nb, 1, 1)),
    )
