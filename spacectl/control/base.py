"""What a controller is: a sampled-data control law with its period delta, parameters and memory.

A controller sees only what a real one would: the measured q and dq at its sampling instants, the reference,
the nominal model (never the plant) and its own memory. A controller type is one file: a config class (its
fields), a law and, if it keeps state, a memory. The law has the signature

    law(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de) -> F

and a type that declares signals (:mod:`spacectl.control.signals`) takes one more argument, ``signals``, and
writes them there. ``params`` is a named tuple generated from the config's fields (:func:`law_parameters`: a
per-DOF gain becomes an array, a matrix gain an n x n array, a choice its code); ``memory`` the type's named
tuple of arrays, updated in place; (model, data) the nominal model and its workspace; delta the sampling
period; e = q_d - q and de = dq_d - dq computed once by the loop (the attitude part of e in the
rotation-vector sense). q and dq are the loop's state, advanced in place by the integrator: a law reads them and
returns a new F (never q or dq itself, and a copy where it keeps one, as the TDE keeps dq_{k-1}). F is held
for one period (zero-order hold). The loop is compiled once per law and process, and cached on disk, when the
law is a numba function; a plain-Python law runs in the same loop source, uncompiled.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Annotated, Any, ClassVar, NamedTuple, get_args

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag

from ..model.robot import Robot
from ..schema.units import unit
from .signals import Signal

__all__ = [
    "Controller",
    "ControllerConfig",
    "ControllerType",
    "FieldError",
    "NoMemory",
    "NonNegativePerDof",
    "PerDof",
    "PerDofOrInertia",
    "PerInertia",
    "PositivePerDof",
    "PositivePerDofOrInertia",
    "SPDMatrix",
    "law_matrix",
    "law_parameters",
    "per_dof",
]


def _finite_list(v: float | list[float]) -> float | list[float]:
    values = v if isinstance(v, list) else [v]
    if not all(np.isfinite(values)):
        raise ValueError("must be finite")
    return v


def _numbers_only(v: Any) -> Any:
    if isinstance(v, dict) and "per_inertia" in v:
        raise ValueError(
            "takes numbers only: {per_inertia: k} is for the gains that are a force per unit of error"
            " (CTC's kp and kd, the TDE-SMC's h_bar)"
        )
    return v


PerDof = Annotated[float | list[float], BeforeValidator(_numbers_only), AfterValidator(_finite_list)]
"""A gain given once for every DOF or as one value per DOF (numbers only)."""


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


def _positive_definite(v: list[list[float]]) -> list[list[float]]:
    """A matrix gain: square, finite, symmetric and positive definite."""
    n = len(v)
    if n == 0 or any(len(row) != n for row in v):
        raise ValueError(f"a matrix must be square: {n} rows of {n} numbers each")
    A = np.array(v, dtype=float)
    if not np.all(np.isfinite(A)):
        raise ValueError("must be finite")
    if (bad := np.argwhere(A != A.T)).size:
        i, j = bad[0]
        raise ValueError(f"a matrix must be symmetric: entry [{i}][{j}] is {A[i, j]}, [{j}][{i}] is {A[j, i]}")
    smallest = float(np.linalg.eigvalsh(A)[0])
    if not smallest > 0.0:
        raise ValueError(f"a matrix must be positive definite: its smallest eigenvalue is {smallest:.6g}")
    return v


class _MatrixGain:
    """The mark, in a gain's annotation, of a gain that may be a matrix (:func:`admits_matrix`)."""


SPDMatrix = Annotated[list[list[float]], AfterValidator(_positive_definite), _MatrixGain]
"""A matrix gain, n rows of n numbers, symmetric positive definite (checked for n against the robot by
:func:`law_matrix`)."""


def _matrix_form(value: Any) -> str:
    """Which form a gain that may be a matrix is written in: a list of lists is a matrix, else numbers."""
    return "matrix" if isinstance(value, list) and any(isinstance(row, list) for row in value) else "numbers"


NonNegativePerDofOrMatrix = Annotated[
    Annotated[NonNegativePerDof, Tag("numbers")] | Annotated[SPDMatrix, Tag("matrix")], Discriminator(_matrix_form)
]
"""A gain once for every DOF, one per DOF (each >= 0: the diagonal of a matrix) or a full symmetric
positive-definite n x n matrix (Lambda of Eq. 29)."""


