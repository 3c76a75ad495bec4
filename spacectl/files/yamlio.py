"""Safe YAML loading that remembers where every value came from, and the YAML dump that reads back the same.

The file is composed (not constructed) with ruamel.yaml, so no tag can ever instantiate an object; the
node graph is then checked (explicit tags, duplicate keys, non-scalar keys, merge keys, alias expansion
size) and turned into plain dicts, lists and scalars, next to a tree of 1-based (line, column) positions
that :class:`Located` looks locations up in.
"""

from __future__ import annotations

import io
import os
import re
import warnings
from collections.abc import Hashable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.composer import Composer, MaxDepthExceededError
from ruamel.yaml.constructor import SafeConstructor
from ruamel.yaml.error import MantissaNoDotYAML1_1Warning, MarkedYAMLError, YAMLError
from ruamel.yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from ruamel.yaml.reader import ReaderError
from ruamel.yaml.resolver import VersionedResolver

from .errors import Problem, SpacectlFileError

__all__ = [
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "Located",
    "dump_yaml",
    "load_yaml",
    "parse_yaml",
    "parse_yaml_bytes",
]

MAX_FILE_BYTES = 1024 * 1024  # a scenario is a few kB; the pure-Python scanner reads about 1 MB/s
MAX_NODES = 20_000  # nodes composed, and nodes after alias expansion (an alias counted each time it is used)
MAX_DEPTH = 100  # nesting levels

Loc = tuple[Hashable, ...]
Pos = tuple[int, int]

_STD = "tag:yaml.org,2002:"
_MERGE = _STD + "merge"
_ROOT = "<root>"
_LINE_BREAK = re.compile("\r\n|[\n\r\x85\u2028\u2029]")


@dataclass(frozen=True)
class _Tree:
    """Position of one node and, for collections, of its children (mapping entries keep the key's too)."""

    pos: Pos
    entries: dict[Hashable, tuple[Pos, _Tree]] | None = None
    items: tuple[_Tree, ...] | None = None


@dataclass(frozen=True)
class Located:
    """Plain data loaded from YAML plus the source position of every key and value in it."""

    data: Any
    tree: _Tree = field(repr=False)

    def position(self, loc: Sequence[Hashable], *, key: bool = False) -> Pos:
        """1-based (line, column) of the value at ``loc`` (of its key if ``key``).

        Falls back to the deepest existing ancestor, e.g. a missing field -> the mapping that lacks it.
        """
        node = self.tree
        for depth, part in enumerate(loc):
            if node.entries is not None and isinstance(part, Hashable) and part in node.entries:
                key_pos, node = node.entries[part]
                if key and depth == len(loc) - 1:
                    return key_pos
            elif node.items is not None and _is_index(part) and 0 <= part < len(node.items):
                node = node.items[part]
            else:
                break
        return node.pos


def load_yaml(path: str | os.PathLike[str]) -> Located:
    """Load one YAML file whose top level is a mapping; raise :class:`SpacectlFileError` on any problem."""
    shown = os.fspath(path)
    return parse_yaml(_read_text(Path(path), shown), shown)


def parse_yaml(text: str, path: str = "<string>") -> Located:
    """Parse YAML text as :func:`load_yaml` does; ``path`` is only used in problem reports."""
    root, tags, version = _compose(text, path)
    if root is None:
        raise _fail(path, (1, 1), _ROOT, "file is empty: expected a mapping")
    if not isinstance(root, MappingNode):
        what = "a list" if isinstance(root, SequenceNode) else "a single value"
        raise _fail(path, _pos(root), _ROOT, f"the document must be a mapping, not {what}")
    return _Builder(path, tags, version).build(root)


def parse_yaml_bytes(raw: bytes, path: str) -> Located:
    """Parse a file's bytes (read already, up to ``MAX_FILE_BYTES + 1`` of them) as :func:`load_yaml` does."""
    return parse_yaml(_decoded(raw, path), path)


def dump_yaml(document: dict) -> str:
    """A document as YAML 1.2 that :func:`spacectl.files.yamlio.load_yaml` reads back to the same data."""
    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = None  # innermost lists and mappings in flow style: kp: [1.0, 2.0]
    yaml.sort_base_mapping_type_on_output = False
    yaml.width = 120
    yaml.representer.ignore_aliases = lambda _data: True  # values shared in memory (from:) written out in full
    out = io.StringIO()
    yaml.dump(document, out)
    return out.getvalue()


