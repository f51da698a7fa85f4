"""Finding the JSON object in a model's free-text answer.

Models do not always answer with the bare JSON a prompt asks for: they wrap it in a
```json fence, add a sentence before or after, or stop mid-object when the token budget
runs out. ``extract_json_object`` finds the object in all of those and never raises; the
predictor's and the reflector's answer parsers build on it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any

_FENCE = re.compile(r"```[ \t]*(?:json|JSON)?[ \t]*\r?\n?(.*?)```", re.DOTALL)
_MAX_OBJECT_STARTS = 64  # bounds the scan of adversarial text with many '{'
_decoder = json.JSONDecoder()


def extract_json_object(
    text: str, prefer_key: str | None = None
) -> tuple[dict[str, Any] | None, str | None]:
    """The JSON object in ``text`` (bare, fenced, or amid prose) and None, or None and an error.

    Candidates are tried in order: the whole text, each fenced block, then the object
    starting at each '{'. The first object that has ``prefer_key`` wins, else the first
    object. The error is '<kind>: <detail>' with kind empty, no_json or bad_json.
    """
    if not isinstance(text, str) or not text.strip():
        return None, "empty: the answer has no text"
    stripped = text.strip()
    first: dict[str, Any] | None = None
    for value in _objects(stripped):
        if prefer_key is None or prefer_key in value:
            return value, None
        if first is None:
            first = value
    if first is not None:
        return first, None
    if "{" not in stripped:
        return None, f"no_json: no JSON object in the answer ({preview(stripped)})"
    if stripped.count("{") > stripped.count("}"):
        return (
            None,
            f"bad_json: the JSON object is not closed, the answer looks cut off ({preview(stripped)})",
        )
    return None, f"bad_json: no decodable JSON object ({preview(stripped)})"


def _objects(text: str) -> Iterator[dict[str, Any]]:
    for cand in (text, *(m.group(1).strip() for m in _FENCE.finditer(text))):
        try:
            value = json.loads(cand)
        except (ValueError, RecursionError):
            continue
        if isinstance(value, dict):
            yield value
    starts = (i for i, ch in enumerate(text) if ch == "{")
    for _, i in zip(range(_MAX_OBJECT_STARTS), starts, strict=False):
        try:
            value, _ = _decoder.raw_decode(text, i)
        except (ValueError, RecursionError):
            continue
        if isinstance(value, dict):
            yield value


def preview(text: str, n: int = 60) -> str:
    flat = " ".join(text.split())
    return repr(flat if len(flat) <= n else flat[:n] + "...")
