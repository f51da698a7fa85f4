"""The canonical action string: ``Pick up <object> and place it <location>.``

Every rule's action and every task of a scenario's catalogue has this form; System 1 is
trained on exactly these strings (paper, appendix A.3).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

LOCATIONS: tuple[str, ...] = (
    "next to the person",
    "in the designated storage area",
    "in the trash can",
)

_ACTION_RE = re.compile(
    r"^\s*pick\s+up\s+(?P<object>.+?)\s+and\s+place\s+it\s+(?P<location>.+?)\s*[.!]?\s*$",
    re.IGNORECASE,
)
_ARTICLES = {"a", "an", "the"}


def normalize_object(text: str) -> str:
    """Lower-case, drop articles and punctuation, collapse spaces: 'The Cereal-Bag' -> 'cereal bag'."""
    words = re.sub(r"[^a-z0-9]+", " ", text.lower()).split()
    return " ".join(w for w in words if w not in _ARTICLES)


def _normalize_location(text: str) -> str:
    return " ".join(re.sub(r"[^a-z ]+", " ", text.lower()).split())


@dataclass(frozen=True)
class Action:
    """A parsed action: the object as written (e.g. 'the cereal bag') and one of LOCATIONS."""

    object: str
    location: str

    @property
    def object_key(self) -> str:
        """The object without articles or case, for matching ('cereal bag')."""
        return normalize_object(self.object)

    @property
    def text(self) -> str:
        """The canonical string."""
        return f"Pick up {self.object} and place it {self.location}."


class ActionFormatError(ValueError):
    """The text is not of the form 'Pick up <object> and place it <location>.'"""


def parse_action(text: str) -> Action:
    """Parse an action string, tolerant of case, spacing and the final full stop.

    Raises ActionFormatError with what was expected when the text does not fit.
    """
    if not isinstance(text, str) or not text.strip():
        raise ActionFormatError(
            "empty action; expected 'Pick up <object> and place it <location>.'"
        )
    m = _ACTION_RE.match(text)
    if not m:
        raise ActionFormatError(
            f"{text!r} is not of the form 'Pick up <object> and place it <location>.'"
        )
    obj = " ".join(m.group("object").split())
    loc = _normalize_location(m.group("location"))
    if loc not in LOCATIONS:
        valid = ", ".join(repr(x) for x in LOCATIONS)
        raise ActionFormatError(
            f"unknown location {m.group('location')!r}; expected one of {valid}"
        )
    if not normalize_object(obj):
        raise ActionFormatError(f"{text!r} names no object")
    return Action(object=obj, location=loc)
