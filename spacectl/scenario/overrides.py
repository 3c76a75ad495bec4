"""Overrides: set fields of a merged scenario document by dotted path, from Python, ``--set`` or a sweep axis.

A path names a field of the scenario document after every ``extends:`` is applied, e.g.
``controllers.tde_smc.period`` or ``plant.links.arm1.3.mass``. Keys may themselves contain dots (link keys
``arm1.3``, controller names): each step takes the longest existing key the remaining segments spell, and
where the key does not exist yet, the key the schema allows (a link key ends where a ``LinkOverride`` field
begins). Integers index lists. The value replaces what is there (a mapping too: no merge); ``null``
removes the field, as in an extending file. Overrides apply before the controllers' ``from:`` is followed
(:mod:`spacectl.scenario.chain`). The overridden document is then validated like a file, and a
problem with an overridden value names the override (``--set x=abc: x: must be a number``) or, for a
sweep, the line of the sweep file that set it.
"""

from __future__ import annotations

import copy
import types
import typing
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from ..files.errors import Problem, SpacectlFileError, one_line

__all__ = [
    "Override",
    "OverrideProblem",
    "apply_overrides",
    "as_overrides",
    "parse_assignment",
    "parse_assignments",
    "resolve_path",
    "set_at",
]

Loc = tuple[Hashable, ...]


@dataclass(frozen=True, slots=True)  # slots: a sweep's plan holds one per sample and axis
class Override:
    """One field to set: ``path`` as written, its value, and where it was given.

    ``origin`` is how a problem names it (``--set path=value``, or a sweep file); ``line``/``column`` place
    it in that file when it is one (0: not a file). A relative ``robot:`` is taken relative to ``base_dir``.
    """

    path: str
    value: Any
    origin: str
    line: int = 0
    column: int = 0
    base_dir: Path | None = None

    def problem(self, field: str, message: str) -> Problem:
        if self.line:
            return Problem(self.origin, self.line, self.column, field, message)
        return OverrideProblem(self.origin, 0, 0, field, message)


class OverrideProblem(Problem):
    """A problem with an override given outside any file: ``<origin>: field: message``."""

    def __str__(self) -> str:
        return one_line(f"{self.path}: {self.field}: {self.message}")


def parse_assignment(text: str) -> Override:
    """``PATH=VALUE`` (``--set``) as an override; VALUE is read as YAML (``0.002``, ``[1, 2]``, ``{mass: 13}``)."""
    from ..files.yamlio import parse_yaml

    origin = f"--set {text}"
    path, sep, raw = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise SpacectlFileError([OverrideProblem(origin, 0, 0, "<root>", "expected PATH=VALUE")])
    try:
        value = parse_yaml("value: " + raw)
    except SpacectlFileError as exc:
        reason = exc.problems[0].message if exc.problems else "invalid YAML"
        raise SpacectlFileError([OverrideProblem(origin, 0, 0, path, f"value: {reason}")]) from None
    return Override(path, value.data.get("value"), origin, base_dir=Path.cwd())


def parse_assignments(assignments: Sequence[str]) -> list[Override]:
    """``--set PATH=VALUE`` options as overrides, every malformed one reported at once."""
    overrides, problems = [], []
    for text in assignments:
        try:
            overrides.append(parse_assignment(text))
        except SpacectlFileError as exc:
            problems.extend(exc.problems)
    if problems:
        raise SpacectlFileError(problems)
    return overrides


