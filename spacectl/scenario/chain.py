"""A scenario file's ``extends:`` chain: the merged document, checked with its robot file (not resolved).

A scenario may extend another (``extends: case_a.yaml``, relative to the file that names it), recursively.
The chain is merged from the root up, each extending file over what it extends: mappings merge key by key,
``key: null`` removes the key, lists and scalars replace. ``robot:`` is relative to the file that defines
it; a file may scale the disturbances it inherits (``disturbances: {scale: 2.0}``), and controllers'
``from:`` and entries' ``scale:`` are expanded in the merged document (:mod:`spacectl.scenario.reuse`).
Every problem is reported as ``file:line:column: field: message`` in the file that supplied the
offending value (a missing field: in the file whose mapping lacks it, the top file for a top-level one),
all of them at once, as one :class:`~spacectl.files.errors.SpacectlFileError`. Loading never writes anything.

``robot:`` may also be the robot itself, inline (the robot file's schema; its problems are located in the
scenario file at ``robot.<field>``), or a URDF (``.urdf``) or MJCF (``.xml``) file, read as the robot-file
mapping it converts to (:mod:`spacectl.formats.robot_import`). The resolved document always carries the
robot inline (a URDF's as that mapping), so it is self-contained and its hash does not depend on where the
files sit.

Overrides (:mod:`spacectl.scenario.overrides`) apply to the merged document, before it is checked and before the
controllers' ``from:`` is followed (a copy takes an overridden field it does not set itself); a problem with an
overridden value is reported at the override, in a copy too. :class:`ScenarioChain` reads and merges a chain once and
checks it with different overrides as often as needed (a sweep). Resolving the document against its robot
is :mod:`spacectl.scenario.load`'s.
"""

from __future__ import annotations

import copy
import dataclasses
import os
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..files.errors import Problem, SpacectlFileError, check_data, expect_kind, file_kind, problem_at
from ..files.yamlio import Located, load_yaml
from ..formats.robot_import import import_robot, is_tree_file
from ..formats.robot_yaml import robot_from_located
from ..schema.robot import RobotFile
from ..schema.scenario import ScenarioFile
from . import reuse
from .overrides import Override, as_overrides, resolve_path, set_at

__all__ = ["MAX_EXTENDS", "Merged", "Overrides", "ScenarioChain", "resolved_document", "sorted_problems"]

MAX_EXTENDS = 32  # files in one extends chain

Loc = tuple[Hashable, ...]


@dataclass(frozen=True)
class _Document:
    """One file of an extends chain: the path it is reported (and was opened) by, and its data."""

    path: Path
    located: Located


@dataclass(frozen=True)
class _Origin:
    """Which document of the chain supplied a merged value (``-k``: the k-th override of
    :attr:`Merged.overrides`, from 1); ``children`` for a merged mapping's entries."""

    doc: int
    children: dict[Hashable, _Origin] | None = None


@dataclass(frozen=True)
class Merged:
    """A scenario's extends chain (the named file first) merged into one document."""

    docs: tuple[_Document, ...]
    data: dict[str, Any]
    origin: _Origin
    overrides: tuple[tuple[Loc, Override], ...] = ()  # applied to ``data``, each at its location

    def _override_at(self, loc: Loc) -> Override | None:
        """The last override that set ``loc`` or a field containing it."""
        found = None
        for at, override in self.overrides:
            if loc[: len(at)] == at:
                found = override
        return found

    def where(self, loc: Loc, key: bool = False) -> tuple[str, int, int]:
        """(file, line, column) of the value at ``loc`` (of its key if ``key``), in the file that supplied it
        (an override: its origin, line 0 when it was not given in a file)."""
        override = self._override_at(loc)
        if override is not None:
            return (override.origin, override.line, override.column)
        node = self.origin
        for part in loc:
            if node.children is None or node.children.get(part) is None:
                break
            node = node.children[part]
        if node.doc < 0:  # a value an override set, copied by a controller's from:
            override = self.overrides[-node.doc - 1][1]
            return (override.origin, override.line, override.column)
        doc = self.docs[node.doc]
        return (str(doc.path), *doc.located.position(loc, key=key))

    def problem(self, loc: Loc, message: str, *, key: bool = False) -> Problem:
        return problem_at(self.where, loc, message, key=key)

    def robot_path(self) -> Path | None:
        """The robot file, relative to the file that defines ``robot:`` (None if it is not a path)."""
        robot = self.data.get("robot")
        if not isinstance(robot, str) or not robot:
            return None
        override = self._override_at(("robot",))
        if override is not None:
            return Path(os.path.normpath((override.base_dir or Path.cwd()) / robot))
        defined_in = self.docs[(self.origin.children or {})["robot"].doc]
        return Path(os.path.normpath(defined_in.path.parent / robot))