# -- reading and composing ---------------------------------------------------------------------------


def _read_text(path: Path, shown: str) -> str:
    if not path.is_file():
        if path.is_dir():
            reason = "file not found (it is a directory)"
        elif path.exists():
            reason = "not a regular file"
        else:
            reason = "file not found"
        raise _fail(shown, (1, 1), _ROOT, reason)
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise _fail(shown, (1, 1), _ROOT, f"cannot read file ({exc.strerror or exc})") from None
    return _decoded(raw, shown)


def _decoded(raw: bytes, shown: str) -> str:
    if len(raw) > MAX_FILE_BYTES:
        raise _fail(shown, (1, 1), _ROOT, f"file too large (limit {MAX_FILE_BYTES // 2**20} MiB)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        prefix = raw[: exc.start].decode("utf-8")
        reason = f"not valid UTF-8 (byte 0x{raw[exc.start]:02x})"
        raise _fail(shown, _text_pos(prefix, len(prefix)), _ROOT, reason) from None
    return text.removeprefix("\ufeff")


class _TooManyNodesError(Exception):
    """Raised by the composer at the first node past :data:`MAX_NODES`."""

    def __init__(self, mark: Any) -> None:
        super().__init__(mark)
        self.mark = mark


class _Composer(Composer):
    """ruamel's composer, also noting which nodes carried an explicit tag (their tag alone cannot tell)."""

    def __init__(self, loader: Any = None) -> None:
        super().__init__(loader)
        self.warn_double_anchors = False  # redefining an anchor is legal YAML
        self.explicit_tags: dict[int, str] = {}
        self.count = 0
        self.version: tuple[int, int] = (1, 2)

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.parser.peek_event()
        self.count += 1
        if self.count > MAX_NODES:  # stop composing at once: the cost of a file is bounded by the limit
            raise _TooManyNodesError(event.start_mark)
        tag = getattr(event, "ctag", None)
        node = super().compose_node(parent, index)
        if tag is not None:
            self.explicit_tags[id(node)] = str(tag)
        if parent is None:
            self.version = tuple(self.resolver.processing_version)
        return node


def _compose(text: str, path: str) -> tuple[Node | None, dict[int, str], tuple[int, int]]:
    yaml = YAML(typ="rt")
    yaml.Composer = _Composer
    yaml.max_depth = MAX_DEPTH
    try:
        root = yaml.compose(text)
    except _TooManyNodesError as exc:
        raise _fail(path, _mark_pos(exc.mark), _ROOT, f"too many values (more than {MAX_NODES} nodes)") from None
    except MaxDepthExceededError as exc:
        raise _fail(path, _mark_pos(exc.problem_mark), _ROOT, f"nested more than {MAX_DEPTH} levels deep") from None
    except MarkedYAMLError as exc:
        raise _fail(path, _error_pos(exc), _ROOT, f"invalid YAML: {_error_text(exc)}") from None
    except ReaderError as exc:
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        reason = f"invalid YAML: character U+{code:04X} is not allowed"
        raise _fail(path, _text_pos(text, exc.position), _ROOT, reason) from None
    except YAMLError as exc:
        raise _fail(path, (1, 1), _ROOT, f"invalid YAML: {exc}") from None
    except RecursionError:
        raise _fail(path, (1, 1), _ROOT, "nested too deeply") from None
    composer: _Composer = yaml.composer
    return root, composer.explicit_tags, composer.version


def _error_text(exc: MarkedYAMLError) -> str:
    if exc.problem == "but found another document":
        return "found a second document ('---'); a file holds exactly one"
    text = exc.problem or exc.context or "syntax error"
    if exc.problem and exc.context:
        where, problem_at = exc.context_mark, exc.problem_mark
        elsewhere = where is not None and (problem_at is None or where.line != problem_at.line)
        text += f" ({exc.context} at line {where.line + 1})" if elsewhere else f" ({exc.context})"
    return text


def _error_pos(exc: MarkedYAMLError) -> Pos:
    mark = exc.problem_mark or exc.context_mark
    return (1, 1) if mark is None else _mark_pos(mark)


# -- checking and building ---------------------------------------------------------------------------


class _Builder:
    """Checks a composed node graph, then builds the plain data and the position tree from it."""

    def __init__(self, path: str, tags: dict[int, str], version: tuple[int, int]) -> None:
        self.path = path
        self.tags = tags
        self.constructor = _Scalars(version)
        self.problems: list[Problem] = []
        self.scalars: dict[int, Any] = {}
        self.seen: set[int] = set()
        self.sizes: dict[int, int] = {}
        self.trees: dict[int, _Tree] = {}

    def build(self, root: MappingNode) -> Located:
        try:
            self._check(root, ())
            self._check_size(root)
        except RecursionError:
            self._report((), root, "nested too deeply")
        if self.problems:
            self.problems.sort(key=lambda p: (p.line, p.column))
            raise SpacectlFileError(self.problems)
        return Located(self._data(root), self._tree(root))

    def _report(self, loc: Loc, node: Node, message: str, pos: Pos | None = None) -> None:
        self.problems.append(Problem(self.path, *(pos or _pos(node)), _dotted(loc), message))

    # Pass 1: every distinct node once (aliases are not expanded).

    def _check(self, node: Node, loc: Loc) -> None:
        if id(node) in self.seen:
            return
        self.seen.add(id(node))
        tag = self.tags.get(id(node))
        if tag is not None:
            self._report(loc, node, f"explicit YAML tags are not allowed (found {_short_tag(tag)})")
        if isinstance(node, ScalarNode):
            if tag is None:
                self._convert(node, loc)
        elif isinstance(node, SequenceNode):
            for i, item in enumerate(node.value):
                self._check(item, (*loc, i))
        else:
            self._check_mapping(node, loc)

    def _convert(self, node: ScalarNode, loc: Loc) -> None:
        try:
            self.scalars[id(node)] = self.constructor.scalar(node)
        except ValueError:
            kind = str(node.tag).removeprefix(_STD)
            if kind == "int" and len(node.value) > 1000:
                self._report(loc, node, "integer has too many digits")
            else:
                self._report(loc, node, f"cannot read {node.value[:40]!r} as {kind}")

    def _check_mapping(self, node: MappingNode, loc: Loc) -> None:
        first: dict[Hashable, Node] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode):
                self._report(loc, key_node, "mapping keys must be plain values, not lists or mappings")
                continue
            self._check(key_node, loc)
            if id(key_node) not in self.scalars:
                continue
            key = self.scalars[id(key_node)]
            if key in first:
                line = _pos(first[key])[0]
                self._report((*loc, key), key_node, f"duplicate key (first defined at line {line})")
                continue
            first[key] = key_node
            if _is_merge(key_node) and not _merge_sources(value_node):
                self._report((*loc, key), value_node, "a '<<' merge needs a mapping or a list of mappings")
            self._check(value_node, (*loc, key))

    # Pass 2: the expanded size, counting every use of an alias (and catching recursive ones).

    def _check_size(self, root: Node) -> None:
        limit = MAX_NODES
        if self._size(root, (), limit, set()) <= limit:
            return
        node, loc = root, ()
        while True:
            big = next(
                ((n, c) for n, c in _children(node, loc, self.scalars) if self.sizes.get(id(n), 0) > limit),
                None,
            )
            if big is None:
                break
            node, loc = big
        self._report(loc, node, f"alias expansion too large (more than {MAX_NODES} nodes)")

    def _size(self, node: Node, loc: Loc, limit: int, active: set[int]) -> int:
        if id(node) in self.sizes:
            return self.sizes[id(node)]
        if id(node) in active:
            self._report(loc, node, "recursive alias: a node cannot contain itself")
            return 0
        active.add(id(node))
        total = 1
        for child, child_loc in _children(node, loc, self.scalars):
            total = min(limit + 1, total + self._size(child, child_loc, limit, active))
        active.discard(id(node))
        self.sizes[id(node)] = total
        return total

    # Pass 3: build (only once the graph is known to be sound and small enough).

    def _data(self, node: Node) -> Any:
        if isinstance(node, ScalarNode):
            return self.scalars[id(node)]
        if isinstance(node, SequenceNode):
            return [self._data(item) for item in node.value]
        return {self.scalars[id(k)]: self._data(v) for k, v in _entries(node, self.scalars)}

    def _tree(self, node: Node) -> _Tree:
        tree = self.trees.get(id(node))
        if tree is None:
            if isinstance(node, ScalarNode):
                tree = _Tree(_pos(node))
            elif isinstance(node, SequenceNode):
                tree = _Tree(_pos(node), items=tuple(self._tree(item) for item in node.value))
            else:
                entries = {self.scalars[id(k)]: (_pos(k), self._tree(v)) for k, v in _entries(node, self.scalars)}
                tree = _Tree(_pos(node), entries=entries)
            self.trees[id(node)] = tree
        return tree


