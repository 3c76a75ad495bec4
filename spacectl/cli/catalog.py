"""``spacectl list``'s catalog: every section of a scenario file with its fields (type and bounds, default,
description), then the controller types (from the registry) and the disturbance kinds with theirs."""

from __future__ import annotations

import json
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ..control import controller_types
from ..schema.scenario import DisturbanceSpec, ScenarioFile

__all__ = ["catalog_lines"]

_DISTURBANCE_KINDS = ("sines", "constant", "steps", "noise")


def catalog_lines() -> list[str]:
    lines = ["Scenario file sections (spacectl schema scenario gives the same as JSON Schema):"]
    lines += _section_lines(ScenarioFile, "", skip=frozenset({"robot", "controllers", "disturbances"}))
    lines += ["", "Controller types (controllers.<name>.type):"]
    for name, ctype in controller_types().items():
        lines += ["", f"{name}: {ctype.summary}" if ctype.summary else name]
        lines += _table([_field_row(field, info) for field, info in ctype.config.model_fields.items()])
    lines += ["", "(float | list[float]: one value for every DOF, or one value per DOF of the robot)"]
    lines += ["", "Disturbances (each entry of disturbances: applies the sum of its terms to each of its DOFs):"]
    fields = DisturbanceSpec.model_fields
    common = [_field_row(f, info) for f, info in fields.items() if f not in _DISTURBANCE_KINDS]
    lines += _table(common)
    for kind in _DISTURBANCE_KINDS:
        info = fields[kind]
        lines += ["", f"{kind}: {_type_text(info.annotation)}, default {_default_text(info)}"]
        nested = _model_in(info.annotation)
        if nested is not None:
            lines += _table([_field_row(f, sub) for f, sub in nested.model_fields.items()])
    return lines


_KEY_NAMES = {"links": "<arm>.<link>", "payload": "<arm>", "goals": "<arm>"}  # what a mapping's keys are


def _section_lines(
    model: type[BaseModel], prefix: str, skip: frozenset[str] = frozenset(), seen: dict | None = None
) -> list[str]:
    """The fields of ``model`` as a table, then each nested section's (``initial.base``, ``payload.<arm>``);
    a section met before is named, not repeated."""
    seen = {} if seen is None else seen
    seen[model] = prefix
    fields = {name: info for name, info in model.model_fields.items() if name not in skip}
    rows = _table([_field_row(n, i) for n, i in fields.items()])
    lines = [f"  {prefix or '(top level)'}", *("  " + row for row in rows)]
    for name, info in fields.items():
        nested = _model_in(info.annotation)
        if nested is None or nested is model:
            continue
        key = _KEY_NAMES.get(name, "<name>") if get_origin(info.annotation) is dict else ""
        path = ".".join(p for p in (prefix, name, key) if p)
        if nested in seen:
            lines += ["", f"  {path}: the fields of {seen[nested]}"]
        else:
            lines += ["", *_section_lines(nested, path, seen=seen)]
    return lines


def _table(rows: list[list[str]]) -> list[str]:
    """Rows of (name, type, default, description) as aligned, indented columns."""
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    return ["  " + "  ".join(cell.ljust(w) for cell, w in zip(row, [*widths, 0], strict=True)).rstrip() for row in rows]


def _field_row(name: str, info: FieldInfo) -> list[str]:
    """(YAML name, type with bounds, default or "required", description) of one pydantic field."""
    bounds = [f"{_BOUNDS[type(m).__name__]} {_number_text(v)}" for m in info.metadata for v in _bound_values(m)]
    kind = _type_text(info.annotation) + (f" ({', '.join(bounds)})" if bounds else "")
    return [info.alias or name, kind, _default_text(info), info.description or ""]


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
        value = value.model_dump(by_alias=True)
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


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside a field's type (list[SineSpec] -> SineSpec), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return next((m for m in map(_model_in, get_args(annotation)) if m is not None), None)
