"""Reuse without copying: controllers that start from another's settings, disturbance lists scaled.

Both are expanded in the merged document (after every ``extends:``), so the resolved document that
``spacectl show`` prints and the run store keeps has neither ``from:`` nor ``scale:``. Overrides
(``--set``, sweep axes) apply between the two, as if the top file said them: after ``scale:`` (an override
sets the value a run uses) and before ``from:`` (a copy takes an overridden field it does not set itself).

* ``controllers: {fast: {from: tde_smc, period: 0.0005}}``: ``fast`` is ``tde_smc``'s settings (as the
  whole chain resolves them) with the fields given over them, merged as ``extends:`` merges (mappings key
  by key, ``null`` removes a field, lists and scalars replace). The source is any controller of the file or
  of the files it extends, itself possibly a ``from:``; one removed with ``null`` in an extending file can
  still be a source, with its settings as they stood before the removal. Unknown sources and cycles are
  problems located at the ``from:``; a chain is followed iteratively, of any length.
* ``disturbances: [{..., scale: 2.0}]``: the entry's amplitudes (sine and step amplitudes, the constant,
  the noise std) multiplied by the factor (>= 0).
* ``disturbances: {scale: 2.0}`` in an extending file: the inherited list, every entry scaled (a factor the
  entry already had is multiplied).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable
from typing import Any

__all__ = ["copies", "expand_controllers", "expand_disturbances", "removed_controllers", "scaled_inherited"]

Loc = tuple[Hashable, ...]
Report = Callable[[Loc, str], Any]  # (location, message) -> a problem


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _factor(value: Any) -> str | None:
    """Why ``value`` is not a scale factor, or None."""
    if not _number(value) or value != value or value in (float("inf"), float("-inf")):
        return "must be a finite number"
    return "must be >= 0" if value < 0 else None


# -- disturbances -----------------------------------------------------------------------------------------


def scaled_inherited(child: dict, parent: dict, parent_origin: Any, report: Report) -> tuple[list, Any, list] | None:
    """For a child's ``disturbances: {scale: k}``: (the parent's list with every entry's scale multiplied by
    k, its origin, the problems found); None when the child gives no such mapping."""
    given = child.get("disturbances")
    if not isinstance(given, dict):
        return None
    where = ("disturbances", "scale")
    problems = [
        report(("disturbances", key), "unknown field (this form takes scale only)") for key in given if key != "scale"
    ]
    inherited = parent.get("disturbances")
    if "scale" not in given:
        problems.append(report(("disturbances",), "give a list, or scale: a factor for the inherited list"))
    elif _factor(given["scale"]):
        problems.append(report(where, _factor(given["scale"])))
    elif not isinstance(inherited, list) or not inherited:
        problems.append(report(where, "no inherited disturbances to scale"))
    if problems:
        return [], None, problems
    k = given["scale"]
    entries = [{**e, "scale": e.get("scale", 1.0) * k} if _scalable(e) else e for e in inherited]
    return entries, (parent_origin.children or {}).get("disturbances"), []


def _scalable(entry: Any) -> bool:
    """An entry whose own scale (if any) is a number; others keep it for their own problem to be reported."""
    return isinstance(entry, dict) and _number(entry.get("scale", 1.0))


def _scale_entry(entry: dict, k: float) -> dict:
    """An entry's amplitudes times k (values that are not numbers are left for the schema to report)."""

    def times(value: Any) -> Any:
        return value * k if _number(value) else value

    out = {key: value for key, value in entry.items() if key != "scale"}
    if "constant" in out:
        out["constant"] = times(out["constant"])
    for key in ("sines", "steps"):
        if isinstance(out.get(key), list):
            out[key] = [{**s, "amplitude": times(s["amplitude"])} if isinstance(s, dict) and "amplitude" in s else s
                        for s in out[key]]  # fmt: skip
    if isinstance(out.get("noise"), dict) and "std" in out["noise"]:
        out["noise"] = {**out["noise"], "std": times(out["noise"]["std"])}
    return out


def expand_disturbances(data: dict, report: Report) -> tuple[dict, list]:
    """The merged document with each entry's ``scale:`` applied, and the problems found."""
    problems: list = []
    entries = data.get("disturbances")
    if not isinstance(entries, list):
        return data, problems
    out = []
    for i, entry in enumerate(entries):
        if isinstance(entry, dict) and "scale" in entry:
            why = _factor(entry["scale"])
            if why:
                problems.append(report(("disturbances", i, "scale"), why))
                continue
            entry = _scale_entry(entry, entry["scale"])
        out.append(entry)
    return {**data, "disturbances": out}, problems


