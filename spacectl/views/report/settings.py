"""The settings of a scenario as a report lists them: every field of its resolved document (as stored with its
runs, the document its hash is of), section by section, each with the description its schema gives (which
carries the unit), and the differences between the scenarios of one report.

The listing is driven by the document, not by a list of known sections: a section the schema gains (sensors,
actuators) is listed as it comes, described where the schema describes it. A field is named by its path as
``--set`` takes it (``payload.arm1.plant.mass``, ``disturbances.0.sines.1.amplitude``); a field the document
leaves out is listed with its default (``(default)``) when it is a value of a section the document has. The
descriptions come from the scenario schema (:mod:`spacectl.schema.scenario`) and, for a controller, from its
type's config (:mod:`spacectl.control.registry`): one source, no table of units here. A disturbance's
amplitudes take the force unit of its DOFs (:func:`spacectl.model.coordinates.dof_units`), which its ``dofs``
line says.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ...formats.robot_yaml import robot_description
from ...model.coordinates import dof_units, joint_of
from ...schema.robot import InertiaSpec, RobotFile
from ...schema.scenario import DisturbanceSpec, PayloadBody, ScenarioFile
from ...schema.units import field_unit, info_unit

__all__ = ["Section", "Setting", "differences", "flatten", "number_text", "plant_against_model", "scenario_settings"]

NOT_LISTED = ("name", "description", "extends", "robot")
"""Top-level fields the section heading shows instead (the robot: its name and DOFs)."""
ABSENT = "—"


@dataclass(frozen=True)
class Setting:
    path: str  # as --set takes it
    value: str
    meaning: str = ""  # the schema's description (with the unit), or a note
    default: bool = False  # not in the document: the schema's default


@dataclass(frozen=True)
class Section:
    key: str  # the top-level field: payload, trajectory, controllers, ...
    about: str  # what the schema says the section is
    settings: list[Setting] = field(default_factory=list)


def number_text(value: Any) -> str:
    """A value as the report prints it: floats to 6 significant digits, lists in brackets, null."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(number_text(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {number_text(v)}" for k, v in value.items()) + "}"
    return str(value)


def _is_leaf(value: Any) -> bool:
    """A value listed on one line: a scalar, or a list of scalars (a per-DOF gain, a position)."""
    if isinstance(value, Mapping):
        return False
    return not isinstance(value, list) or all(not isinstance(v, Mapping | list) for v in value)


def _inner(annotation: Any, value: Any) -> Any:
    """The annotation of ``value`` within a field's type: through Annotated and unions (the member that is
    a model when the value is a mapping), to a model, ``dict[K, V]``, ``list[V]`` or a scalar type."""
    while get_origin(annotation) is Annotated:
        annotation = get_args(annotation)[0]
    if get_origin(annotation) in (Union, UnionType):
        members = [a for a in get_args(annotation) if a is not type(None)]
        if isinstance(value, Mapping):
            members = [a for a in members if _model(a) is not None or get_origin(a) is dict] or members
        elif isinstance(value, list):
            members = [a for a in members if get_origin(_inner(a, None)) is list] or members
        return _inner(members[0], value) if members else None
    return annotation


def _model(annotation: Any) -> type[BaseModel] | None:
    return annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None


def _item_annotation(annotation: Any) -> Any:
    """V of ``dict[K, V]`` or ``list[V]`` (None when unknown)."""
    args = get_args(annotation)
    return args[-1] if args else None


def _about(model: type[BaseModel] | None) -> str:
    """The first paragraph of a model's docstring, on one line, its reST literals (````x````) as plain text."""
    doc = (model.__doc__ or "") if model is not None else ""
    return " ".join(doc.split("\n\n")[0].split()).replace("``", "")


def _force_units(dofs: Any, prismatic: Collection[str] = ()) -> str:
    """What a disturbance's amplitudes are in: the force unit of each of its DOFs (``prismatic``: the robot's
    prismatic DOFs, in N)."""
    if not isinstance(dofs, list) or not all(isinstance(d, str) for d in dofs):
        return ""
    by_unit: dict[str, list[str]] = {}
    for dof in dofs:
        by_unit.setdefault(dof_units(dof, joint_of(dof, prismatic))[2], []).append(dof)
    units = "; ".join(f"{unit} on {', '.join(names)}" for unit, names in by_unit.items())
    return f"f_D (Eq. 42) in {units}: the unit of this entry's amplitudes, constant and noise std"