class PerInertia(BaseModel):
    """A force-level gain relative to the nominal model's inertia at the initial state: K_i = k_i H_ii(q0)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    per_inertia: PositivePerDof = Field(
        description="the factor k, once for every DOF or one per DOF, each > 0: K_i = k_i H_ii(q0)"
    )


def _gain_form(value: Any) -> str:
    """Which form a gain is written in: a mapping is ``{per_inertia: k}``, anything else numbers."""
    return "per_inertia" if isinstance(value, dict | PerInertia) else "numbers"


PerDofOrInertia = Annotated[
    Annotated[PerDof, Tag("numbers")] | Annotated[PerInertia, Tag("per_inertia")], Discriminator(_gain_form)
]
"""A force-level per-DOF gain (a force per unit of error): numbers, or ``{per_inertia: k}``, k times the
diagonal of the nominal H at the initial state (:meth:`ControllerConfig.with_inertia`). Its field states
the factor's unit (``per_dof(..., per_inertia="1/s^2")``)."""
PositivePerDofOrInertia = Annotated[
    Annotated[PositivePerDof, Tag("numbers")] | Annotated[PerInertia, Tag("per_inertia")], Discriminator(_gain_form)
]
"""A :data:`PerDofOrInertia` whose every value is > 0."""


def admits_per_inertia(annotation: Any) -> bool:
    """Whether a field of this type may be given as ``{per_inertia: k}``."""
    return annotation is PerInertia or any(admits_per_inertia(a) for a in get_args(annotation))


def admits_matrix(annotation: Any) -> bool:
    """Whether a field of this type may be given as a matrix (:data:`SPDMatrix`)."""
    return annotation is _MatrixGain or any(admits_matrix(a) for a in get_args(annotation))


class ControllerConfig(BaseModel):
    """Fields every controller has: its type and its sampling period delta (s)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, strict=True)  # as robot_file.Strict

    type: str
    period: float = Field(gt=0.0, allow_inf_nan=False, description="sampling period delta", json_schema_extra=unit("s"))
    description: str = ""

    codes: ClassVar[dict[str, dict[str, int]]] = {}
    """The law's integer code of each choice of a ``Literal`` field, by field name."""

    def law_parameters(self, n: int) -> tuple:
        """The law's named parameters for n DOFs (:func:`law_parameters`); a type checks its settings here."""
        return law_parameters(self, n)

    def inertia_factors(self) -> dict[str, float | list[float]]:
        """The factor k of each gain given as ``{per_inertia: k}``, by its name in the file."""
        fields = type(self).model_fields.items()
        return {
            info.alias or name: value.per_inertia
            for name, info in fields
            if isinstance(value := getattr(self, name), PerInertia)
        }

    def with_inertia(self, h: np.ndarray, dofs: Sequence[str]) -> ControllerConfig:
        """This config with every ``{per_inertia: k}`` gain as numbers, K_i = k_i h_i, where ``h`` is the
        diagonal of the nominal H(q0) over the DOFs ``dofs``; FieldError where that cannot be."""
        h = np.asarray(h, dtype=float)
        numbers = {}
        for key, k in self.inertia_factors().items():
            factors = np.full(h.shape, float(k)) if np.isscalar(k) else np.asarray(k, dtype=float)
            if factors.shape != h.shape:
                given = f"got {factors.size}"
                raise FieldError(key, f"per_inertia needs 1 or {h.size} factors (one per DOF of the robot), {given}")
            if bad := [i for i, x in enumerate(h) if not x > 0.0]:
                what = ", ".join(f"{dofs[i]} ({h[i]:.6g})" for i in bad)
                raise FieldError(
                    key, f"per_inertia scales H_ii(q0), which is not positive for {what}: a massless DOF; give numbers"
                )
            with np.errstate(over="ignore"):  # said below, as a problem of the setting
                gains = factors * h
            if not np.all(np.isfinite(gains)):
                raise FieldError(key, f"per_inertia {k} x H_ii(q0) is not finite")
            numbers[key] = gains.tolist()
        if not numbers:
            return self
        return type(self).model_validate({**self.model_dump(by_alias=True), **numbers})


