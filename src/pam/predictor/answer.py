"""Reading a model's answer: a JSON object found in free text, turned into a Prediction.

Models do not always answer with the bare JSON the prompt asks for: they wrap it in a
```json fence, add a sentence before or after, drop a field, write the index as "2", or
stop mid-object when the token budget runs out. ``pam.vlm.json_text.extract_json_object``
finds the object in all of those; ``parse_prediction`` checks it against the catalogue.
Neither raises: a bad
answer becomes NO_ACT with ``error = "<kind>: <detail>"``, and ``ErrorCounts`` tallies the
kinds for the evaluation's report.
"""

from __future__ import annotations

import re
import threading
from collections import Counter
from typing import Any

from pam.memory.catalog import NO_ACT
from pam.predictor.prediction import Prediction, error_kind
from pam.vlm.json_text import extract_json_object, preview

_INT = re.compile(r"^\s*[+-]?\d+\s*$")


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
            f"bad_type: task_index must be an integer, got {type(got).__name__} {preview(str(got), 30)}",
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
