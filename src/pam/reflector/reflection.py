"""The reflector's contract: one day's observation in, the next memory (or the prior one) out.

At the end of each day the reflector reads what was perceived that day (a
``pam.perception.DayObservation``: frames, scene events, the tracker's scene states, the
robot's own dispatches and outcomes, the person's feedback) and the memory used that day,
and proposes the memory for tomorrow (paper section 3.2). On day 1 there is no prior
memory: it builds one. Whatever goes wrong, the result never holds an invalid memory: it
falls back to the prior. No reflector ever reads the simulator's truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

from pam.memory.model import Memory
from pam.perception import DayObservation

MemoryKind = Literal["fsm", "list"]


@dataclass(frozen=True)
class Reflection:
    """The outcome of one reflection.

    ``memory`` is the new memory when ``error`` is None; otherwise it is the prior memory
    unchanged (None on a failed first day). ``reasoning`` is the model's thinking trace,
    stored with the new version. ``calls`` counts model calls (2 after a repair round trip).
    """

    memory: Memory | None
    reasoning: str = ""
    error: str | None = None
    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    wall_s: float = 0.0
    repaired: bool = False  # the first answer was invalid and the repair was accepted
    # Sentences of the day's feedback that changed nothing (the embedded backend says which;
    # a VLM reads the feedback as a whole and reports none).
    unused_feedback: tuple[str, ...] = ()
    raw: str = field(default="", compare=False)  # the last answer's text

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens


@runtime_checkable
class Reflector(Protocol):
    """End-of-day memory construction (``prior`` None) or update; the runtime calls it once a day."""

    kind: MemoryKind

    def reflect(self, day: DayObservation, prior: Memory | None) -> Reflection:
        """The memory for the next day; never raises on a bad model answer."""
        ...
