"""spacectl.files.yamlio: safe YAML loading with positions."""

from __future__ import annotations

import math
import pickle
import warnings
from pathlib import Path

import pytest

from spacectl.files import yamlio
from spacectl.files.errors import Problem, SpacectlFileError
from spacectl.files.yamlio import MAX_FILE_BYTES, MAX_NODES, Located, load_yaml, parse_yaml

BOMB = "\n".join(
    [
        "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]",
        *(f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]" for p, n in zip("abcdefgh", "bcdefghi", strict=True)),
        "",
    ]
)


def problems(text: str) -> list[str]:
    """The problems parse_yaml reports, as 'line:column: field: message'."""
    with pytest.raises(SpacectlFileError) as info:
        parse_yaml(text, "f.yaml")
    return [str(p).removeprefix("f.yaml:") for p in info.value.problems]


def test_plain_data_and_positions() -> None:
    doc = parse_yaml("a: 1\nb:\n  c: [x, {d: 2.5}]\n  e: null\n")
    assert doc.data == {"a": 1, "b": {"c": ["x", {"d": 2.5}], "e": None}}
    assert doc.position(("a",)) == (1, 4)
    assert doc.position(("a",), key=True) == (1, 1)
    assert doc.position(("b", "c", 1, "d")) == (3, 14)
    assert doc.position(("b", "e"), key=True) == (4, 3)
    assert doc.position(()) == (1, 1)


def test_position_falls_back_to_deepest_existing_ancestor() -> None:
    doc = parse_yaml("a: 1\nb:\n  c: [x, {d: 2}]\n")
    assert doc.position(("b", "missing")) == (3, 3)  # the mapping that lacks the field
    assert doc.position(("b", "c", 7)) == (3, 6)  # index out of range -> the list
    assert doc.position(("b", "c", 1, "zz", 3)) == (3, 10)
    assert doc.position(("a", "below_a_scalar")) == (1, 4)
    assert doc.position(("nope",)) == (1, 1)


def test_standard_implicit_scalars() -> None:
    text = "v: [0o17, 0x1F, 017, 1_000, -3, 1.5e3, .5, .nan, -.inf, 1e400,\n  true, False, ~, yes, '1', 2024-01-01]\n"
    v = parse_yaml(text).data["v"]
    assert v[:7] == [15, 31, 17, 1000, -3, 1500.0, 0.5]
    assert math.isnan(v[7]) and v[8] == -math.inf and v[9] == math.inf
    assert v[10:] == [True, False, None, "yes", "1", "2024-01-01"]
    assert [type(x) for x in v[:5]] == [int] * 5


def test_a_folded_scalar_is_its_text_only() -> None:
    # ruamel's composer marks every fold of a ">" scalar with a BEL (U+0007): it must not reach the data
    data = parse_yaml("why: >-\n  one\n  two\n\n  three\nlit: |\n  a\n  b\n").data
    assert data == {"why": "one two\nthree", "lit": "a\nb\n"}


def test_yaml_1_1_directive_is_honoured() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 1.1's dot-less mantissa ('1e3') is read quietly, no warning shown
        doc = parse_yaml("%YAML 1.1\n---\nv: [017, yes, 1:30, -1:30.5, 1e3, off]\n")
    assert doc.data == {"v": [15, True, 90, -90.5, 1000.0, False]}


def test_small_anchors_aliases_and_merges_are_fine() -> None:
    doc = parse_yaml("l: &l {mass: 1, zz: 2}\nm:\n  <<: *l\n  zz: 3\nn: *l\n")
    assert doc.data == {"l": {"mass": 1, "zz": 2}, "m": {"zz": 3, "mass": 1}, "n": {"mass": 1, "zz": 2}}
    assert doc.data["n"] is not doc.data["l"]  # aliases are expanded, not shared
    assert doc.position(("m", "mass")) == (1, 14)  # merged values point where they are written
    assert doc.position(("m", "zz")) == (4, 7)


def test_syntax_error() -> None:
    assert problems("a: [1, 2\nb: 3\n") == [
        "2:2: <root>: invalid YAML: expected ',' or ']', but got ':' (while parsing a flow sequence at line 1)"
    ]
    assert problems("a: b: c\n") == ["1:5: <root>: invalid YAML: mapping values are not allowed here"]


def test_duplicate_keys_are_all_reported() -> None:
    assert problems("a: 1\nb:\n  c: 1\n  c: 2\na: 3\n") == [
        "4:3: b.c: duplicate key (first defined at line 3)",
        "5:1: a: duplicate key (first defined at line 1)",
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "a: !!python/object:os.system {x: 1}\n",
            "1:4: a: explicit YAML tags are not allowed (found !!python/object:os.system)",
        ),
        (
            "a: !!python/object/apply:os.system [ls]\n",
            "1:4: a: explicit YAML tags are not allowed (found !!python/object/apply:os.system)",
        ),
        ("a:\n  b: !foo 3\n", "2:6: a.b: explicit YAML tags are not allowed (found !foo)"),
        ("a: !!str 3\n", "1:4: a: explicit YAML tags are not allowed (found !!str)"),
        ("a: ! 3\n", "1:4: a: explicit YAML tags are not allowed (found !)"),
        ("--- !!map\na: 1\n", "1:5: <root>: explicit YAML tags are not allowed (found !!map)"),
    ],
)
def test_explicit_tags_are_rejected(text: str, expected: str) -> None:
    assert problems(text) == [expected]