def as_overrides(overrides: Mapping[str, Any] | Sequence[Override] | None) -> list[Override]:
    """Overrides given as ``{path: value}`` (the Python API) or as :class:`Override` objects."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [Override(str(p), v, f"override {p!r}", base_dir=Path.cwd()) for p, v in overrides.items()]
    return list(overrides)


def apply_overrides(data: dict, overrides: Sequence[Override], schema: type[BaseModel]) -> tuple[dict, list]:
    """A copy of ``data`` with the overrides applied, in order, and ``[(loc, override)]`` of each one applied.

    Raises :class:`SpacectlFileError` naming each override whose path does not exist in ``data`` or ``schema``.
    """
    data = copy.deepcopy(data)
    applied: list[tuple[Loc, Override]] = []
    problems: list[Problem] = []
    for override in overrides:
        try:
            loc = resolve_path(data, override.path, schema)
        except _PathError as exc:
            problems.append(override.problem(override.path, str(exc)))
            continue
        applied.append((set_at(data, loc, override.value), override))
    if problems:
        raise SpacectlFileError(problems)
    return data, applied


class _PathError(ValueError):
    pass


def resolve_path(data: Any, path: str, schema: Any) -> Loc:
    """The location ``path`` names in ``data`` (dict keys and list indices), guided by the schema type."""
    segments = path.split(".")
    if not path or any(not s for s in segments):
        raise _PathError("a field path is dot-separated names, e.g. controllers.tde_smc.period")
    if segments[0] == "extends":
        raise _PathError("extends cannot be overridden: the chain is merged before overrides apply")
    loc: list[Hashable] = []
    node, tp = data, schema
    i = 0
    while i < len(segments):
        where = ".".join(map(str, loc)) or "the scenario"
        if isinstance(node, list):
            index = segments[i]
            if not index.isdigit() or int(index) >= len(node):
                raise _PathError(f"{where} is a list of {len(node)} items: {index!r} is not an index of it")
            key, used = int(index), 1
        elif node is None or isinstance(node, dict):
            key, used = _key(node or {}, segments[i:], tp, where)
        else:
            raise _PathError(f"{where} is a value ({_kind(node)}), it has no field {segments[i]!r}")
        loc.append(key)
        tp = _child_type(tp, key)
        node = node.get(key) if isinstance(node, dict) else None if node is None else node[key]
        i += used
    return tuple(loc)


def _key(node: dict, rest: list[str], tp: Any, where: str) -> tuple[str, int]:
    """The key of ``node`` the segments ``rest`` start with, and how many segments it takes."""
    for k in range(len(rest), 0, -1):  # the longest existing key
        if ".".join(rest[:k]) in node:
            return ".".join(rest[:k]), k
    model = _model(tp)
    if model is not None:
        fields = _field_names(model)
        if rest[0] not in fields:
            raise _PathError(f"unknown field {rest[0]!r} in {where} (fields: {', '.join(sorted(fields))})")
        return rest[0], 1
    value_tp = _dict_value(tp)
    if value_tp is not None:  # a key of the user's (a link key 'arm1.3'): up to where the value's fields start
        for k in range(1, len(rest)):
            if _starts_value(value_tp, rest[k]):
                return ".".join(rest[:k]), k
        if _model(value_tp) is not None and len(rest) > 1:  # no field of the value named: the last is unknown
            return ".".join(rest[:-1]), len(rest) - 1
        return ".".join(rest), len(rest)
    return rest[0], 1


def _starts_value(tp: Any, segment: str) -> bool:
    model = _model(tp)
    if model is not None:
        return segment in _field_names(model)
    if _is_list(tp):
        return segment.isdigit()
    tp = _unwrap(tp)
    return not (isinstance(tp, type) and issubclass(tp, str | int | float))  # a scalar's key takes the rest


def _first_new(data: Any, loc: Loc) -> Loc:
    """The part of ``loc`` an override creates: up to the first key missing from ``data`` (all of it if none)."""
    node = data
    for depth, part in enumerate(loc):
        if not isinstance(node, dict) or part not in node:
            if isinstance(node, list):
                node = node[part]
                continue
            return loc[: depth + 1]
        node = node[part]
    return loc


def set_at(data: dict, loc: Loc, value: Any) -> Loc:
    """Set (``None``: remove) the value at ``loc`` in ``data``, in place; returns the part of ``loc`` the
    override owns (from the first key it creates, or all of it)."""
    owned = _first_new(data, loc)
    _set(data, loc, value)
    return owned


def _set(data: dict, loc: Loc, value: Any) -> None:
    node: Any = data
    for part in loc[:-1]:
        if isinstance(node, dict) and not isinstance(node.get(part), dict | list):
            node[part] = {}
        node = node[part]
    last = loc[-1]
    if value is None and isinstance(node, dict):
        node.pop(last, None)
    else:
        node[last] = copy.deepcopy(value)  # a later override may set a field inside it: never the caller's


# -- the schema's types ---------------------------------------------------------------------------------


def _unwrap(tp: Any) -> Any:
    """``tp`` without Annotated and without None in a union (the first other member)."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (typing.Union, types.UnionType):
            members = [a for a in typing.get_args(tp) if a is not type(None)]
            tp = members[0] if members else Any
        else:
            return tp


def _model(tp: Any) -> type[BaseModel] | None:
    tp = _unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _field_names(model: type[BaseModel]) -> set[str]:
    return {info.alias or name for name, info in model.model_fields.items()}


def _dict_value(tp: Any) -> Any:
    tp = _unwrap(tp)
    if typing.get_origin(tp) is dict:
        return typing.get_args(tp)[1]
    return None


def _is_list(tp: Any) -> bool:
    return typing.get_origin(_unwrap(tp)) in (list, tuple)


def _child_type(tp: Any, key: Hashable) -> Any:
    tp = _unwrap(tp)
    model = _model(tp)
    if model is not None:
        for name, info in model.model_fields.items():
            if key in (name, info.alias):
                return info.annotation
        return Any
    origin = typing.get_origin(tp)
    if origin is dict:
        return typing.get_args(tp)[1]
    if origin in (list, tuple):
        args = typing.get_args(tp)
        return args[0] if args else Any
    return Any


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "true/false"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    return f"the string {value!r}" if isinstance(value, str) else type(value).__name__
