"""The JSON-Schema subset validator: literal inputs, literal messages."""

from __future__ import annotations

from pam.schema import SchemaValidator

SCHEMA = {
    "type": "object",
    "required": ["a"],
    "additionalProperties": False,
    "properties": {
        "a": {"type": "integer", "minimum": 1},
        "b": {"type": "array", "items": {"$ref": "#/$defs/item"}},
        "c": {"anyOf": [{"type": "string", "description": "a name"}, {"$ref": "#/$defs/item"}]},
        "d": {"type": "object", "additionalProperties": {"type": "number"}},
    },
    "$defs": {
        "item": {"type": "object", "required": ["x"], "properties": {"x": {"enum": ["p", "q"]}}}
    },
}


def _messages(value) -> list[str]:
    return [str(i) for i in SchemaValidator(SCHEMA).issues(value)]


def test_valid_document_has_no_issues() -> None:
    assert _messages({"a": 2, "b": [{"x": "p"}], "c": "name", "d": {"k": 1.5}}) == []


def test_each_keyword_reports_path_and_expectation() -> None:
    assert _messages({}) == ["a: required field is missing"]
    assert _messages({"a": 0}) == ["a: expected a number >= 1, got 0"]
    assert _messages({"a": True}) == ["a: expected an integer, got True"]
    assert _messages({"a": 1, "e": 1}) == ["e: unknown field; expected one of a, b, c, d"]
    assert _messages({"a": 1, "b": [{"x": "p"}, {"x": "r"}]}) == [
        "b[1].x: expected one of 'p', 'q', got 'r'"
    ]
    assert _messages({"a": 1, "c": {"x": "z"}}) == ["c.x: expected one of 'p', 'q', got 'z'"]
    assert _messages({"a": 1, "c": 3}) == ["c: expected a name or object, got 3"]
    assert _messages({"a": 1, "d": {"k": "v"}}) == ["d.k: expected a number, got 'v'"]