def test_alias_bomb_is_rejected_without_expanding() -> None:
    assert problems(BOMB) == [f"5:4: e: alias expansion too large (more than {MAX_NODES} nodes)"]


@pytest.mark.parametrize(
    "limit", [pytest.param(MAX_NODES, marks=pytest.mark.slow, id="the shipped limit"), pytest.param(300, id="300")]
)
def test_composing_stops_at_the_first_node_past_the_limit(limit: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """A long list is refused where it crosses the limit, without reading the rest of the file (the
    shipped limit's 20,000 nodes take seconds to scan, so the fast tier checks the same rule at 300)."""
    monkeypatch.setattr(yamlio, "MAX_NODES", limit)
    text = "items:\n" + "".join(f"  - {i}\n" for i in range(limit + 10))
    # nodes: the root mapping, the key, the list, then its items: item k is node k + 4, on line k + 2
    first_past = limit + 1 - 4
    assert problems(text) == [f"{first_past + 2}:5: <root>: too many values (more than {limit} nodes)"]
    parse_yaml("items:\n" + "".join(f"  - {i}\n" for i in range(limit - 3)))  # exactly at the limit


def test_file_over_the_size_limit_is_refused_unread(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("name: x\n" + "#" * MAX_FILE_BYTES + "\n")
    with pytest.raises(SpacectlFileError) as info:
        load_yaml(path)
    assert str(info.value) == f"{path}:1:1: <root>: file too large (limit {MAX_FILE_BYTES // 2**20} MiB)"


def test_recursive_alias_is_rejected() -> None:
    assert problems("a: &a [1, *a]\n") == ["1:4: a.1: recursive alias: a node cannot contain itself"]
    assert problems("a: &a {x: 1, <<: *a}\n") == ["1:4: a.<<: recursive alias: a node cannot contain itself"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "1:1: <root>: file is empty: expected a mapping"),
        ("# only a comment\n", "1:1: <root>: file is empty: expected a mapping"),
        ("- 1\n- 2\n", "1:1: <root>: the document must be a mapping, not a list"),
        ("\nhello\n", "2:1: <root>: the document must be a mapping, not a single value"),
        (
            "a: 1\n---\nb: 2\n",
            "2:1: <root>: invalid YAML: found a second document ('---'); a file holds exactly one",
        ),
        ("a: 1\nb: x\x07\n", "2:5: <root>: invalid YAML: character U+0007 is not allowed"),
        ("a: " + "[" * 200 + "]" * 200 + "\n", "1:103: <root>: nested more than 100 levels deep"),
        ("? [a, b]\n: 1\n", "1:3: <root>: mapping keys must be plain values, not lists or mappings"),
        ("a:\n  <<: 3\n", "2:7: a.<<: a '<<' merge needs a mapping or a list of mappings"),
        ("a: " + "9" * 5000 + "\n", "1:4: a: integer has too many digits"),
        ("a: *nope\n", "1:4: <root>: invalid YAML: found undefined alias 'nope'"),
    ],
)
def test_other_rejections(text: str, expected: str) -> None:
    assert problems(text) == [expected]


def test_load_yaml_reads_files(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    path.write_bytes("\ufeffname: caf\u00e9\n".encode())
    doc = load_yaml(path)
    assert isinstance(doc, Located)
    assert doc.data == {"name": "caf\u00e9"}
    assert doc.position(("name",)) == (1, 7)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    for path, reason in [
        (tmp_path / "nope.yaml", "file not found"),
        (tmp_path, "file not found (it is a directory)"),
    ]:
        with pytest.raises(SpacectlFileError) as info:
            load_yaml(path)
        assert str(info.value) == f"{path}:1:1: <root>: {reason}"


def test_non_utf8_bytes(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"name: ok\ndescription: caf\xe9\n")
    with pytest.raises(SpacectlFileError) as info:
        load_yaml(path)
    assert str(info.value) == f"{path}:2:17: <root>: not valid UTF-8 (byte 0xe9)"


def test_error_carries_every_problem() -> None:
    err = SpacectlFileError([Problem("f", 1, 2, "a", "x"), Problem("f", 3, 4, "<root>", "y")])
    assert str(err) == "f:1:2: a: x\nf:3:4: <root>: y"
    assert len(err.problems) == 2


def test_error_survives_pickling() -> None:
    err = SpacectlFileError([Problem("f", 1, 2, "a", "x")])
    again = pickle.loads(pickle.dumps(err))
    assert again.problems == err.problems
    assert str(again) == "f:1:2: a: x"
