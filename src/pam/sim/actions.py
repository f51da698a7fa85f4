"""The ground-truth action log: who did what, when (actions.jsonl, one record a line)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

ACTORS = ("person", "robot")


@dataclass
class ActionRecord:
    """One action of the person or the robot.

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
    def from_json(cls, data: dict[str, Any]) -> ActionRecord:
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