NOTES: dict[type[BaseModel], dict[str, Callable[[Any, Collection[str]], str]]] = {
    DisturbanceSpec: {"dofs": _force_units}
}
"""Meanings that follow from a field's value (the unit of a disturbance's terms from its DOFs)."""


class _Lister:
    def __init__(self, prismatic: Collection[str] = ()) -> None:
        self.rows: list[Setting] = []
        self.prismatic = prismatic  # the robot's prismatic DOFs, for the notes that depend on a DOF's unit

    def value(self, path: str, value: Any, annotation: Any, meaning: str) -> None:
        """List ``value`` (at ``path``, of type ``annotation``) and everything in it."""
        inner = _inner(annotation, value)
        model = _model(inner)
        if isinstance(value, Mapping) and model is not None:
            self.model(path, value, model, meaning)
        elif isinstance(value, Mapping):
            item = _item_annotation(inner) if get_origin(inner) is dict else None
            for key, sub in value.items():
                self.value(f"{path}.{key}", sub, item, meaning if _model(_inner(item, sub)) is None else "")
        elif not _is_leaf(value):
            item = _item_annotation(inner) if get_origin(inner) is list else None
            for i, sub in enumerate(value):
                self.value(f"{path}.{i}", sub, item, "")
        else:
            self.rows.append(Setting(path, number_text(value), meaning))

    def model(self, path: str, document: Mapping[str, Any], model: type[BaseModel], meaning: str = "") -> None:
        """The fields of a section of type ``model``: those of the document, then the defaults it leaves out
        (scalar values only: a section left out is not listed; an inertia's products, 0, neither); ``meaning``:
        the section's own description."""
        fields = {info.alias or name: info for name, info in model.model_fields.items()}
        notes = NOTES.get(model, {})
        for key, sub in document.items():
            info = fields.get(key)
            about = _describe(info, meaning) if info is not None else ""
            if key in notes:
                about = "; ".join(t for t in (about, notes[key](sub, self.prismatic)) if t)
            self.value(f"{path}.{key}", sub, info.annotation if info else None, about)
        for key, info in fields.items():
            if key in document or info.is_required() or issubclass(model, InertiaSpec):  # a link's too
                continue
            default = info.get_default(call_default_factory=True)
            if default in (None, "", [], {}) or isinstance(default, BaseModel | Mapping):
                continue
            self.rows.append(Setting(f"{path}.{key}", number_text(default), _describe(info, meaning), True))


def _describe(info: FieldInfo, inherited: str) -> str:
    """A field's description with its unit (:func:`~spacectl.schema.units.info_unit`), or that of the field
    whose value its section is (an inertia's components)."""
    found = info_unit(info, both=", ")
    text = info.description or inherited
    if not found or text.endswith(f"({found})"):  # an inertia's components: their section said it already
        return text or found or ""
    return f"{text} ({found})" if text else found


def _controllers(lister: _Lister, controllers: Mapping[str, Any]) -> None:
    """Each controller's settings, described by its type's config (the type line by its summary)."""
    from ...control.registry import controller_types  # the laws' modules: imported only when a report lists them

    types = controller_types()
    for name, spec in controllers.items():
        path = f"controllers.{name}"
        kind = types.get(spec.get("type")) if isinstance(spec, Mapping) else None
        if kind is None or not isinstance(spec, Mapping):
            lister.value(path, spec, None, "")
            continue
        start = len(lister.rows)
        lister.model(path, spec, kind.config)
        for i, row in enumerate(lister.rows[start:], start):
            if row.path == f"{path}.type":
                lister.rows[i] = Setting(row.path, row.value, kind.summary)


def scenario_settings(document: Mapping[str, Any], dofs: list[str] | None = None) -> list[Section]:
    """The sections of ``document`` (a resolved scenario) but its name, description and robot, each with
    every setting in it."""
    fields = {info.alias or name: info for name, info in ScenarioFile.model_fields.items()}
    sections = []
    prismatic = _prismatic(document.get("robot"))
    for key, value in document.items():
        if key in NOT_LISTED:
            continue
        info = fields.get(key)
        lister = _Lister(prismatic)
        if key == "controllers" and isinstance(value, Mapping):
            _controllers(lister, value)
            about = "each controller's type, sampling period (s) and parameters"
            if dofs:
                about += f"; a list gives one value per DOF, in the order {', '.join(dofs)}"
        else:
            lister.value(key, value, info.annotation if info else None, "")
            inner = _inner(info.annotation, value) if info else None
            model = _model(inner) or _model(_inner(_item_annotation(inner), None))
            about = (info.description if info else "") or _about(model)
        sections.append(Section(key, about, lister.rows))
    return sections