# -- public API ----------------------------------------------------------------------------------------


Overrides = Mapping[str, Any] | Sequence[Override] | None


class ScenarioChain:
    """A scenario file's extends chain, read and merged once; checked with any overrides as often as needed."""

    def __init__(self, path: str | os.PathLike[str], located: Located | None = None) -> None:
        """``located``: the named file already loaded (``spacectl validate`` reads a file once)."""
        self.path = Path(path)
        self._raw, self._removed = _merge_chain(self.path, located)
        self._plain: Merged | None = None
        self._robots: dict[Path, tuple[RobotFile, dict]] = {}

    def merged(self, overrides: Overrides = None) -> Merged:
        """The merged document with ``overrides`` applied, then every controller's ``from:`` followed (each
        problem with them raised)."""
        given = as_overrides(overrides)
        if not given:
            if self._plain is None:
                self._plain = _expanded(self._raw, self._removed)
            return self._plain
        return _expanded(*_overridden(self._raw, self._removed, given))

    def copies(self, name: str, key: str | None) -> set[str]:
        """The controllers whose setting ``key`` (None: any) an override of controller ``name`` reaches:
        ``name`` and those that copy it with ``from:`` without setting ``key`` themselves."""
        controllers = self._raw.data.get("controllers")
        return reuse.copies(controllers, self._removed, name, key) if isinstance(controllers, dict) else set()

    def document(self, overrides: Overrides = None) -> dict:
        """The merged, overridden document, its shape and robot file checked (not resolved: cheap)."""
        merged = self.merged(overrides)
        _check(merged, self._robots)
        return _document(merged, self._robots)

    def checked(self, merged: Merged) -> tuple[ScenarioFile | None, RobotFile | None, list[Problem]]:
        """The shape's and the robot file's problems of ``merged``, its sound sections and its robot."""
        return _checked(merged, self._robots)

    def resolved(self, merged: Merged) -> dict:
        """``merged`` self-contained: in the schema's field order, its robot file inline."""
        return _document(merged, self._robots)


def resolved_document(path: str | os.PathLike[str], overrides: Overrides = None) -> dict:
    """The scenario with every extends (then ``overrides``) applied, self-contained: no ``extends``, the robot
    inline.

    It depends only on the files' content, never on where they are. The document is checked as
    :func:`spacectl.scenario.load.load_scenario` does, up to (not including) resolving it against the
    robot: its shape and its robot.
    """
    return ScenarioChain(path).document(overrides)


def _document(merged: Merged, robots: RobotCache) -> dict:
    """The merged document in the schema's field order, its robot file inline (as read by the checks)."""
    order = {name: i for i, name in enumerate(ScenarioFile.model_fields)}
    document = dict(sorted(merged.data.items(), key=lambda item: order.get(item[0], len(order))))
    path = merged.robot_path()
    if path is not None:
        document["robot"] = copy.deepcopy(robots[path][1])
    return document


# -- the extends chain -----------------------------------------------------------------------------------


