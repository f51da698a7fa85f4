"""The reflector's contract: one day's material in, the next memory (or the prior one) out.

At the end of each day the reflector reads the day (frames, a summary of what the person
and the robot did, the person's feedback) and the memory used that day, and proposes the
memory for tomorrow (paper section 3.2). On day 1 there is no prior memory: it builds one.
Whatever goes wrong, the result never holds an invalid memory: it falls back to the prior.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol, runtime_checkable

from pam.memory.model import Memory

MemoryKind = Literal["fsm", "list"]


@dataclass(frozen=True)
class DayMaterial:
    """What the reflector is given about one day.

    ``frames`` are the day's 1 fps frames (JPEG bytes or paths), oldest first, each the
    side-by-side back-camera pair; a backend samples from them. ``summary`` is the ordered
    account of what the person and the robot did, with times; ``feedback`` the person's
    words, or ''. ``day_dir`` is the day folder, for backends that read its logs.
    """

    day: int  # 1-based
    frames: Sequence[bytes | Path] = ()
    summary: str = ""
    feedback: str = ""
    day_dir: Path | None = None
    # What System 2 decided that day: (t seconds, catalogue task index) of every tick at
    # which a task was dispatched (or, on a replayed day, would have been).
    decisions: Sequence[tuple[float, int]] = ()

    def __post_init__(self) -> None:
        if self.day < 1:
            raise ValueError(f"day must be 1 or more, got {self.day}")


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

    def reflect(self, day: DayMaterial, prior: Memory | None) -> Reflection:
        """The memory for the next day; never raises on a bad model answer."""
        ...
