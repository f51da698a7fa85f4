"""The prediction contract of System 2: what a predictor takes each tick and what it answers.

A predictor is called once per tick (1 Hz) with a ``Window``: the last frames of the 1 fps
feed at stride 2 (t-8, t-6, t-4, t-2, t, oldest first), the wall-clock time of the last
frame, and the scene-event captions of the same span. It answers a ``Prediction`` in the
paper's schema ``{observation, reasoning, task_index}`` where ``task_index`` is a position
in the scenario's task catalogue or ``NO_ACT`` (-1).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Protocol, runtime_checkable

from pam.memory.catalog import NO_ACT
from pam.memory.model import Memory

WINDOW_SIZE = 5  # W in the paper (appendix A.2)
WINDOW_STRIDE_S = 2  # frames at t, t-2, t-4, t-6, t-8 from the 1 fps feed

__all__ = [
    "NO_ACT",
    "WINDOW_SIZE",
    "WINDOW_STRIDE_S",
    "Prediction",
    "SceneEvent",
    "TaskPredictor",
    "Window",
    "error_kind",
]


@dataclass(frozen=True)
class SceneEvent:
    """One scene-event caption, as the simulator's events.jsonl writes it."""

    t: float  # seconds since the start of the day
    caption: str  # e.g. "Person pours cereal into the bowl"
    kind: str = ""
    actor: str = ""  # "person" or "robot"
    objects: tuple[str, ...] = ()


@dataclass(frozen=True)
class Window:
    """The input of one tick.

    ``frames`` are JPEG bytes, oldest first, at most ``WINDOW_SIZE``; each frame is the
    side-by-side pair of the two back cameras (see ``pam.predictor.frames.side_by_side``).
    The embedded backend reads ``events`` instead and may get no frames at all.
    """

    t: float  # seconds since the start of the day, of the last frame
    frames: tuple[bytes, ...] = ()
    wall_clock: datetime | None = None  # the wall-clock time of the last frame
    events: tuple[SceneEvent, ...] = ()  # recent scene events, oldest first
    # The perceived scene state at t (the fields of pam.v1.SceneState, as state.jsonl writes
    # them), for backends that track objects (the LIT baseline); None when unknown.
    state: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if len(self.frames) > WINDOW_SIZE:
            raise ValueError(f"a window holds at most {WINDOW_SIZE} frames, got {len(self.frames)}")
        if any(not isinstance(f, bytes | bytearray) for f in self.frames):
            raise TypeError("frames must be JPEG bytes")

    @property
    def clock_text(self) -> str:
        """The time the prompt shows: the wall clock if known, else seconds into the day."""
        if self.wall_clock is not None:
            return self.wall_clock.strftime("%Y-%m-%d %H:%M:%S")
        return f"{self.t:.0f} s after the start of the day"

    @property
    def frame_offsets_s(self) -> tuple[int, ...]:
        """Offsets of the frames relative to the last one, oldest first: (-8, -6, -4, -2, 0)."""
        n = len(self.frames)
        return tuple(-WINDOW_STRIDE_S * (n - 1 - i) for i in range(n))

    @property
    def captions(self) -> tuple[str, ...]:
        return tuple(e.caption for e in self.events)


@dataclass(frozen=True)
class Prediction:
    """A predictor's answer for one tick.

    ``task_index`` is the catalogue index of the task to dispatch, or ``NO_ACT``. When the
    backend's answer could not be used, ``task_index`` is ``NO_ACT`` and ``error`` says why,
    as ``"<kind>: <detail>"`` (kinds: see ``pam.predictor.answer.ERROR_KINDS``). ``raw`` keeps
    the text the backend returned, for the log.
    """

    observation: str
    reasoning: str
    task_index: int
    error: str | None = None
    raw: str | None = field(default=None, compare=False)

    @property
    def is_no_act(self) -> bool:
        return self.task_index == NO_ACT

    @classmethod
    def no_act(
        cls,
        error: str | None = None,
        *,
        raw: str | None = None,
        observation: str = "",
        reasoning: str = "",
    ) -> Prediction:
        """A NO_ACT answer, with the reason when it stands in for an unusable answer."""
        return cls(
            observation=observation, reasoning=reasoning, task_index=NO_ACT, error=error, raw=raw
        )


def error_kind(prediction: Prediction) -> str | None:
    """The kind of a prediction's error ('no_json', 'out_of_range', ...), or None."""
    if prediction.error is None:
        return None
    return prediction.error.split(":", 1)[0].strip()


@runtime_checkable
class TaskPredictor(Protocol):
    """System 2: decides each tick whether to dispatch a catalogue task.

    The runtime constructs a predictor with the scenario's catalogue and the current memory
    (None for the zero-shot baseline), calls ``predict`` once per tick, calls ``set_memory``
    whenever the memory service publishes a new version (between ticks, possibly from
    another thread), and ``reset`` at the start of each day.
    """

    def predict(self, window: Window) -> Prediction:
        """The decision for the tick whose last frame is ``window.t``; never raises."""
        ...

    def set_memory(self, memory: Memory | None) -> None:
        """Use ``memory`` from the next tick on (None: no memory)."""
        ...

    def reset(self) -> None:
        """Forget per-day state (tracked phase, recent events); the memory is kept."""
        ...