def _merge_chain(path: Path, located: Located | None = None) -> tuple[Merged, Removed]:
    """The chain merged, each disturbance entry's ``scale:`` applied (controllers' ``from:`` not yet: an
    override reaches the copies, :func:`_overridden`), and the controllers removed on the way."""
    docs = _load_chain(path, located)
    data: Any = _own(docs[-1].located.data)
    origin = _origin_of(data, len(docs) - 1)
    removed: Removed = {}  # controllers set to null on the way: still from: sources
    scaled = reuse.scaled_inherited(data, {}, origin, _reporter(docs[-1]))  # the root has nothing to scale
    problems = list(scaled[2]) if scaled else []
    for i in range(len(docs) - 2, -1, -1):
        child = _own(docs[i].located.data)
        removed.update(reuse.removed_controllers(child, data, origin))
        scaled = reuse.scaled_inherited(child, data, origin, _reporter(docs[i]))
        if scaled is None:
            data, origin = _merge(child, data, origin, i)
            continue
        entries, where, found = scaled  # disturbances: {scale: k}, the inherited list scaled
        data, origin = _merge({k: v for k, v in child.items() if k != "disturbances"}, data, origin, i)
        if not found:
            data["disturbances"], (origin.children or {})["disturbances"] = entries, where
        problems.extend(found)
    merged = Merged(tuple(docs), data, origin)
    data, found = reuse.expand_disturbances(data, merged.problem)
    problems.extend(found)
    if problems:  # with the controllers' problems, every one at once
        problems.extend(reuse.expand_controllers(data, origin, removed, merged.problem)[2])
        raise SpacectlFileError(sorted_problems(merged, problems))
    return Merged(tuple(docs), data, origin), removed


Removed = dict[str, tuple[Any, _Origin]]
"""Controllers removed (by ``null`` in an extending file or an override), by name: their settings and
origins as they stood, still sources of a ``from:``."""


def _overridden(raw: Merged, removed: Removed, overrides: Sequence[Override]) -> tuple[Merged, Removed]:
    """``raw`` (``from:`` not followed) with ``overrides`` applied, in order, as if the top file said them:
    each path as the expanded document has it, a controller set to null still a source. An override of a
    list item that a controller only copies with ``from:`` writes the copied list out in that controller."""
    data, origin, removed = copy.deepcopy(raw.data), raw.origin, dict(removed)
    applied: list[tuple[Loc, Override]] = []
    problems: list[Problem] = []
    for override in overrides:
        view = data  # the paths of controllers as from: expands them; only they differ
        if override.path.startswith("controllers"):
            view = reuse.expand_controllers(data, origin, removed, lambda loc, message: None)[0]
        try:
            loc = resolve_path(view, override.path, ScenarioFile)
        except ValueError as exc:
            problems.append(override.problem(override.path, str(exc)))
            continue
        controllers = data.get("controllers")
        if loc[:1] == ("controllers",) and len(loc) > 1 and isinstance(controllers, dict):
            own = controllers.get(loc[1])
            if len(loc) == 2 and override.value is None and own is not None:
                removed[loc[1]] = (own, _child(origin, loc))
            elif len(loc) == 3 and override.value is None and isinstance(own, dict) and "from" in own:
                own[loc[2]] = None  # as a file says it: the field removed from what from: copies
                applied.append((loc, override))
                origin = _marked(origin, loc, None, -len(applied))
                continue
            elif len(loc) > 3 and isinstance(own, dict) and loc[2] not in own:
                expanded = view["controllers"].get(loc[1]) if isinstance(view.get("controllers"), dict) else None
                copied = expanded.get(loc[2]) if isinstance(expanded, dict) else None
                if isinstance(copied, list):
                    own[loc[2]] = copy.deepcopy(copied)
        applied.append((set_at(data, loc, override.value), override))
        origin = _marked(origin, applied[-1][0], _value_at(data, applied[-1][0]), -len(applied))
    if problems:
        raise SpacectlFileError(problems)
    return dataclasses.replace(raw, data=data, origin=origin, overrides=tuple(applied)), removed


