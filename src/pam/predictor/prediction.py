"""The prediction contract of System 2: what a predictor takes each tick and what it answers.

A predictor is called once per tick (1 Hz) with an ``Observation`` (``pam.perception``):
the last frames of the 1 fps feed at stride 2 (t-8, t-6, t-4, t-2, t, oldest first), the
wall-clock time of the last frame, the scene events perceived in the same span, the
tracker's latest scene state and the robot's recent dispatches. It answers a
``Prediction`` in the paper's schema ``{observation, reasoning, task_index}`` where
``task_index`` is a position in the scenario's task catalogue or ``NO_ACT`` (-1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from pam.memory.catalog import NO_ACT
from pam.memory.model import Memory
from pam.perception import WINDOW_SIZE, WINDOW_STRIDE_S, Observation, SceneEvent
from pam.vlm import errors

__all__ = [
    "NO_ACT",
    "WINDOW_SIZE",
    "WINDOW_STRIDE_S",
    "Observation",
    "Prediction",
    "SceneEvent",
    "TaskPredictor",
    "error_kind",
]


@dataclass(frozen=True)
class Prediction:
    """A predictor's answer for one tick.

    ``task_index`` is the catalogue index of the task to dispatch, or ``NO_ACT``. When the
    backend's answer could not be used, ``task_index`` is ``NO_ACT`` and ``error`` says why,
    as ``"<kind>: <detail>"`` (kinds: see ``pam.vlm.errors.ERROR_KINDS``). ``raw`` keeps
    the text the backend returned, for the log.
    """

    observation: str
    reasoning: str
    task_index: int
    error: str | None = None
    raw: str | None = field(default=None, compare=False)
    # Other tasks the backend also found due, best first (a backend that ranks its
    # candidates, like the embedded one): the decision step falls back on them when the
    # hard safety rules veto ``task_index``. Empty for backends that answer one task.
    alternatives: tuple[int, ...] = ()
    # The latest time (the window's clock) at which starting ``task_index`` still comes
    # before the person usually does it themselves, by the backend's evidence (the embedded
    # one: the soonest the person acted after such a cue, from the rule's provenance); None
    # when the backend does not know. The decision step does not start a task that the
    # robot cannot reach by then (``pam.predictor.step.decide``'s ``start_lead_s``).
    start_by: float | None = field(default=None, compare=False)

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
    return errors.error_kind(prediction.error)


@runtime_checkable
class TaskPredictor(Protocol):
    """System 2: decides each tick whether to dispatch a catalogue task.

    The runtime constructs a predictor with the scenario's catalogue and the current memory
    (None for the zero-shot baseline), calls ``predict`` once per tick, calls ``set_memory``
    whenever the memory service publishes a new version (between ticks, possibly from
    another thread), and ``reset`` at the start of each day.
    """

    def predict(self, window: Observation) -> Prediction:
        """The decision for the tick whose last frame is ``window.t``; never raises."""
        ...

    def set_memory(self, memory: Memory | None) -> None:
        """Use ``memory`` from the next tick on (None: no memory)."""
        ...

    def reset(self) -> None:
        """Forget per-day state (tracked phase, recent events); the memory is kept."""
        ...
