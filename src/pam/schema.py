"""A small JSON-Schema validator for the subset the routine schema uses.

The routine format is described by ``pam/data/routines/routine.schema.json`` (usable by
editors too). ``jsonschema`` is not a dependency, so this module checks the keywords that
file uses: ``type``, ``properties``, ``required``, ``additionalProperties`` (bool or
schema), ``items``, ``enum``, ``minimum``, ``exclusiveMinimum``, ``maximum``,
``minItems``, ``minLength``, ``pattern``, ``anyOf`` and local ``$ref``. Each problem is
reported with the field path (``phases[2].steps[0].duration``) and what was expected.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

_TYPES: dict[str, tuple[type, ...]] = {
    "object": (dict,),
    "array": (list,),
    "string": (str,),
    "integer": (int,),
    "number": (int, float),
    "boolean": (bool,),
    "null": (type(None),),
}


@dataclass(frozen=True)
class SchemaIssue:
    """One validation problem: where (a field path) and what was expected."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


def join_path(path: str, key: str | int) -> str:
    """A field path one level down: ``phases`` + 2 -> ``phases[2]``, + 'id' -> ``phases[2].id``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _type_ok(value: Any, name: str) -> bool:
    if isinstance(value, bool) and name in ("integer", "number"):
        return False
    return isinstance(value, _TYPES[name])


def _type_test(wanted: str | list[str]):
    """``SchemaValidator._types_match`` against ``wanted`` as one isinstance call."""
    names = [wanted] if isinstance(wanted, str) else wanted
    types = tuple(t for n in names for t in _TYPES[n])
    if "boolean" in names or not {"integer", "number"} & set(names):
        return lambda v: isinstance(v, types)
    return lambda v: isinstance(v, types) and not isinstance(v, bool)


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class SchemaValidator:
    """Validates documents against one schema (a parsed JSON-Schema mapping)."""

    def __init__(self, schema: Mapping[str, Any]) -> None:
        self.schema = schema
        self._compiled: dict[int, Any] = {}
        self._valid = self._compile(schema)

    def issues(self, value: Any) -> list[SchemaIssue]:
        """All problems found, in document order (empty when the value is valid)."""
        if self._valid(value):  # the common case, without building any field path
            return []
        out: list[SchemaIssue] = []
        self._check(value, self.schema, "", out)
        return out

    # The fast path: the same rules as ``_check``, as a yes/no test compiled once per
    # sub-schema. A value it accepts is one ``_check`` finds nothing in; a value it
    # refuses goes through ``_check`` for the messages.

    def _compile(self, schema: Mapping[str, Any]):
        schema = self._resolve(schema)
        key = id(schema)
        if key in self._compiled:
            return self._compiled[key]
        cell: list[Any] = []
        self._compiled[key] = lambda v: cell[0](v)  # recursive schemas resolve late
        tests = []
        if "anyOf" in schema:
            options = [self._compile(o) for o in schema["anyOf"]]
            tests.append(lambda v: any(o(v) for o in options))
        else:
            if "type" in schema:
                tests.append(_type_test(schema["type"]))
            if "enum" in schema:
                choices = schema["enum"]
                tests.append(lambda v, c=choices: v in c)
            lo, gt, hi = (schema.get(k) for k in ("minimum", "exclusiveMinimum", "maximum"))
            if lo is not None or gt is not None or hi is not None:

                def number(v, lo=lo, gt=gt, hi=hi) -> bool:
                    if not isinstance(v, (int, float)) or isinstance(v, bool):
                        return True
                    return (
                        (lo is None or v >= lo)
                        and (gt is None or v > gt)
                        and (hi is None or v <= hi)
                    )

                tests.append(number)
            if "minLength" in schema or "pattern" in schema:
                n, pattern = schema.get("minLength"), schema.get("pattern")
                rx = re.compile(pattern) if pattern is not None else None

                def string(v, n=n, rx=rx) -> bool:
                    if not isinstance(v, str):
                        return True
                    return (n is None or len(v) >= n) and (
                        rx is None or rx.fullmatch(v) is not None
                    )

                tests.append(string)
            if "minItems" in schema or "items" in schema:
                n = schema.get("minItems")
                item = self._compile(schema["items"]) if "items" in schema else None

                def array(v, n=n, item=item) -> bool:
                    if not isinstance(v, list):
                        return True
                    return (n is None or len(v) >= n) and (item is None or all(map(item, v)))

                tests.append(array)
            if {"required", "properties", "additionalProperties"} & set(schema):
                required = frozenset(schema.get("required", ()))
                props = {k: self._compile(v) for k, v in schema.get("properties", {}).items()}
                extra = schema.get("additionalProperties", True)
                extra_ok = self._compile(extra) if isinstance(extra, Mapping) else None

                def obj(v, required=required, props=props, extra=extra, extra_ok=extra_ok) -> bool:
                    if not isinstance(v, dict):
                        return True
                    if not v.keys() >= required:
                        return False
                    for k, item in v.items():
                        check = props.get(k)
                        if check is not None:
                            if not check(item):
                                return False
                        elif extra is False or extra_ok is not None and not extra_ok(item):
                            return False
                    return True

                tests.append(obj)

        if len(tests) == 1:  # most sub-schemas: one test, called directly
            valid = tests[0]
        else:

            def valid(v, tests=tuple(tests)) -> bool:
                # A loop, not all(): no generator per value on the hot path of a day's read.
                for test in tests:  # noqa: SIM110
                    if not test(v):
                        return False
                return True

        cell.append(valid)  # for a schema that refers to itself
        self._compiled[key] = valid
        return valid

    def _resolve(self, schema: Mapping[str, Any]) -> Mapping[str, Any]:
        while "$ref" in schema:
            ref = schema["$ref"]
            if not ref.startswith("#/"):
                raise ValueError(f"only local $ref is supported, got {ref!r}")
            node: Any = self.schema
            for part in ref[2:].split("/"):
                node = node[part]
            schema = node
        return schema

    def _check(
        self, value: Any, schema: Mapping[str, Any], path: str, out: list[SchemaIssue]
    ) -> None:
        schema = self._resolve(schema)
        if "anyOf" in schema:
            options = [self._resolve(s) for s in schema["anyOf"]]
            attempts = []
            for option in options:
                found: list[SchemaIssue] = []
                self._check(value, option, path, found)
                if not found:
                    break
                attempts.append(found)
            else:
                # Report the option whose type matched (the most useful message), else all.
                typed = [
                    a
                    for a, o in zip(attempts, options, strict=True)
                    if "type" not in o or self._types_match(value, o["type"])
                ]
                if len(typed) == 1:
                    out.extend(typed[0])
                else:
                    wanted = " or ".join(o.get("description", o.get("type", "?")) for o in options)
                    out.append(SchemaIssue(path, f"expected {wanted}, got {_describe(value)}"))
            return
        if "type" in schema and not self._types_match(value, schema["type"]):
            wanted = (
                schema["type"] if isinstance(schema["type"], str) else " or ".join(schema["type"])
            )
            out.append(SchemaIssue(path, f"expected {_article(wanted)}, got {_describe(value)}"))
            return
        if "enum" in schema and value not in schema["enum"]:
            choices = ", ".join(repr(c) for c in schema["enum"])
            out.append(SchemaIssue(path, f"expected one of {choices}, got {_describe(value)}"))
            return
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if "minimum" in schema and value < schema["minimum"]:
                out.append(
                    SchemaIssue(path, f"expected a number >= {schema['minimum']}, got {value}")
                )
            if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:
                out.append(
                    SchemaIssue(
                        path, f"expected a number > {schema['exclusiveMinimum']}, got {value}"
                    )
                )
            if "maximum" in schema and value > schema["maximum"]:
                out.append(
                    SchemaIssue(path, f"expected a number <= {schema['maximum']}, got {value}")
                )
        if isinstance(value, str):
            if "minLength" in schema and len(value) < schema["minLength"]:
                out.append(SchemaIssue(path, "expected a non-empty string"))
            if "pattern" in schema and not re.fullmatch(schema["pattern"], value):
                out.append(
                    SchemaIssue(
                        path, f"expected a string matching {schema['pattern']}, got {value!r}"
                    )
                )
        if isinstance(value, list):
            if "minItems" in schema and len(value) < schema["minItems"]:
                out.append(SchemaIssue(path, f"expected at least {schema['minItems']} item(s)"))
            if "items" in schema:
                for i, item in enumerate(value):
                    self._check(item, schema["items"], join_path(path, i), out)
        if isinstance(value, dict):
            for key in schema.get("required", ()):
                if key not in value:
                    out.append(SchemaIssue(join_path(path, key), "required field is missing"))
            props = schema.get("properties", {})
            extra = schema.get("additionalProperties", True)
            for key, item in value.items():
                if key in props:
                    self._check(item, props[key], join_path(path, str(key)), out)
                elif extra is False:
                    known = ", ".join(sorted(props))
                    out.append(
                        SchemaIssue(
                            join_path(path, str(key)), f"unknown field; expected one of {known}"
                        )
                    )
                elif isinstance(extra, Mapping):
                    self._check(item, extra, join_path(path, str(key)), out)

    @staticmethod
    def _types_match(value: Any, wanted: str | list[str]) -> bool:
        names = [wanted] if isinstance(wanted, str) else wanted
        return any(_type_ok(value, n) for n in names)


def _article(noun: str) -> str:
    return f"an {noun}" if noun[:1] in "aeiou" else f"a {noun}"