def _expanded(merged: Merged, removed: Removed) -> Merged:
    """``merged`` with every controller's ``from:`` followed; raises the problems with them."""
    data, origin, problems = reuse.expand_controllers(merged.data, merged.origin, removed, merged.problem)
    if problems:
        raise SpacectlFileError(sorted_problems(merged, problems))
    return dataclasses.replace(merged, data=data, origin=origin)


def _child(origin: _Origin, loc: Loc) -> _Origin | None:
    for part in loc:
        if origin.children is None or part not in origin.children:
            return None
        origin = origin.children[part]
    return origin


def _marked(origin: _Origin, loc: Loc, value: Any, doc: int) -> _Origin:
    """``origin`` with ``value`` at ``loc`` supplied by ``doc`` (an override), the nodes on the way kept."""
    if not loc:
        return _origin_of(value, doc)
    children = dict(origin.children or {})
    children[loc[0]] = _marked(children.get(loc[0]) or _Origin(origin.doc), loc[1:], value, doc)
    return dataclasses.replace(origin, children=children)


def _value_at(data: Any, loc: Loc) -> Any:
    for part in loc:
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def _reporter(doc: _Document) -> reuse.Report:
    """(loc, message) -> the problem at ``loc`` in ``doc`` (at the key for an unknown field)."""

    def where(loc: Loc, key: bool) -> tuple[str, int, int]:
        return (str(doc.path), *doc.located.position(loc, key=key))

    return lambda loc, message: problem_at(where, loc, message, key=message.startswith("unknown field"))


def _load_chain(path: Path, located: Located | None = None) -> list[_Document]:
    """The named file (``located`` if already loaded), then the file it extends, and so on; stops at the
    first problem (nothing to merge)."""
    docs = [_Document(path, located if located is not None else load_yaml(path))]
    expect_kind(docs[0].located, path, "scenario")
    seen = {_identity(path): path}
    while True:
        child = docs[-1]
        target = child.located.data.get("extends")
        if target is None:
            return docs
        parent = _extends_target(child, target, seen, len(docs))
        docs.append(_Document(parent, load_yaml(parent)))
        if file_kind(docs[-1].located.data) == "robot":
            line, column = child.located.position(("extends",))
            message = f"{target!r} is a robot file, not a scenario: a scenario names its robot file in 'robot:'"
            raise SpacectlFileError([Problem(str(child.path), line, column, "extends", message)])
        seen[_identity(parent)] = parent


def _extends_target(child: _Document, target: Any, seen: dict[Path, Path], depth: int) -> Path:
    """The file ``child`` extends, or raise the problem with its ``extends:``."""

    def fail(message: str) -> SpacectlFileError:
        line, column = child.located.position(("extends",))
        return SpacectlFileError([Problem(str(child.path), line, column, "extends", message)])

    if not isinstance(target, str) or not target.strip():
        raise fail("must be the path of a scenario file")
    parent = Path(os.path.normpath(child.path.parent / target))
    if not parent.is_file():
        reason = "is a directory" if parent.is_dir() else "not found"
        raise fail(f"scenario file {target!r} {reason} (looked for {parent})")
    if _identity(parent) in seen:
        cycle = [*list(seen.values())[list(seen).index(_identity(parent)) :], parent]
        raise fail(f"circular extends: {' -> '.join(p.name for p in cycle)}")
    if depth >= MAX_EXTENDS:
        raise fail(f"extends chain longer than {MAX_EXTENDS} files")
    return parent


def _identity(path: Path) -> Path:
    """The file itself, however it is named (symlinks, '..')."""
    return path.resolve()


def _own(data: dict[str, Any]) -> dict[str, Any]:
    """A document's own entries: ``extends`` is the chain, not part of the merged document."""
    return {k: v for k, v in data.items() if k != "extends"}


def _origin_of(value: Any, doc: int) -> _Origin:
    if isinstance(value, dict):
        return _Origin(doc, {k: _origin_of(v, doc) for k, v in value.items()})
    return _Origin(doc)


