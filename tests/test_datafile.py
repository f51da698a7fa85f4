"""``pam.datafile``: the checks every input file gets, at their edges."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from pam.datafile import (
    MAX_DEPTH,
    DataFileError,
    iter_json_lines,
    load,
    parse_json,
    parse_yaml,
    read_text,
)


def test_yaml_numbers_and_booleans_are_yaml_1_2() -> None:
    data = parse_yaml(
        "a: 1e12\nb: 1E3\nc: .5e-3\nd: -2e+2\ne: 12\nf: 1.5\ng: on\nh: yes\ni: No\nj: true\n",
        "f.yaml",
    )
    assert data == {
        "a": 1e12,
        "b": 1000.0,
        "c": 0.0005,
        "d": -200.0,
        "e": 12,
        "f": 1.5,
        "g": "on",
        "h": "yes",
        "i": "No",
        "j": True,
    }
    assert isinstance(data["e"], int) and isinstance(data["b"], float)
    assert parse_yaml("v: 1.0.0\nw: e3\nx: 1e\n", "f.yaml") == {"v": "1.0.0", "w": "e3", "x": "1e"}


@pytest.mark.parametrize(
    ("yaml_text", "json_text", "field", "shown"),
    [
        ("a: {b: [1, .nan]}\n", '{"a": {"b": [1, NaN]}}', "a.b[1]", "nan"),
        ("a: -.inf\n", '{"a": -Infinity}', "a", "-inf"),
        ("a: [0, 1e999]\n", '{"a": [0, 1e999]}', "a[1]", "inf"),
    ],
)
def test_numbers_must_be_finite_with_the_field_named(
    yaml_text: str, json_text: str, field: str, shown: str
) -> None:
    with pytest.raises(DataFileError) as err:
        parse_yaml(yaml_text, "f.yaml")
    assert str(err.value) == f"f.yaml: {field}: must be a finite number, got {shown}"
    with pytest.raises(DataFileError) as err:
        parse_json(json_text, "f.json")
    assert str(err.value) == f"f.json: {field}: must be a finite number, got {shown}"


def test_depth_limit_is_exact_for_json_and_yaml() -> None:
    ok, deep = "[" * MAX_DEPTH + "]" * MAX_DEPTH, "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1)
    assert parse_json(ok, "f.json") and parse_yaml(ok, "f.yaml")
    for parse, name in ((parse_json, "f.json"), (parse_yaml, "f.yaml")):
        with pytest.raises(DataFileError, match="nested deeper than 32 levels"):
            parse(deep, name)
    # Brackets inside strings are not nesting.
    assert parse_json(json.dumps({"a": "[" * 100}), "f.json") == {"a": "[" * 100}


def test_a_very_deep_file_is_refused_fast() -> None:
    # PyYAML's scanner slows sharply with depth (50,000 brackets take minutes) and its
    # composer recurses: the limit is enforced in the scanner, at the 33rd level.
    start = time.perf_counter()
    for parse, name in ((parse_yaml, "f.yaml"), (parse_json, "f.json")):
        with pytest.raises(DataFileError, match="nested deeper"):
            parse("[" * 200_000 + "]" * 200_000, name)
    with pytest.raises(DataFileError, match=r"f\.yaml:34: nested deeper"):
        parse_yaml("a:\n" + "".join("  " * i + "-\n" for i in range(1, 2000)), "f.yaml")
    assert time.perf_counter() - start < 2.0


def test_text_is_utf8_and_bounded(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_bytes(b"\xef\xbb\xbfa: 1\n")  # a byte-order mark is fine
    assert load(path) == {"a": 1}
    path.write_bytes(b"a: 1\nb: \xff\n")
    with pytest.raises(DataFileError, match=r"f\.yaml:2: not UTF-8 text \(byte 0xff\)"):
        read_text(path)
    path.write_bytes(b"a: 1\n" + b" " * 100)
    with pytest.raises(DataFileError, match="larger than the 64 bytes"):
        read_text(path, max_bytes=64)


def test_json_lines_name_the_line(tmp_path: Path) -> None:
    path = tmp_path / "e.jsonl"
    path.write_text('{"a": 1}\n\n{"a": 2}\n{"a": NaN}\n')
    records = iter_json_lines(path)
    assert next(records) == (1, {"a": 1}) and next(records) == (3, {"a": 2})
    with pytest.raises(DataFileError, match=r"e\.jsonl:4: a: must be a finite number, got nan"):
        next(records)
    path.write_text('{"a": 1}\n{"a": [\n')
    with pytest.raises(DataFileError, match=r"e\.jsonl:2: not valid JSON"):
        list(iter_json_lines(path))


def test_duplicate_keys_and_alias_bombs_are_refused() -> None:
    with pytest.raises(DataFileError, match=r"f\.yaml:3: duplicate key 'a'"):
        parse_yaml("a: 1\nb: 2\na: 3\n", "f.yaml")
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 10)}]\n" for i in range(8)
    )
    with pytest.raises(DataFileError, match="more than 1000000 values"):
        parse_yaml(bomb, "f.yaml")
    assert parse_yaml("a: &a {x: 1}\nb: {<<: *a, y: 2}\n", "f.yaml")["b"] == {"x": 1, "y": 2}