# -- controllers ------------------------------------------------------------------------------------------


def removed_controllers(child: dict, parent: dict, parent_origin: Any) -> dict[str, tuple[Any, Any]]:
    """The parent's controllers that ``child`` removes (``name: null``), with their origins."""
    controllers, given = parent.get("controllers"), child.get("controllers")
    if not (isinstance(controllers, dict) and isinstance(given, dict)):
        return {}
    c_origin = (parent_origin.children or {}).get("controllers")
    origins = (c_origin.children if c_origin else None) or {}
    return {
        name: (controllers[name], origins.get(name))
        for name, value in given.items()
        if value is None and name in controllers
    }


def _overlay(own: Any, own_origin: Any, base: Any, base_origin: Any) -> tuple[Any, Any]:
    """``own`` over ``base`` as extends merges (mappings key by key, None removes), origins kept per value."""
    if not (isinstance(own, dict) and isinstance(base, dict)):
        return own, own_origin
    data, children = dict(base), dict((base_origin.children if base_origin else None) or {})
    own_children = (own_origin.children if own_origin else None) or {}
    for key, value in own.items():
        if value is None:
            data.pop(key, None)
            children.pop(key, None)
        elif key in data:
            data[key], children[key] = _overlay(value, own_children.get(key), data[key], children.get(key))
        else:
            data[key], children[key] = value, own_children.get(key)
    return data, (dataclasses.replace(own_origin, children=children) if own_origin else base_origin)


def expand_controllers(
    data: dict, origin: Any, removed: dict[str, tuple[Any, Any]], report: Report
) -> tuple[dict, Any, list]:
    """The merged document with every controller's ``from:`` followed, its origins, and the problems found;
    ``removed``: controllers removed on the way (by an extending file or an override), still sources."""
    problems: list = []
    controllers = data.get("controllers")
    if not isinstance(controllers, dict):
        return data, origin, problems
    top = origin.children or {}
    c_origin = top.get("controllers")
    origins = dict(c_origin.children or {}) if c_origin else {}
    done: dict[str, tuple[Any, Any] | None] = {}  # None: its from: could not be followed (reported)

    def entry(name: str) -> tuple[Any, Any] | None:
        return (controllers[name], origins.get(name)) if name in controllers else removed.get(name)

    def follow(name: str) -> None:
        """Resolve ``name`` and the controllers its from: leads to, iteratively (a chain of any length)."""
        chain: list[str] = []  # names whose from: is being followed, each one's source next
        while name not in done:
            value, _ = entry(name)
            if not (isinstance(value, dict) and "from" in value):
                done[name] = entry(name)
                break
            source, loc = value["from"], ("controllers", name, "from")
            if not isinstance(source, str) or not source:
                problems.append(report(loc, "must be the name of a controller"))
            elif source == name or source in chain:
                cycle = [*chain[chain.index(source) :], name, source] if source in chain else [name, source]
                problems.append(report(loc, f"circular from: {' -> '.join(cycle)}"))
            elif entry(source) is None:
                known = ", ".join(sorted({*controllers, *removed} - {name}))
                problems.append(report(loc, f"unknown controller {source!r} (controllers: {known})"))
            else:
                chain.append(name)
                name = source
                continue
            done[name] = None  # reported: its from: cannot be followed
            break
        for name in reversed(chain):  # each over its source, the one nearest the end of the chain first
            value, where = entry(name)
            base = done[value["from"]]
            own = {k: v for k, v in value.items() if k != "from"}
            done[name] = None if base is None else _overlay(own, where, *base)

    expanded = {}
    for name in controllers:
        follow(name)
        result = done[name]
        if result is not None:
            expanded[name], origins[name] = result
    if not c_origin:
        return {**data, "controllers": expanded}, origin, problems
    c_origin = dataclasses.replace(c_origin, children=origins)
    origin = dataclasses.replace(origin, children={**top, "controllers": c_origin})
    return {**data, "controllers": expanded}, origin, problems


def copies(controllers: dict, removed: dict[str, tuple[Any, Any]], name: str, key: str | None) -> set[str]:
    """The controllers whose setting ``key`` (None: any) is ``name``'s: ``name`` itself and each whose
    ``from:`` chain reaches it with no controller on the way that sets ``key`` itself."""
    out = set()
    for start in controllers:
        current, seen = start, set()
        while isinstance(current, str) and current not in seen:
            if current == name:
                out.add(start)
                break
            seen.add(current)
            value = controllers[current] if current in controllers else removed.get(current, (None,))[0]
            if not isinstance(value, dict) or (key is not None and key in value):
                break
            current = value.get("from")
    return out
