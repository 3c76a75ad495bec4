"""What a controller is: a sampled-data control law with its period delta, parameters and memory.

A controller sees only what a real one would: the measured q and dq at its sampling instants, the reference,
the nominal model (never the plant) and its own memory. Its law has the signature

    law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, kind, arms, body) -> F

with (kind, arms, body) the packed nominal model; F is held for one period (zero-order hold). Built-in laws
are compiled and dispatched by ``law_id``; a third-party law (law_id = -1) may be a numba function or
plain Python.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from ..robot import Robot

__all__ = [
    "Controller",
    "ControllerConfig",
    "ControllerType",
    "FieldError",
    "NonNegativePerDof",
    "PerDof",
    "PositivePerDof",
    "per_dof",
]


def _finite_list(v: float | list[float]) -> float | list[float]:
    values = v if isinstance(v, list) else [v]
    if not all(np.isfinite(values)):
        raise ValueError("must be finite")
    return v


PerDof = Annotated[float | list[float], AfterValidator(_finite_list)]
"""A gain given once for every DOF or as one value per DOF."""


def _bounded(bound: str) -> Callable[[float | list[float]], float | list[float]]:
    """A check that every value of a per-DOF gain is ``> 0`` (bound "gt") or ``>= 0`` (bound "ge")."""

    def check(v: float | list[float]) -> float | list[float]:
        values = v if isinstance(v, list) else [v]
        bad = [(i, x) for i, x in enumerate(values) if (x <= 0.0 if bound == "gt" else x < 0.0)]
        if bad:
            i, x = bad[0]
            where = f" (entry {i} is {x})" if isinstance(v, list) else f" (got {x})"
            raise ValueError(f"must be {'greater than 0' if bound == 'gt' else 'at least 0'}{where}")
        return v

    return check


PositivePerDof = Annotated[PerDof, AfterValidator(_bounded("gt"))]
"""A per-DOF gain whose every value is > 0."""
NonNegativePerDof = Annotated[PerDof, AfterValidator(_bounded("ge"))]
"""A per-DOF gain whose every value is >= 0."""


class ControllerConfig(BaseModel):
    """Fields every controller has: its type and its sampling period delta (s)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, strict=True)  # as robot_file.Strict

    type: str
    period: float = Field(gt=0.0, allow_inf_nan=False, description="sampling period delta (s)")
    description: str = ""


class FieldError(ValueError):
    """A controller setting that does not fit the robot; ``field`` names it in the config."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


def per_dof(value: float | list[float], n: int, name: str) -> np.ndarray:
    """A per-DOF gain as an array of length n."""
    arr = np.full(n, float(value)) if np.isscalar(value) else np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise FieldError(name, f"needs 1 or {n} values (one per DOF of the robot), got {arr.size}")
    return arr


@dataclass(frozen=True)
class Controller:
    """A controller ready to run: law, packed parameters, memory size and period delta."""

    name: str
    type: str
    period: float
    law_id: int
    params: np.ndarray
    memory_size: int
    law: Callable[..., np.ndarray] | None = None
    config: dict[str, Any] = field(default_factory=dict)

    def new_memory(self) -> np.ndarray:
        """Fresh memory, zeros: the controller's state before its first sample."""
        return np.zeros(self.memory_size)


@dataclass(frozen=True)
class ControllerType:
    """A registry entry: the type name, its config model and how to build it for a nominal robot."""

    name: str
    config: type[ControllerConfig]
    build: Callable[[str, ControllerConfig, Robot], Controller]
    summary: str = ""