def _children(node: Node, loc: Loc, scalars: dict[int, Any]) -> Iterator[tuple[Node, Loc]]:
    if isinstance(node, SequenceNode):
        for i, item in enumerate(node.value):
            yield item, (*loc, i)
    elif isinstance(node, MappingNode):
        for key_node, value_node in node.value:
            yield key_node, loc
            yield value_node, (*loc, scalars.get(id(key_node), "?"))


def _entries(node: MappingNode, scalars: dict[int, Any]) -> list[tuple[ScalarNode, Node]]:
    """A checked mapping's (key, value) nodes with '<<' merges applied: own keys win, then earlier merges."""
    own = [(k, v) for k, v in node.value if not _is_merge(k)]
    merged: list[tuple[ScalarNode, Node]] = []
    for key_node, value_node in node.value:
        if _is_merge(key_node):
            for source in _merge_sources(value_node) or ():
                merged.extend(_entries(source, scalars))
    result: dict[Hashable, tuple[ScalarNode, Node]] = {}
    for key_node, value_node in own + merged:
        result.setdefault(scalars[id(key_node)], (key_node, value_node))
    return list(result.values())


def _is_merge(node: Node) -> bool:
    return isinstance(node, ScalarNode) and str(node.tag) == _MERGE


def _merge_sources(node: Node) -> list[MappingNode] | None:
    if isinstance(node, MappingNode):
        return [node]
    if isinstance(node, SequenceNode) and all(isinstance(item, MappingNode) for item in node.value):
        return list(node.value)
    return None


