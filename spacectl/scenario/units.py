"""The unit of a scenario field, as the schema states it: what a sweep axis or an override path measures.

A field states its unit in its metadata (``Field(json_schema_extra={"unit": "s"})``) or in its description:
one parenthesised unit (``"sampling period delta (s)"``) or a description that is a unit alone (``"kg"``). A
description with several units (``"(m, rad)"``, one per DOF) or none gives no unit: never a wrong one. A
controller's fields are those of its type's config model (the ``type`` the document gives it).
"""

from __future__ import annotations

import re
from collections.abc import Hashable, Mapping, Sequence
from typing import Any

from pydantic.fields import FieldInfo

from ..schema.scenario import ScenarioFile
from .overrides import _child_type, _model, _PathError, resolve_path

__all__ = ["field_unit", "unit_of"]

_TOKEN = r"(?:kg|m|s|rad|N|deg|Hz)(?:\^-?\d+)?"
_UNIT = re.compile(rf"(?:1/)?{_TOKEN}(?:[ /]{_TOKEN})*")
_PARENTHESISED = re.compile(r"\(([^()]*)\)")


def unit_of(info: FieldInfo) -> str | None:
    """The one unit a field's metadata or description states, or None."""
    extra = info.json_schema_extra
    if isinstance(extra, dict) and isinstance(extra.get("unit"), str):
        return str(extra["unit"])
    text = (info.description or "").strip()
    if _UNIT.fullmatch(text):
        return text
    found = {m.strip() for m in _PARENTHESISED.findall(text) if _UNIT.fullmatch(m.strip())}
    return found.pop() if len(found) == 1 else None


def _leaf(tp: Any, keys: Sequence[Hashable]) -> FieldInfo | None:
    """The field the last model key of ``keys`` names (list indices and mapping keys after it keep it)."""
    info = None
    for key in keys:
        model = _model(tp)
        if model is not None:
            info = next((f for n, f in model.model_fields.items() if key in (n, f.alias)), None)
            if info is None:
                return None
        tp = _child_type(tp, key)
    return info


def field_unit(path: str, document: Mapping[str, Any]) -> str | None:
    """The unit of the field ``path`` names in a scenario ``document`` (e.g. ``controllers.tde_smc.period``:
    s), or None when the schema states none or the path names no field."""
    from ..control import controller_types

    try:
        keys = resolve_path(dict(document), path, ScenarioFile)
    except _PathError:
        return None
    if keys[0] == "controllers" and len(keys) > 2:
        kind = ((document.get("controllers") or {}).get(keys[1]) or {}).get("type")
        ctype = controller_types().get(str(kind))
        return None if ctype is None else _unit_or_none(_leaf(ctype.config, keys[2:]))
    return _unit_or_none(_leaf(ScenarioFile, keys))


def _unit_or_none(info: FieldInfo | None) -> str | None:
    return None if info is None else unit_of(info)