def _merge(child: Any, parent: Any, parent_origin: _Origin, doc: int) -> tuple[Any, _Origin]:
    """``child`` (document ``doc``) over ``parent``: mappings key by key, null removes, the rest replaces."""
    if not (isinstance(child, dict) and isinstance(parent, dict)):
        return child, _origin_of(child, doc)
    data, children = dict(parent), dict(parent_origin.children or {})
    for key, value in child.items():
        if value is None:
            data.pop(key, None)
            children.pop(key, None)
        elif key in data:
            data[key], children[key] = _merge(value, data[key], children[key], doc)
        else:
            data[key], children[key] = value, _origin_of(value, doc)
    return data, _Origin(doc, children)


# -- checks ----------------------------------------------------------------------------------------------


RobotCache = dict[Path, tuple[RobotFile, dict]]
"""Robot files read by a :class:`ScenarioChain`, by path: the validated model and the data as written."""


def _check(merged: Merged, robots: RobotCache | None = None) -> tuple[ScenarioFile, RobotFile]:
    """The merged document's shape and its robot file, every problem of both at once (``robots``: a cache)."""
    spec, robot, problems = _checked(merged, robots)
    if problems or spec is None or robot is None:
        raise SpacectlFileError(sorted_problems(merged, problems))
    return spec, robot


def _checked(
    merged: Merged, robots: RobotCache | None = None
) -> tuple[ScenarioFile | None, RobotFile | None, list[Problem]]:
    """The problems of the merged document's shape and of its robot file, the document's sound sections
    (:func:`~spacectl.files.errors.check_data`: unknown fields left out, invalid sections None) and the robot."""
    spec, problems = check_data(ScenarioFile, merged.data, merged.where)
    robot = None
    try:
        robot = _robot_file(merged, spec, {} if robots is None else robots)
    except SpacectlFileError as exc:
        problems.extend(exc.problems)
    return spec, robot, problems


def _robot_file(merged: Merged, spec: ScenarioFile | None, cache: RobotCache) -> RobotFile | None:
    """The robot's model: an inline robot's (checked with the scenario's shape, its cross-field checks
    here), or the robot file's (``cache``: by path); None if the shape check failed or ``robot:`` is neither."""
    if spec is not None and isinstance(spec.robot, RobotFile):
        problems = [merged.problem(("robot", *loc), message) for loc, message in spec.robot.semantic_problems()]
        if problems:
            raise SpacectlFileError(problems)
        return spec.robot
    path = merged.robot_path()
    if path is None:
        return None
    if path in cache:
        return cache[path][0]
    if not path.is_file():
        reason = "is a directory" if path.is_dir() else "not found"
        raise SpacectlFileError([merged.problem(("robot",), f"robot file {reason} (looked for {path})")])
    if is_tree_file(path):  # a URDF or MJCF file: the robot-file mapping it converts to is inlined
        imported = import_robot(path)
        cache[path] = (imported.spec, imported.data)
        return cache[path][0]
    located = load_yaml(path)
    cache[path] = (robot_from_located(located, path), located.data)
    return cache[path][0]


def sorted_problems(merged: Merged, problems: list[Problem]) -> list[Problem]:
    """Unique problems, file by file (the chain from the named file up, then the robot file), by position."""
    rank = {str(d.path): i for i, d in enumerate(merged.docs)}
    problems = [_as_override_problem(merged, p) for p in problems]
    unique = {(p.path, p.line, p.column, p.field, p.message): p for p in problems}
    return sorted(unique.values(), key=lambda p: (rank.get(p.path, len(rank)), p.line, p.column))


def _as_override_problem(merged: Merged, problem: Problem) -> Problem:
    """A problem placed at an override given outside a file (line 0), written as that override's."""
    if problem.line or not merged.overrides:
        return problem
    for _, override in merged.overrides:
        if override.origin == problem.path:
            return override.problem(problem.field, problem.message)
    return problem
