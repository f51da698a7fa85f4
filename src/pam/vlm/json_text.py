"""Finding the JSON object in a model's free-text answer.

Models do not always answer with the bare JSON a prompt asks for: they wrap it in a
```json fence, add a sentence before or after, or stop mid-object when the token budget
runs out. ``extract_json_object`` finds the object in all of those and never raises; the
predictor's and the reflector's answer parsers build on it.

Only an object at the *top level* of the text counts: the whole answer when it is an
object, else one that starts in the prose around it (a fence's backticks are prose). An
object nested in another object or inside a list never counts, so an answer that quotes
an example (``{"observation": {"task_index": 1}}``, ``[{"task_index": 1}]``) cannot
pass the example off as its own. The scan reads each character at most twice, at C speed
for the decoding and a regular expression per bracket or string otherwise, and it reads
at most ``max_chars`` characters: the rest of an over-long answer is ignored, so an
object that does not end before the cap reads as cut off.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any

# Characters of an answer read by default: it bounds what a runaway answer costs. The
# predictor and the reflector pass their own cap, sized to the answers they ask for.
MAX_TEXT_CHARS = 64 * 1024
# Longer integer literals are kept as an ``OversizedNumber``, never converted: int() of
# 5,000 digits raises (Python's 4,300-digit limit) and no field of ours needs such a number.
_MAX_INT_DIGITS = 40

_OPENER = re.compile(r"[{\[]")
# A whole string literal (skipped: brackets in it do not count), a run of openers, a run
# of closers, or a lone quote (a string that never ends). Runs keep a bracket bomb to one
# match; the string pattern is unrolled, so it cannot backtrack.
_TOKEN = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|[{\[]+|[}\]]+|"', re.DOTALL)


class OversizedNumber:
    """An integer literal too long to convert (``_MAX_INT_DIGITS``); no field accepts one."""

    def __init__(self, literal: str) -> None:
        self.digits = len(literal.lstrip("-"))

    def __repr__(self) -> str:
        return f"a number of {self.digits} digits"


def _parse_int(literal: str) -> int | OversizedNumber:
    if len(literal) > _MAX_INT_DIGITS:
        return OversizedNumber(literal)
    return int(literal)


class DuplicateKeyError(ValueError):
    """An object names the same key twice: which value was meant is anyone's guess."""


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj = dict(pairs)
    if len(obj) < len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise DuplicateKeyError(f"duplicate key {preview(key, 30)}")
            seen.add(key)
    return obj


_decoder = json.JSONDecoder(parse_int=_parse_int, object_pairs_hook=_pairs)


def extract_json_object(
    text: str, prefer_key: str | None = None, *, max_chars: int = MAX_TEXT_CHARS
) -> tuple[dict[str, Any] | None, str | None]:
    """The top-level JSON object in ``text`` and None, or None and an error; never raises.

    Without ``prefer_key`` the first object at the top level of the text is the answer,
    and it must decode. With ``prefer_key``, the first top-level object that has that key
    wins, else the first top-level object that decodes. Only the first ``max_chars``
    characters are read. The error is '<kind>: <detail>' with kind empty, bad_type,
    no_json or bad_json.
    """
    if not isinstance(text, str):
        return None, f"bad_type: the answer must be text, got {type(text).__name__}"
    read = text[:max_chars]  # before anything else, so nothing below costs more than the cap
    capped = len(text) > max_chars
    if not read.strip():
        return None, "empty: the answer has no text" + (
            f" in its first {max_chars} characters" if capped else ""
        )
    first: dict[str, Any] | None = None
    first_error: str | None = None
    saw_list = False
    for kind, start, value in _top_level(read):
        if kind == "list":
            saw_list = True
            continue
        if kind == "unclosed":
            what = "object" if read[start] == "{" else "list"
            err = f"bad_json: the JSON {what} is not closed, the answer looks cut off"
            if capped:
                err += f" (only its first {max_chars} characters are read)"
            first_error = first_error or f"{err} ({preview(read[start:])})"
            break
        if kind == "bad":
            first_error = first_error or f"bad_json: {value} ({preview(read[start:])})"
            if prefer_key is None:
                break
            continue
        if prefer_key is None or prefer_key in value:
            return value, None
        if first is None:
            first = value
    if first is not None:
        return first, None
    if first_error is not None:
        return None, first_error
    stripped = read.strip()
    if saw_list and "{" in stripped:
        return (
            None,
            f"no_json: no JSON object at the top level of the answer, only inside a list ({preview(stripped)})",
        )
    return None, f"no_json: no JSON object in the answer ({preview(stripped)})"


def _top_level(text: str) -> Iterator[tuple[str, int, Any]]:
    """(kind, start, value) for each bracketed region that opens in the prose of ``text``.

    kind is 'object' (value: the dict), 'list' (skipped by the caller, whatever it holds),
    'bad' (balanced but not decodable; value: why) or 'unclosed' (the region runs to the
    end of the text, so nothing after its start is at the top level; the last one).
    """
    pos = 0
    while (m := _OPENER.search(text, pos)) is not None:
        start = m.start()
        try:
            value, end = _decoder.raw_decode(text, start)
        except (ValueError, RecursionError) as exc:
            end = _region_end(text, start)
            if end is None:
                yield "unclosed", start, None
                return
            if text[start] == "{":
                yield "bad", start, _why(exc, start)
            pos = end
            continue
        yield ("object" if isinstance(value, dict) else "list"), start, value
        pos = end


def _region_end(text: str, start: int) -> int | None:
    """The index just after the bracket that closes the one at ``start``, or None.

    Strings are skipped whole (a bracket in a string does not count); '{' and '[' nest
    alike, so a mismatched closer still ends a region, which then does not decode.
    """
    depth = 0
    for m in _TOKEN.finditer(text, start):
        c, n = text[m.start()], m.end() - m.start()
        if c == "{" or c == "[":
            depth += n
        elif c == '"':
            if n == 1:  # a string that runs to the end of the text
                return None
        elif n >= depth:
            return m.start() + depth
        else:
            depth -= n
    return None


def _why(exc: BaseException, start: int) -> str:
    if isinstance(exc, json.JSONDecodeError):
        return f"the JSON object does not decode ({exc.msg} at its character {exc.pos - start})"
    if isinstance(exc, RecursionError):
        return "the JSON object is nested too deeply"
    if isinstance(exc, DuplicateKeyError):
        return f"the JSON object is ambiguous ({exc})"
    return f"the JSON object does not decode ({exc})"


def preview(text: str, n: int = 60) -> str:
    """``text`` with its whitespace collapsed, cut to ``n`` characters, as a repr."""
    head = text[: 4 * n]  # a long text is never split whole
    flat = " ".join(head.split())
    cut = len(flat) > n or len(text) > len(head)
    return repr(flat[:n] + "..." if cut else flat)
