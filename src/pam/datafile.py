"""Reading input files (JSON, YAML, JSON lines): the one guarded path every loader takes.

Memories, routines, caption banks, catalogues and day folders are handed to the system by
people and by other programs, so each is read here and gets the same checks and the same
messages: a size cap, UTF-8, a nesting-depth cap enforced while parsing (a hostile file
cannot exhaust the recursion limit or the parser's time), finite numbers only, and YAML
scalars read as YAML 1.2 reads them (``1e12`` is a number; ``on`` and ``yes`` are strings).
Every problem raises ``DataFileError`` naming the file, and the line or field path where
known. The loaders above turn it into their own error types.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Literal

import yaml

from pam.schema import SchemaIssue, join_path
from pam.yaml_loader import DuplicateKey, Loader, TooDeep, TooLarge

Format = Literal["json", "yaml"]

MAX_BYTES = 8 * 2**20  # a whole JSON or YAML document; the shipped ones are under 100 KiB
MAX_LINE_BYTES = 2**20  # one record of a JSON-lines file (a day's files may be long)
MAX_DEPTH = 32  # nesting of mappings and lists; the deepest schema here needs about 10
MAX_VALUES = 1_000_000  # values after YAML aliases and merges are expanded


class DataFileError(ValueError):
    """An input file that cannot be used: names the file, and the line and field if known."""

    def __init__(
        self, file: Path | str, message: str, *, line: int | None = None, field: str = ""
    ) -> None:
        self.file = str(file)
        self.message = message
        self.line = line
        self.field = field
        where = self.file + (f":{line}" if line is not None else "")
        super().__init__(f"{where}: {field + ': ' if field else ''}{message}")

    def as_issue(self) -> SchemaIssue:
        """This problem as one issue of a document (at its field, else at its line), for
        the loaders that report a list of issues."""
        return SchemaIssue(self.field or (f"line {self.line}" if self.line else ""), self.message)


# --- bytes to text -----------------------------------------------------------------------


def read_text(path: str | Path, *, max_bytes: int = MAX_BYTES) -> str:
    """The file's text, checked: it exists, is a file of at most ``max_bytes``, is UTF-8."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = fh.read(max_bytes + 1)  # bounded even for a pipe or /dev/zero
    except FileNotFoundError:
        raise DataFileError(path, "no such file") from None
    except IsADirectoryError:
        raise DataFileError(path, "is a directory, not a file") from None
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > max_bytes:
        raise DataFileError(path, f"larger than the {_size(max_bytes)} an input file may be")
    return decode(data, path)


