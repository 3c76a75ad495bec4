"""``spacectl list``'s catalog: every section of a scenario file with its fields (type and bounds, default,
unit, description), down to the robot inline and each disturbance's terms, then the controller types (from
the registry) with theirs, then the per-DOF indicators of every run's ``metrics.json`` with their units.
Units come from the fields themselves (:func:`spacectl.schema.units.field_unit`)."""

from __future__ import annotations

import json
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ..control import controller_types
from ..schema.scenario import ScenarioFile
from ..schema.units import factor_unit, field_unit
from ..sim.metrics import INDICATORS

__all__ = ["catalog_lines", "section_paths"]

_KEY_NAMES = {"links": "<arm>.<link>", "payload": "<arm>", "goals": "<tip>", "arms": "<arm>"}
"""What a mapping's keys are, by the mapping's field name (others: ``<name>``)."""

_ELSEWHERE = {"controllers": "the fields of its type: see the controller types below"}
"""Sections whose fields are not the schema's own (a controller's are its type's)."""


def catalog_lines() -> list[str]:
    lines = ["Scenario file sections (spacectl schema scenario gives the same as JSON Schema):"]
    lines += _section_lines(ScenarioFile, "")
    lines += ["", "Controller types (controllers.<name>.type):"]
    for name, ctype in controller_types().items():
        lines += ["", f"{name}: {ctype.summary}" if ctype.summary else name]
        lines += _table([_field_row(ctype.config, field) for field in ctype.config.model_fields])
        if ctype.signals:
            lines += ["  signals (time series sig.<name>.<dof>; compare --metric sig.<name>):"]
            lines += [f"    {sig.name} [{_signal_unit(sig.unit)}]: {sig.description}" for sig in ctype.signals]
    lines += ["", "float | list[float]: one value for every DOF, or one value per DOF of the robot.", _MATRIX_NOTE]
    lines += [_PER_INERTIA_NOTE]
    lines += [_UNITS_NOTE]
    lines += ["", "Indicators of every run (metrics.json, per DOF; spacectl compare --metric <name>):"]
    lines += _indicator_lines()
    return lines


def _indicator_lines() -> list[str]:
    """Each indicator's name, unit (on a length DOF | on a rotation) and what it is."""
    rows = []
    for ind in INDICATORS:
        linear, rotational = ind.unit(True), ind.unit(False)
        unit = linear if linear == rotational else f"{linear} | {rotational}"
        rows.append([ind.name, unit, ind.title + (" (runs that record F_cmd)" if ind.optional else "")])
    widths = [max(len(r[i]) for r in rows) for i in range(2)]
    lines = [f"  {r[0].ljust(widths[0])}  {r[1].ljust(widths[1])}  {r[2]}" for r in rows]
    lines.append(
        "  chattering_hz and settled_after: the scenario's indicators section (above); saturated_time: |F_i| >="
        " actuators.f_max, 0 s without it. spacectl.sim.metrics says exactly how each is computed."
    )
    return lines


def _signal_unit(unit: str | tuple[str, str]) -> str:
    return unit if isinstance(unit, str) else " | ".join(unit)


_MATRIX_NOTE = (
    "list[list[float]]: a matrix gain, n rows of n numbers (n the robot's DOFs), symmetric positive definite."
)

_PER_INERTIA_NOTE = (
    "PerInertia: {per_inertia: k}, a force-level gain relative to the inertia, K_i = k_i H_ii(q0) (k: one factor"
    " or one per DOF, each > 0; H the controllers' model at the initial state; k's unit after 'per_inertia:')."
)


_UNITS_NOTE = (
    "Units: SI; a | b: a on a DOF that is a length (the base's x, y, z, a prismatic joint), b on a rotation (the "
    "base's attitude, a revolute joint)."
)


def section_paths(model: type[BaseModel] = ScenarioFile, prefix: str = "") -> list[str]:
    """The path of every section under ``model`` as ``list`` names them (``initial.base``,
    ``disturbances[].sines[]``, ``controllers.<name>``), each once, in the order listed."""
    return [path for path, _, _ in _sections(model, prefix, {})]