# -- scalars ----------------------------------------------------------------------------------------


class _Scalars(SafeConstructor):
    """ruamel's own safe constructor, applied to the implicitly resolved plain scalars only (explicit tags
    are refused before it runs) under the document's YAML version; timestamps stay strings (pydantic parses
    them if needed)."""

    def __init__(self, version: tuple[int, int]) -> None:
        super().__init__()
        self._resolver = VersionedResolver(version=version)

    @property
    def resolver(self) -> VersionedResolver:
        return self._resolver

    def scalar(self, node: ScalarNode) -> Any:
        """The Python value of ``node``: None, bool, int or float by its resolved tag, else its text."""
        construct = _CONSTRUCTED.get(str(node.tag))
        if construct is None:  # ruamel's composer marks each fold of a folded (>) scalar with a BEL: not text
            return node.value.replace("\a", "") if node.style == ">" else node.value
        with warnings.catch_warnings():  # 1.1's '1e3' (no dot in the mantissa) is read as a float, quietly
            warnings.simplefilter("ignore", MantissaNoDotYAML1_1Warning)
            return construct(self, node)


_CONSTRUCTED = {
    _STD + kind: getattr(SafeConstructor, f"construct_yaml_{kind}") for kind in ("null", "bool", "int", "float")
}


# -- helpers ----------------------------------------------------------------------------------------


def _is_index(part: Any) -> bool:
    return isinstance(part, int) and not isinstance(part, bool)


def _pos(node: Node) -> Pos:
    return _mark_pos(node.start_mark)


def _mark_pos(mark: Any) -> Pos:
    return (mark.line + 1, mark.column + 1)


def _text_pos(text: str, index: int) -> Pos:
    breaks = list(_LINE_BREAK.finditer(text, 0, index))
    start = breaks[-1].end() if breaks else 0
    return (len(breaks) + 1, index - start + 1)


def _short_tag(tag: str) -> str:
    return "!!" + tag.removeprefix(_STD) if tag.startswith(_STD) else tag


def _dotted(loc: Loc) -> str:
    return ".".join(str(part) for part in loc) if loc else _ROOT


def _fail(path: str, pos: Pos, where: str, message: str) -> SpacectlFileError:
    return SpacectlFileError([Problem(path, pos[0], pos[1], where, message)])
