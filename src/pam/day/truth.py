"""The ground truth of a simulated (or annotated) day: only the scorer and the simulator read it.

A day folder keeps it under ``truth/`` (docs/day-format.md): who did what when
(``ActionRecord``), when each task was the natural intervention (``TaskOccurrence``) and
the per-frame label (``FrameLabel``). System 2 never sees any of it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

ACTORS = ("person", "robot")


@dataclass
class ActionRecord:
    """One action of the person or the robot (a line of truth/actions.jsonl).

    Person actions carry the routine ``step`` and ``phase`` they come from; ``reaction``
    says why the person did something the plan did not contain (undoing or working around
    the robot). ``kind`` 'skip' records a planned step the person did not need to do, and
    'wait' a pause while the robot held something they needed. Robot actions are
    'pick_place' with a ``destination`` and a ``result`` ('done' or 'refused', with the
    ``reason``). Times are seconds since the day started.
    """

    t_start: float
    t_end: float
    actor: str
    kind: str
    objects: tuple[str, ...] = ()
    step: str | None = None
    phase: str | None = None
    reaction: str | None = None
    sets: dict[str, str] = field(default_factory=dict)
    destination: str | None = None
    result: str | None = None
    reason: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "t_start": round(self.t_start, 3),
            "t_end": round(self.t_end, 3),
            "actor": self.actor,
            "kind": self.kind,
            "objects": list(self.objects),
            "step": self.step,
            "phase": self.phase,
            "reaction": self.reaction,
            "sets": dict(sorted(self.sets.items())),
            "destination": self.destination,
            "result": self.result,
            "reason": self.reason,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ActionRecord:
        return cls(
            t_start=float(data["t_start"]),
            t_end=float(data["t_end"]),
            actor=str(data["actor"]),
            kind=str(data["kind"]),
            objects=tuple(data.get("objects") or ()),
            step=data.get("step"),
            phase=data.get("phase"),
            reaction=data.get("reaction"),
            sets=dict(data.get("sets") or {}),
            destination=data.get("destination"),
            result=data.get("result"),
            reason=data.get("reason"),
        )


@dataclass(frozen=True)
class TaskOccurrence:
    """One time a task was appropriate: [appropriate_from, appropriate_until) in seconds.

    ``done_by`` is 'person', 'robot' or None (nobody, e.g. a consumable left on the desk);
    ``person_done`` is when the person completed it themselves (None otherwise).
    First-fire delay is measured from ``appropriate_from``; a missed prediction defaults to
    ``person_done`` (or ``appropriate_until`` when the person never did it).
    """

    task_id: str
    task_index: int
    object: str
    appropriate_from: float
    appropriate_until: float
    person_done: float | None
    done_by: str | None

    @property
    def deadline(self) -> float:
        """When a missed occurrence stops counting: the person's own completion, else its end."""
        return self.person_done if self.person_done is not None else self.appropriate_until

    def to_json(self) -> dict[str, Any]:
        return {
            "task_id": self.task_id,
            "task_index": self.task_index,
            "object": self.object,
            "appropriate_from": round(self.appropriate_from, 3),
            "appropriate_until": round(self.appropriate_until, 3),
            "person_done": None if self.person_done is None else round(self.person_done, 3),
            "done_by": self.done_by,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TaskOccurrence:
        pd = data.get("person_done")
        return cls(
            task_id=str(data["task_id"]),
            task_index=int(data["task_index"]),
            object=str(data["object"]),
            appropriate_from=float(data["appropriate_from"]),
            appropriate_until=float(data["appropriate_until"]),
            person_done=None if pd is None else float(pd),
            done_by=data.get("done_by"),
        )


@dataclass(frozen=True)
class FrameLabel:
    """The label of one frame: ``pam.memory.catalog.NO_ACT_LABEL`` or a task id, at ``t_s`` seconds."""

    frame: int
    t_s: float
    label: str