def _sections(
    model: type[BaseModel], prefix: str, seen: dict[type[BaseModel], str]
) -> list[tuple[str, type[BaseModel] | None, str]]:
    """(path, model or None, what the section is when not listed again) of every section under ``model``,
    depth first; a model met before is named (``the fields of robot.base.inertia``), not repeated."""
    seen[model] = prefix
    found: list[tuple[str, type[BaseModel] | None, str]] = []
    for name, info in model.model_fields.items():
        yaml_name = info.alias or name
        nested = _model_in(info.annotation)
        origin = get_origin(_unwrapped(info.annotation))
        key = _KEY_NAMES.get(name, "<name>") if origin is dict else "[]" if origin is list else ""
        path = ".".join(p for p in (prefix, yaml_name) if p)
        path = f"{path}{key}" if key == "[]" else ".".join(p for p in (path, key) if p)
        if name in _ELSEWHERE and not prefix:
            found.append((path, None, _ELSEWHERE[name]))
        elif nested is None or nested is model:
            continue
        elif nested in seen:
            found.append((path, None, f"the fields of {seen[nested]}"))
        else:
            found.append((path, nested, ""))
            found += _sections(nested, path, seen)
    return found


def _section_lines(model: type[BaseModel], prefix: str) -> list[str]:
    """The fields of ``model`` as a table, then each nested section's (``initial.base``, ``payload.<arm>``)."""
    lines = ["  (top level)", *("  " + row for row in _table([_field_row(model, n) for n in model.model_fields]))]
    for path, nested, what in _sections(model, prefix, {}):
        if nested is None:
            lines += ["", f"  {path}: {what}"]
        else:
            lines += ["", f"  {path}" + (f": {title}" if (title := _title(nested)) else "")]
            lines += ["  " + row for row in _table([_field_row(nested, n) for n in nested.model_fields])]
    return lines


def _title(model: type[BaseModel]) -> str:
    """The first sentence of a section's docstring, on one line ("" for none)."""
    doc = " ".join((model.__doc__ or "").split()) if model.__module__.startswith("spacectl") else ""
    return doc.split(". ")[0].rstrip(".")


def _table(rows: list[list[str]]) -> list[str]:
    """Rows of (name, type, default, unit, description) as aligned, indented columns."""
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    return ["  " + "  ".join(cell.ljust(w) for cell, w in zip(row, [*widths, 0], strict=True)).rstrip() for row in rows]


def _field_row(model: type[BaseModel], name: str) -> list[str]:
    """(YAML name, type with bounds, default or "required", unit, description) of one pydantic field."""
    info = model.model_fields[name]
    bounds = [f"{_BOUNDS[type(m).__name__]} {_number_text(v)}" for m in info.metadata for v in _bound_values(m)]
    kind = _type_text(info.annotation) + (f" ({', '.join(bounds)})" if bounds else "")
    shown = field_unit(model, name) or ""
    if (factor := factor_unit(info)) is not None:
        shown += f" (per_inertia: {factor})"
    return [info.alias or name, kind, _default_text(info), shown, info.description or ""]


_BOUNDS = {"Gt": ">", "Ge": ">=", "Lt": "<", "Le": "<=", "MinLen": "length >=", "MaxLen": "length <="}


def _bound_values(meta: object) -> list[object]:
    attr = {"Gt": "gt", "Ge": "ge", "Lt": "lt", "Le": "le", "MinLen": "min_length", "MaxLen": "max_length"}
    name = attr.get(type(meta).__name__)
    return [] if name is None else [getattr(meta, name)]


def _number_text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _default_text(info: FieldInfo) -> str:
    if info.is_required():
        return "required"
    value = info.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return "its defaults"  # each listed in its section
    return repr(value) if isinstance(value, str) else json.dumps(value, default=str)


def _type_text(annotation: Any) -> str:
    """A field's type as a user reads it: float | list[float], 'sat' | 'sgn', NoiseSpec | null."""
    origin, args = get_origin(annotation), get_args(annotation)
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return " | ".join(repr(a) for a in args)
    if origin is Annotated:
        return _type_text(args[0])
    if origin in (Union, UnionType):
        return " | ".join(_type_text(a) for a in args)
    if origin is not None:
        return f"{getattr(origin, '__name__', str(origin))}[{', '.join(_type_text(a) for a in args)}]"
    return getattr(annotation, "__name__", str(annotation))


def _unwrapped(annotation: Any) -> Any:
    """A field's type without ``Annotated`` and ``| None`` (``list[SineSpec] | None`` -> ``list[SineSpec]``)."""
    while True:
        origin, args = get_origin(annotation), get_args(annotation)
        if origin is Annotated:
            annotation = args[0]
        elif origin in (Union, UnionType) and type(None) in args and len(args) == 2:
            annotation = next(a for a in args if a is not type(None))
        else:
            return annotation


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside a field's type (list[SineSpec] -> SineSpec), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return next((m for m in map(_model_in, get_args(annotation)) if m is not None), None)
