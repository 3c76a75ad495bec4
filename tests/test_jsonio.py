"""spacectl.files.jsonio: strict JSON read at C speed, problems located on demand."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from spacectl.files.errors import SpacectlFileError
from spacectl.files.jsonio import load_json, parse_json

TEXT = '{\n  "a": {"b": [1, 2, {"c": "x"}]},\n  "d": "y"\n}\n'


def _problem(text: str) -> str:
    with pytest.raises(SpacectlFileError) as info:
        parse_json(text, "f.json")
    [problem] = info.value.problems
    return str(problem)


def test_positions_of_values_and_keys() -> None:
    located = parse_json(TEXT)
    assert located.data == {"a": {"b": [1, 2, {"c": "x"}]}, "d": "y"}
    assert located.position(("a", "b", 2, "c")) == (2, 27)
    assert located.position(("a", "b", 2, "c"), key=True) == (2, 22)
    assert located.position(("d",), key=True) == (3, 3)
    assert located.position(("a", "missing")) == (2, 8)  # the object that lacks it
    assert located.position(()) == (1, 1)


def test_syntax_duplicates_and_the_top_level_are_located() -> None:
    assert _problem('{\n  "a": }\n') == "f.json:2:8: <root>: invalid JSON: Expecting value"
    assert _problem('{"a": {"b": 1, "c": [{"d": 1, "d": 2}]}}') == "f.json:1:31: a.c.0.d: duplicate key"
    assert _problem("[1, 2]") == "f.json:1:1: <root>: the document must be a JSON object"


def test_non_finite_numbers_are_read_as_floats_for_the_schema_to_refuse() -> None:
    data = parse_json('{"a": NaN, "b": -Infinity}').data
    assert math.isnan(data["a"]) and data["b"] == -math.inf


def test_the_size_limit_is_the_callers(tmp_path: Path) -> None:
    path = tmp_path / "big.json"
    path.write_text('{"a": "' + "x" * 2000 + '"}', encoding="utf-8")
    assert load_json(path, 4096).data["a"] == "x" * 2000
    with pytest.raises(SpacectlFileError, match="file too large"):
        load_json(path, 1000)
    with pytest.raises(SpacectlFileError, match="file not found"):
        load_json(tmp_path / "none.json", 1000)