def decode(data: bytes, source: Path | str, *, line: int | None = None) -> str:
    """UTF-8 bytes as text (a leading byte-order mark is dropped); names the bad byte's line."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = (line or 1) + data.count(b"\n", 0, exc.start)
        bad = data[exc.start : exc.start + 1].hex()
        raise DataFileError(source, f"not UTF-8 text (byte 0x{bad})", line=at) from None


def _size(n: int) -> str:
    return f"{n // 2**20} MiB" if n >= 2**20 else f"{n} bytes"


# --- values ------------------------------------------------------------------------------


def check_values(
    data: Any, source: Path | str, *, max_depth: int = MAX_DEPTH, max_values: int = MAX_VALUES
) -> Any:
    """``data`` itself, once every number in it is finite and it is neither too deep nor
    too large (YAML aliases can make a small file expand to a huge or cyclic value).

    Iterative, so a deep or cyclic value cannot overflow the stack; problems are reported
    with the field path (``phases[2].steps[0].jitter``), in document order.
    """
    stack: list[tuple[Any, str, int]] = [(data, "", 0)]
    seen = 0
    while stack:
        value, path, depth = stack.pop()
        seen += 1
        if seen > max_values:
            raise DataFileError(source, f"more than {max_values} values (aliases expanded)")
        if isinstance(value, bool) or value is None or isinstance(value, str):
            continue
        if isinstance(value, float | int):
            _check_number(value, source, path)
            continue
        if not isinstance(value, dict | list | tuple):
            continue
        if depth >= max_depth:
            raise DataFileError(
                source, f"nested deeper than {max_depth} levels", field=_short(path)
            )
        if isinstance(value, dict):
            children = []
            for key, item in value.items():
                if isinstance(key, float | int) and not isinstance(key, bool):
                    _check_number(key, source, path)
                children.append((item, join_path(path, str(key)), depth + 1))
        else:
            children = [(item, join_path(path, i), depth + 1) for i, item in enumerate(value)]
        stack.extend(reversed(children))
    return data


def _check_number(value: float, source: Path | str, path: str) -> None:
    try:
        finite = math.isfinite(value)
    except OverflowError:  # an integer too large for a float
        finite = False
        value = f"an integer of {len(str(abs(value)))} digits"  # type: ignore[assignment]
    if not finite:
        raise DataFileError(source, f"must be a finite number, got {value}", field=path or "")


def _brief(exc: ValueError) -> str:
    text = str(exc)
    return "an integer of more than 4300 digits" if "4300 digits" in text else text


def _short(path: str, limit: int = 48) -> str:
    return path if len(path) <= limit else path[: limit - 3] + "..."


# --- JSON --------------------------------------------------------------------------------

_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")


def _json_depth_ok(text: str, max_depth: int) -> bool:
    """Whether no bracket nests deeper than ``max_depth``, found without parsing (and so
    without the parser's recursion): drop the strings, then peel the innermost pairs."""
    brackets = _NOT_BRACKET.sub("", _JSON_STRING.sub("", text))
    brackets = brackets.replace("{", "[").replace("}", "]")
    for _ in range(max_depth):
        peeled = brackets.replace("[]", "")
        if peeled == brackets:
            return True
        brackets = peeled
    return "[]" not in brackets


def parse_json(
    text: str, source: Path | str, *, line: int | None = None, max_depth: int = MAX_DEPTH
) -> Any:
    """One JSON document, checked (``line``: where it starts, for a JSON-lines record)."""
    if text.count("[") + text.count("{") > max_depth and not _json_depth_ok(text, max_depth):
        raise DataFileError(source, f"nested deeper than {max_depth} levels", line=line)
    # The parser's hooks note a number that is not finite (NaN, Infinity, 1e400, an integer
    # beyond a float's range); only then is the document walked, to name the field. Walking
    # every record of a day's JSON-lines files would cost several times the parse.
    odd: list[str] = []

    def constant(name: str) -> float:
        odd.append(name)
        return float(name)

    def number(literal: str) -> float:
        value = float(literal)
        if math.isinf(value):
            odd.append(literal)
        return value

    def integer(literal: str) -> int:
        if len(literal) > 308:
            odd.append(literal)
        return int(literal)

    try:
        data = json.loads(text, parse_constant=constant, parse_float=number, parse_int=integer)
    except json.JSONDecodeError as exc:
        at = exc.lineno if line is None else line + exc.lineno - 1
        raise DataFileError(
            source, f"not valid JSON ({exc.msg}, column {exc.colno})", line=at
        ) from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise DataFileError(source, f"not valid JSON ({_brief(exc)})", line=line) from None
    if odd:
        try:
            check_values(data, source, max_depth=max_depth)
        except DataFileError as exc:
            raise DataFileError(source, exc.message, line=line, field=exc.field) from None
    return data


def iter_json_lines(
    path: str | Path, *, max_line_bytes: int = MAX_LINE_BYTES
) -> Iterator[tuple[int, Any]]:
    """(line number, record) for each non-blank line of a JSON-lines file, each checked."""
    path = Path(path)
    try:
        fh = path.open("rb")
    except FileNotFoundError:
        raise DataFileError(path, "no such file") from None
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    with fh:
        n = 0
        while raw := fh.readline(max_line_bytes + 1):
            n += 1
            if len(raw) > max_line_bytes and not raw.endswith(b"\n"):
                raise DataFileError(
                    path, f"a line longer than {_size(max_line_bytes)}", line=n
                ) from None
            text = decode(raw, path, line=n).rstrip("\r\n")  # errors then point into the line
            if text.strip():
                yield n, parse_json(text, path, line=n)


# --- YAML --------------------------------------------------------------------------------


def parse_yaml(text: str, source: Path | str, *, max_depth: int = MAX_DEPTH) -> Any:
    """One YAML document (YAML 1.2 scalars, see ``pam.yaml_loader.Loader``), checked."""
    loader = None
    try:
        loader = Loader(text, max_depth=max_depth, max_values=MAX_VALUES)  # reads the characters
        data = loader.get_single_data()
    except TooDeep as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        raise DataFileError(source, f"nested deeper than {max_depth} levels", line=line) from None
    except DuplicateKey as exc:
        raise DataFileError(
            source, f"duplicate key {exc.key!r}", line=exc.problem_mark.line + 1
        ) from None
    except TooLarge:
        raise DataFileError(source, f"more than {MAX_VALUES} values (merges expanded)") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, max(exc.position, 0)) + 1
        raise DataFileError(
            source, f"not valid YAML (character #x{exc.character:04x}: {exc.reason})", line=line
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f", column {mark.column + 1}" if mark else ""
        raise DataFileError(
            source, f"not valid YAML ({problem}{where})", line=mark.line + 1 if mark else None
        ) from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise DataFileError(source, f"not valid YAML ({_brief(exc)})") from None
    finally:
        if loader is not None:
            loader.dispose()
    return check_values(data, source, max_depth=max_depth)


# --- files -------------------------------------------------------------------------------


def format_of(path: str | Path) -> Format:
    """'yaml' for .yaml/.yml, 'json' for .json; DataFileError otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "yaml"
    if suffix == ".json":
        return "json"
    what = repr(suffix) if suffix else "a name without an extension"
    raise DataFileError(path, f"cannot tell the format from {what}; use .json, .yaml or .yml")


def parse(text: str, fmt: Format, source: Path | str) -> Any:
    """JSON or YAML text, checked."""
    return parse_json(text, source) if fmt == "json" else parse_yaml(text, source)


def load(path: str | Path, fmt: Format | None = None) -> Any:
    """A JSON or YAML file (format by extension unless given), read and checked."""
    fmt = fmt or format_of(path)  # first: a wrong name is the clearer message
    return parse(read_text(path), fmt, path)