def _prismatic(robot: Any) -> tuple[str, ...]:
    """The prismatic DOFs of a resolved scenario's inline robot, from its joint types (none if it does not read)."""
    if not isinstance(robot, Mapping):
        return ()
    try:
        description = robot_description(RobotFile.model_validate(robot))
    except ValueError:  # pydantic's ValidationError too
        return ()
    return tuple(
        name
        for arm in description.arms
        for name, link in zip(arm.joint_names, arm.links, strict=True)
        if link.joint == "prismatic"
    )


def _unit(model: type[BaseModel], name: str) -> str:
    """The unit the schema states for a field (:func:`~spacectl.schema.units.field_unit`), or ""."""
    return field_unit(model, name) or ""


def _body(body: Any) -> str:
    """A payload body in words: ``3 kg at [-0.3, 0, 0] m, inertia {zz: 0.3} kg m^2`` (units from the schema)."""
    if not isinstance(body, Mapping):
        return "none"
    parts = [f"{number_text(body.get('mass'))} {_unit(PayloadBody, 'mass')}"]
    parts.append(f"CoM {number_text(body.get('com', [0.0, 0.0, 0.0]))} {_unit(PayloadBody, 'com')}")
    inertia = body.get("inertia")
    parts.append(f"inertia {number_text(inertia)} {_unit(PayloadBody, 'inertia')}" if inertia else "a point mass")
    return ", ".join(parts)


def _last_link(document: Mapping[str, Any], arm: str) -> str:
    robot = document.get("robot")
    arms = robot.get("arms") if isinstance(robot, Mapping) else None
    links = arms.get(arm, {}).get("links") if isinstance(arms, Mapping) and isinstance(arms.get(arm), Mapping) else None
    return f"{arm}.{len(links)}" if isinstance(links, list) else f"{arm}'s last link"


def plant_against_model(document: Mapping[str, Any]) -> list[str]:
    """Where the true plant differs from the controllers' model, one sentence per link override and per
    payload (empty: the plant is the model)."""
    out = []
    plant = document.get("plant")
    links = plant.get("links") if isinstance(plant, Mapping) else None
    for key, override in (links or {}).items():
        out.append(f"link {key}: in the plant {number_text(override)}; in the controllers' model the robot file's.")
    for arm, payload in (document.get("payload") or {}).items():
        if not isinstance(payload, Mapping):
            continue
        plant_body, model_body = payload.get("plant"), payload.get("model")
        out.append(
            f"payload of {arm} (at its end effector, folded into link {_last_link(document, arm)}): in the plant"
            f" {_body(plant_body)}; in the controllers' model {_body(model_body)}."
        )
    return out


def flatten(document: Any, path: str = "") -> dict[str, str]:
    """Every leaf of a document by its path (a list of scalars is one leaf), as :func:`number_text` prints it."""
    if isinstance(document, Mapping):
        out: dict[str, str] = {}
        for key, value in document.items():
            out.update(flatten(value, f"{path}.{key}" if path else str(key)))
        return out
    if not _is_leaf(document):
        out = {}
        for i, value in enumerate(document):
            out.update(flatten(value, f"{path}.{i}"))
        return out
    return {path: number_text(document)}


def differences(documents: Mapping[str, Mapping[str, Any]]) -> list[tuple[str, list[str]]]:
    """The fields whose values are not the same in every document (``ABSENT`` where one has none), with the
    value in each, in the order of ``documents``; name and description left out."""
    flat = [flatten({k: v for k, v in doc.items() if k not in ("name", "description")}) for doc in documents.values()]
    paths = list(dict.fromkeys(p for f in flat for p in f))
    rows = []
    for path in paths:
        values = [f.get(path, ABSENT) for f in flat]
        if len(set(values)) > 1:
            rows.append((path, values))
    return rows
