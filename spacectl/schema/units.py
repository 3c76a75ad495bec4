"""The unit of every file field that has one, written once on the field (``json_schema_extra``), read by
``spacectl list``, the JSON Schemas (``"unit"``), the report and its plots through :func:`field_unit`.

A field's unit is one symbol (``unit("s")``), or, for a value that acts on DOFs, a pair (``per_dof("N/m",
"N m/rad")``): the first for a DOF that is a length (the base's translations), the second for a rotation
(the base's attitude, the joints), as :func:`spacectl.model.coordinates.dof_units` tells them apart. A
force-level gain that may be given relative to the inertia (``kp: {per_inertia: 400}``, K_i = k H_ii(q0))
states the factor's unit too (``per_dof("N/m", "N m/rad", per_inertia="1/s^2")``), one symbol for every
DOF (N/m per kg and N m/rad per kg m^2 are both 1/s^2), read by :func:`factor_unit`.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ..model.coordinates import dof_units

__all__ = ["factor_unit", "field_unit", "info_unit", "per_dof", "unit"]


def unit(symbol: str) -> dict[str, Any]:
    """The ``json_schema_extra`` of a field in ``symbol`` (SI, ``s^-1`` style: "kg m^2", "rad/s")."""
    return {"unit": symbol}


def per_dof(linear: str, rotational: str, per_inertia: str | None = None) -> dict[str, Any]:
    """The ``json_schema_extra`` of a field that acts on DOFs: ``linear`` on a length DOF, ``rotational`` on a
    rotation (a gain K_P: "N/m", "N m/rad"); ``per_inertia``: the unit of the factor k of a gain given as
    ``{per_inertia: k}`` (K_P: "1/s^2")."""
    extra: dict[str, Any] = {"unit": {"linear": linear, "rotational": rotational}}
    if per_inertia is not None:
        extra["per_inertia_unit"] = per_inertia
    return extra


def factor_unit(info: FieldInfo) -> str | None:
    """The unit of the factor k of a gain given as ``{per_inertia: k}``, None for a field that states none."""
    extra = info.json_schema_extra
    return extra.get("per_inertia_unit") if isinstance(extra, dict) else None


def field_unit(model: type[BaseModel], name: str, dof: str | None = None) -> str | None:
    """The unit of field ``name`` (its Python name or YAML alias) of ``model``, None for a field without one.

    A per-DOF field's unit is that of ``dof`` (a DOF name: ``base_x``, ``arm1_j2``) when given, else both,
    as ``"N/m | N m/rad"`` (length | rotation).
    """
    info = model.model_fields.get(name)
    if info is None:
        info = next((i for i in model.model_fields.values() if i.alias == name), None)
    if info is None:
        raise KeyError(f"{model.__name__} has no field {name!r}")
    return info_unit(info, dof)


def info_unit(info: FieldInfo, dof: str | None = None, both: str = " | ") -> str | None:
    """The unit a field's metadata states (see :func:`field_unit`), None for a field without one; a per-DOF
    unit without ``dof`` is both, joined by ``both``."""
    extra = info.json_schema_extra
    found = extra.get("unit") if isinstance(extra, dict) else None
    if found is None or isinstance(found, str):
        return found
    if dof is None:
        return f"{found['linear']}{both}{found['rotational']}"
    return found["linear"] if dof_units(dof)[0] == "m" else found["rotational"]
