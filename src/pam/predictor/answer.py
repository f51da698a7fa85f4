"""Reading a model's answer: a JSON object found in free text, turned into a Prediction.

Models do not always answer with the bare JSON the prompt asks for: they wrap it in a
```json fence, add a sentence before or after, drop a field, write the index as "2", or
stop mid-object when the token budget runs out. ``extract_json_object`` finds the object in
all of those; ``parse_prediction`` checks it against the catalogue. Neither raises: a bad
answer becomes NO_ACT with ``error = "<kind>: <detail>"``, and ``ErrorCounts`` tallies the
kinds for the evaluation's report.
"""

from __future__ import annotations

import json
import re
import threading
from collections import Counter
from collections.abc import Iterator
from typing import Any

from pam.memory.catalog import NO_ACT
from pam.predictor.prediction import Prediction, error_kind

# Every kind an error string can start with, parser and transport together.
ERROR_KINDS: tuple[str, ...] = (
    "empty",  # no text at all
    "no_json",  # text without any JSON object
    "bad_json",  # a '{' but no decodable object (malformed or cut off)
    "missing_field",  # task_index absent
    "bad_type",  # a field of the wrong type
    "out_of_range",  # task_index not in -1..n-1
    "truncated",  # the server stopped at max_tokens (finish_reason 'length')
    "no_frames",  # the window had no frames for a backend that needs them
    "timeout",  # the server did not answer in time, after the retry
    "connection",  # could not connect, after the retry
    "server_error",  # HTTP 5xx after the retry
    "bad_request",  # HTTP 4xx
    "bad_response",  # HTTP 200 whose body is not a chat completion
    "internal",  # an unexpected exception inside the backend (a bug), turned into NO_ACT
    "invalid_memory",  # (reflector) the memory answer failed validation, after the repair
)

_FENCE = re.compile(r"```[ \t]*(?:json|JSON)?[ \t]*\r?\n?(.*?)```", re.DOTALL)
_INT = re.compile(r"^\s*[+-]?\d+\s*$")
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
        return None, f"no_json: no JSON object in the answer ({_preview(stripped)})"
    if stripped.count("{") > stripped.count("}"):
        return (
            None,
            f"bad_json: the JSON object is not closed, the answer looks cut off ({_preview(stripped)})",
        )
    return None, f"bad_json: no decodable JSON object ({_preview(stripped)})"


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


def _preview(text: str, n: int = 60) -> str:
    flat = " ".join(text.split())
    return repr(flat if len(flat) <= n else flat[:n] + "...")


def _as_index(value: Any) -> int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str) and _INT.match(value):
        return int(value)
    return None


def _text_field(obj: dict[str, Any], key: str) -> tuple[str, str | None]:
    value = obj.get(key)
    if value is None:
        return "", None
    if not isinstance(value, str):
        return "", f"bad_type: {key} must be a string, got {type(value).__name__}"
    return value, None


def parse_prediction(text: str, n_tasks: int) -> Prediction:
    """The Prediction in a model's answer, for a catalogue of ``n_tasks`` tasks; never raises.

    Accepts what ``extract_json_object`` accepts, missing observation/reasoning (read as
    ''), and task_index as an int, an integral float or a numeric string. Anything else is
    NO_ACT with ``error`` set and ``raw`` holding the text.
    """
    try:
        obj, err = extract_json_object(text, prefer_key="task_index")
    except Exception as exc:  # the contract is "never raises"; keep the reason
        obj, err = None, f"bad_json: {type(exc).__name__}: {exc}"
    if obj is None:
        return Prediction.no_act(err, raw=text if isinstance(text, str) else None)
    observation, err_o = _text_field(obj, "observation")
    reasoning, err_r = _text_field(obj, "reasoning")
    if err_o or err_r:
        return Prediction.no_act(err_o or err_r, raw=text)
    if "task_index" not in obj:
        return Prediction.no_act(
            "missing_field: the answer has no task_index",
            raw=text,
            observation=observation,
            reasoning=reasoning,
        )
    index = _as_index(obj["task_index"])
    if index is None:
        got = obj["task_index"]
        return Prediction.no_act(
            f"bad_type: task_index must be an integer, got {type(got).__name__} {_preview(str(got), 30)}",
            raw=text,
            observation=observation,
            reasoning=reasoning,
        )
    if not NO_ACT <= index < n_tasks:
        return Prediction.no_act(
            f"out_of_range: task_index {index} is not in -1..{n_tasks - 1}",
            raw=text,
            observation=observation,
            reasoning=reasoning,
        )
    return Prediction(observation=observation, reasoning=reasoning, task_index=index, raw=text)


class ErrorCounts:
    """A thread-safe tally of prediction errors by kind (and of all predictions seen)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counts: Counter[str] = Counter()
        self.total = 0

    def add(self, prediction: Prediction) -> Prediction:
        """Count ``prediction`` (its error kind, if any) and return it unchanged."""
        kind = error_kind(prediction)
        with self._lock:
            self.total += 1
            if kind is not None:
                self._counts[kind] += 1
        return prediction

    def __getitem__(self, kind: str) -> int:
        return self._counts[kind]

    @property
    def errors(self) -> int:
        return sum(self._counts.values())

    def as_dict(self) -> dict[str, int]:
        with self._lock:
            return dict(sorted(self._counts.items()))