class FieldError(ValueError):
    """A controller setting that does not fit the robot; ``field`` names it in the config."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


def law_matrix(value: list[list[float]], n: int, name: str) -> np.ndarray:
    """A matrix gain as an n x n array."""
    arr = np.array(value, dtype=float)
    if arr.shape != (n, n):
        raise FieldError(
            name, f"needs a {n} x {n} matrix (a row and a column per DOF of the robot), got {len(value)} rows"
        )
    return arr


def per_dof(value: float | list[float], n: int, name: str) -> np.ndarray:
    """A per-DOF gain as an array of length n."""
    arr = np.full(n, float(value)) if np.isscalar(value) else np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise FieldError(name, f"needs 1 or {n} values (one per DOF of the robot), got {arr.size}")
    return arr


class NoMemory(NamedTuple):
    """The memory of a controller without state."""


CONFIG_ONLY = ("type", "period", "description")
"""Config fields that are not law parameters (the period reaches the law as delta)."""


_PER_DOF = float | list[float]


@cache
def parameters_type(config: type[ControllerConfig]) -> type[tuple]:
    """The named tuple of a config class's law parameters, one field per config field (not CONFIG_ONLY),
    defined in the config's module under ``<Config>Params`` (so that numba's cache can name it)."""
    names = [name for name in config.model_fields if name not in CONFIG_ONLY]
    cls = NamedTuple(f"{config.__name__}Params", [(name, Any) for name in names])
    cls.__module__ = config.__module__
    setattr(sys.modules[config.__module__], cls.__name__, cls)
    return cls


def law_parameters(config: ControllerConfig, n: int) -> tuple:
    """The law's parameters from a config, for a robot of n DOFs: a per-DOF gain as an array of n values,
    a matrix gain (a list of lists) as an n x n array, a choice (a ``Literal`` of names) as its code in
    ``config.codes``, any other list as an array, a number as a float."""
    values = []
    for name, info in type(config).model_fields.items():
        if name in CONFIG_ONLY:
            continue
        value = getattr(config, name)
        if isinstance(value, PerInertia):
            message = "per_inertia needs the nominal H at the initial state: give q0 to build(), or give numbers"
            raise FieldError(info.alias or name, message)
        if name in config.codes:
            values.append(config.codes[name][value])
        elif _matrix_form(value) == "matrix":
            values.append(law_matrix(value, n, info.alias or name))
        elif info.annotation == _PER_DOF or admits_per_inertia(info.annotation) or admits_matrix(info.annotation):
            values.append(per_dof(value, n, info.alias or name))
        elif isinstance(value, list | tuple):
            values.append(np.asarray(value, dtype=float))
        else:
            values.append(float(value))
    return parameters_type(type(config))(*values)


@dataclass(frozen=True)
class Controller:
    """A controller ready to run: its law, named parameters, a memory factory and its period delta."""

    name: str
    type: str
    period: float
    law: Callable[..., np.ndarray]
    params: tuple
    memory: Callable[[], tuple] = NoMemory
    config: dict[str, Any] = field(default_factory=dict)
    per_inertia: dict[str, float | list[float]] = field(default_factory=dict)
    """The factor k of each gain given as ``{per_inertia: k}`` (``config`` holds its numbers, k H_ii(q0))."""
    signals: tuple[Signal, ...] = ()
    """What the law writes beside F (its type's declaration): the law then takes the ``signals`` argument."""

    def new_memory(self) -> tuple:
        """Fresh memory: the controller's state before its first sample."""
        return self.memory()


@dataclass(frozen=True)
class ControllerType:
    """A registry entry: the type name, its config model, its law and, if it keeps state, its memory
    (``memory(n)``: a named tuple of arrays for n DOFs, zeros) and the signals its law writes (then its law
    takes ``signals`` after ``de``: :mod:`spacectl.control.signals`)."""

    name: str
    config: type[ControllerConfig]
    law: Callable[..., np.ndarray]
    summary: str = ""
    memory: Callable[[int], tuple] | None = None
    signals: tuple[Signal, ...] = ()

    def __post_init__(self) -> None:
        names = [s.name for s in self.signals]
        if len(set(names)) != len(names):
            raise ValueError(f"controller type {self.name!r} declares a signal twice: {', '.join(names)}")

    def build(self, name: str, config: ControllerConfig, robot: Robot, q0: np.ndarray | None = None) -> Controller:
        """The controller ``name`` of this type for a nominal robot (FieldError if a setting does not fit);
        a gain given ``{per_inertia: k}`` becomes k H_ii(q0), H the nominal robot's at ``q0``."""
        factors = config.inertia_factors()
        if factors and q0 is not None:
            config = config.with_inertia(np.diag(robot.mass_matrix(q0)), robot.dof_names)
        params = config.law_parameters(robot.nv)
        memory = NoMemory if self.memory is None else (lambda: self.memory(robot.nv))
        settings = config.model_dump(by_alias=True)
        return Controller(name, self.name, config.period, self.law, params, memory, settings, factors, self.signals)
