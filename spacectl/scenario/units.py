"""The unit of a scenario field path, as the schema states it on the field
(:func:`spacectl.schema.units.info_unit`): what a sweep axis or an override path measures. A per-DOF unit
(``per_dof``: N on a length, N m on a rotation) gives none for a path, which does not say the DOF's kind:
never a wrong one. A controller's fields are those of its type's config model (the ``type`` the document
gives it); the factor of a gain given relative to the inertia (``controllers.ctc.kp.per_inertia``) has the
unit its field states for it (1/s^2).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from typing import Any

from pydantic.fields import FieldInfo

from ..schema.scenario import ScenarioFile
from ..schema.units import factor_unit, info_unit
from .overrides import _child_type, _model, _PathError, resolve_path

__all__ = ["path_unit"]


def _one_unit(info: FieldInfo) -> str | None:
    """The field's unit when it is one symbol for every DOF, else None."""
    extra = info.json_schema_extra
    return info_unit(info) if isinstance(extra, dict) and isinstance(extra.get("unit"), str) else None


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


def path_unit(path: str, document: Mapping[str, Any]) -> str | None:
    """The unit of the field ``path`` names in a scenario ``document`` (e.g. ``controllers.tde_smc.period``:
    s), or None when the schema states none or the path names no field. ``<gain>.per_inertia`` is the
    factor's unit, in a document that gives the gain as the form or (a stored run's) as its numbers."""
    head, _, last = path.rpartition(".")
    if last == "per_inertia" and head:
        info = _field(head, document)
        return None if info is None else factor_unit(info)
    info = _field(path, document)
    return None if info is None else _one_unit(info)


def _field(path: str, document: Mapping[str, Any]) -> FieldInfo | None:
    """The schema field ``path`` names in ``document`` (a controller's: of its type's config), if any."""
    from ..control import controller_types

    try:
        keys = resolve_path(dict(document), path, ScenarioFile)
    except _PathError:
        return None
    if keys[0] == "controllers" and len(keys) > 2:
        kind = ((document.get("controllers") or {}).get(keys[1]) or {}).get("type")
        ctype = controller_types().get(str(kind))
        return None if ctype is None else _leaf(ctype.config, keys[2:])
    return _leaf(ScenarioFile, keys)
