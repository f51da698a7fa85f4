"""Reading a model's answer: the JSON object at the top level of its text, as a Prediction.

Models do not always answer with the bare JSON the prompt asks for: they wrap it in a
```json fence, add a sentence before or after, drop a field, write the index as "2", or
stop mid-object when the token budget runs out. ``pam.vlm.json_text.extract_json_object``
finds the object in all of those; ``parse_prediction`` checks it against the catalogue.

What is acted on is deliberately narrow, because a wrong dispatch moves the robot: the
first object at the top level of the answer (never one nested in a field or a list), read
from the first ``MAX_ANSWER_CHARS`` characters, whose ``task_index`` is an ASCII integer
in -1..n-1. Neither function raises: a bad answer becomes NO_ACT with
``error = "<kind>: <detail>"``, and ``ErrorCounts`` tallies the kinds for the report.
"""

from __future__ import annotations

import math
import re
import threading
from collections import Counter
from typing import Any

from pam.memory.catalog import NO_ACT
from pam.predictor.prediction import Prediction, error_kind
from pam.vlm.json_text import extract_json_object, preview

# The characters of an answer that are read (the rest is ignored, so an object that runs
# past it reads as cut off). Answers are at most max_tokens = 512 tokens, about 2 KB; the
# cap keeps a runaway 5 MB answer to a bounded parse.
MAX_ANSWER_CHARS = 64 * 1024
# An index written as a string: ASCII digits only (``\d`` would take '٣' for 3), an
# optional sign and ASCII blanks around, and short enough that int() is cheap.
_INT = re.compile(r"[ \t\r\n]*[+-]?[0-9]{1,18}[ \t\r\n]*")
_MAX_FLOAT_INDEX = 2.0**53  # beyond it a float no longer holds every integer


def _as_index(value: Any) -> int | None:
    """The integer ``value`` stands for, or None when it is not an ASCII integer."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value) if abs(value) <= _MAX_FLOAT_INDEX else None
    if isinstance(value, str) and _INT.fullmatch(value):
        return int(value)
    return None


def _describe(value: Any) -> str:
    """What a task_index was, for the error: type and a short, safe preview."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"bool {str(value).lower()}"
    if isinstance(value, int | float):
        return f"{type(value).__name__} {preview(repr(value), 30)}"
    if isinstance(value, str):
        return f"str {preview(value, 30)}" + (
            f" ({len(value)} characters)" if len(value) > 30 else ""
        )
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return repr(value)  # an OversizedNumber: 'a number of 5000 digits'


def _text_field(obj: dict[str, Any], key: str) -> tuple[str, str | None]:
    value = obj.get(key)
    if value is None:
        return "", None
    if not isinstance(value, str):
        return "", f"bad_type: {key} must be a string, got {type(value).__name__}"
    return value, None


def parse_prediction(text: str, n_tasks: int) -> Prediction:
    """The Prediction in a model's answer, for a catalogue of ``n_tasks`` tasks; never raises.

    Accepts what ``extract_json_object`` accepts (without a preferred key: the first
    top-level object is the answer), missing observation/reasoning (read as ''), and
    task_index as an int, an integral float or a string of ASCII digits. Anything else,
    including a text that is not a ``str``, is NO_ACT with ``error`` set and ``raw``
    holding the text.
    """
    raw = text if isinstance(text, str) else None
    try:
        return _parse(text, n_tasks)
    except Exception as exc:  # the contract is "never raises"; keep the reason
        return Prediction.no_act(f"internal: {type(exc).__name__}: {preview(str(exc))}", raw=raw)


def _parse(text: str, n_tasks: int) -> Prediction:
    obj, err = extract_json_object(text, max_chars=MAX_ANSWER_CHARS)
    if obj is None:
        return Prediction.no_act(err, raw=text if isinstance(text, str) else None)
    observation, err_o = _text_field(obj, "observation")
    reasoning, err_r = _text_field(obj, "reasoning")
    if err_o or err_r:
        return Prediction.no_act(err_o or err_r, raw=text)
    said = {"raw": text, "observation": observation, "reasoning": reasoning}
    if "task_index" not in obj:
        return Prediction.no_act("missing_field: the answer has no task_index", **said)
    got = obj["task_index"]
    index = _as_index(got)
    if index is None:
        return Prediction.no_act(
            f"bad_type: task_index must be an integer, got {_describe(got)}", **said
        )
    if not NO_ACT <= index < n_tasks:
        return Prediction.no_act(
            f"out_of_range: task_index {index} is not in -1..{n_tasks - 1}", **said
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
