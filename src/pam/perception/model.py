"""The perception types: the only inputs System 2 ever gets.

A predictor, a reflector and every baseline receive these types and nothing else: the scene
events a perception module reported (with its noise: missed, late, invented), the scene
state a detector and tracker reported (object places, what the person holds or touches,
posture; also noisy), the camera frames, and the robot's own dispatches with what became of
them. The simulator's truth (its action log, its true state, the labels) never reaches
System 2: only the scorer and the simulated person read it.

- ``SceneEvent``: one reported event (``pam.v1.SceneEvent``). ``kind``, ``actor`` and
  ``objects`` are the structured fields of a perception module that gives them; a plain
  video captioner gives only the caption, and then they are empty.
- ``SceneState``: one tracker report (``pam.v1.SceneState``) with ``ObjectSeen`` entries.
- ``RobotOutcome``: one of the robot's own dispatches and its outcome.
- ``Observation``: one tick's input to a predictor (frames, events, state, outcomes).
- ``DayObservation``: one day's input to a reflector.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from pam.memory.catalog import TaskCatalog

WINDOW_SIZE = 5  # W in the paper (appendix A.2): frames t, t-2, ..., t-8 of the 1 fps feed
WINDOW_STRIDE_S = 2

# Where a tracker can see an object. 'hand' is the person's hand, 'gripper' the robot's.
PLACES: tuple[str, ...] = ("storage", "desk", "near_person", "hand", "gripper", "trash", "gone")
ON_DESK: frozenset[str] = frozenset({"desk", "near_person"})
POSTURES: tuple[str, ...] = ("absent", "standing", "seated")
ACTORS: tuple[str, ...] = ("person", "robot")
# What became of a dispatch: 'dispatched' when only the decision is known (a replayed day,
# where no arm moved), then the executor's 'accepted' / 'refused', 'succeeded' / 'failed'.
OUTCOMES: tuple[str, ...] = ("dispatched", "accepted", "refused", "succeeded", "failed")


@dataclass(frozen=True)
class SceneEvent:
    """One perceived event; ``t`` is seconds since the start of the day (when reported)."""

    t: float
    caption: str  # natural language, e.g. "Person sits down at the desk"
    kind: str = ""  # a structured perception module's event kind; '' from a captioner
    actor: str = ""  # 'person', 'robot', or '' when perception does not say
    objects: tuple[str, ...] = ()  # object names, main object first; () when not given

    @property
    def structured(self) -> bool:
        return bool(self.kind)

    def to_json(self, day: int) -> dict[str, Any]:
        """The events.jsonl line (the fields of pam.v1.SceneEvent)."""
        return {
            "time": {"day": day, "t_s": round(self.t, 3)},
            "caption": self.caption,
            "kind": self.kind,
            "actor": self.actor,
            "objects": list(self.objects),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SceneEvent:
        return cls(
            t=float(data["time"]["t_s"]),
            caption=str(data["caption"]),
            kind=str(data.get("kind") or ""),
            actor=str(data.get("actor") or ""),
            objects=tuple(str(o) for o in data.get("objects") or ()),
        )


@dataclass(frozen=True)
class ObjectSeen:
    """One object as the tracker reports it."""

    name: str  # the detector's label, e.g. "wet_wipe"
    place: str  # one of PLACES
    touched: bool = False  # held by the person or in contact with their hands
    state: str = ""  # a visible state the detector reports ("empty", "open"), or ''
    position: tuple[float, float, float] | None = None  # metres, desk frame


@dataclass(frozen=True)
class SceneState:
    """One tracker report. Objects it does not see are absent (unknown, not 'gone')."""

    t: float
    posture: str = "absent"  # one of POSTURES
    holding: tuple[str, ...] = ()  # objects in the person's hands
    objects: tuple[ObjectSeen, ...] = ()
    activity: str = ""  # an activity label, when the perception module gives one

    def object(self, name: str) -> ObjectSeen | None:
        return next((o for o in self.objects if o.name == name), None)

    @property
    def places(self) -> dict[str, str]:
        return {o.name: o.place for o in self.objects}

    @property
    def held(self) -> frozenset[str]:
        """What the person holds or touches: the robot must leave it alone."""
        return frozenset(self.holding) | {o.name for o in self.objects if o.touched}

    def to_json(self, day: int) -> dict[str, Any]:
        """The scene.jsonl line (the fields of pam.v1.SceneState)."""
        return {
            "time": {"day": day, "t_s": round(self.t, 3)},
            "person": {
                "posture": self.posture,
                "activity": self.activity,
                "holding": list(self.holding),
            },
            "objects": [
                {
                    "name": o.name,
                    "place": o.place,
                    **({"pose": {"position": list(o.position)}} if o.position else {}),
                    "touched_by_person": o.touched,
                    "state": o.state,
                }
                for o in self.objects
            ],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SceneState:
        person = data.get("person") or {}
        objects = []
        for o in data.get("objects") or ():
            pos = (o.get("pose") or {}).get("position")
            objects.append(
                ObjectSeen(
                    name=str(o["name"]),
                    place=str(o["place"]),
                    touched=bool(o.get("touched_by_person", False)),
                    state=str(o.get("state") or ""),
                    position=tuple(float(c) for c in pos) if pos else None,
                )
            )
        return cls(
            t=float(data["time"]["t_s"]),
            posture=str(person.get("posture", "absent")),
            holding=tuple(str(h) for h in person.get("holding") or ()),
            objects=tuple(objects),
            activity=str(person.get("activity") or ""),
        )


@dataclass(frozen=True)
class RobotOutcome:
    """One of the robot's own dispatches and what became of it (robot.jsonl)."""

    t: float  # when it happened (the decision, or the executor's report)
    task_index: int  # catalogue index
    action: str
    outcome: str  # one of OUTCOMES
    reason: str = ""  # why it was refused or failed

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")

    def to_json(self, day: int) -> dict[str, Any]:
        return {
            "time": {"day": day, "t_s": round(self.t, 3)},
            "task_index": self.task_index,
            "action": self.action,
            "outcome": self.outcome,
            "reason": self.reason,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RobotOutcome:
        return cls(
            t=float(data["time"]["t_s"]),
            task_index=int(data["task_index"]),
            action=str(data.get("action") or ""),
            outcome=str(data["outcome"]),
            reason=str(data.get("reason") or ""),
        )


@dataclass(frozen=True)
class Observation:
    """The input of one predictor tick.

    ``frames`` are JPEG bytes, oldest first, at most ``WINDOW_SIZE``: the frames at t-8,
    t-6, ..., t of the 1 fps feed, each the two back cameras side by side. ``events`` are
    the events reported in the same span, oldest first; ``state`` the latest tracker
    report (None when there is no tracker) and ``states`` the recent ones; ``robot`` the
    robot's recent dispatches.
    """

    t: float  # seconds since the start of the day, of the last frame
    frames: tuple[bytes, ...] = ()
    wall_clock: datetime | None = None
    events: tuple[SceneEvent, ...] = ()
    state: SceneState | None = None
    robot: tuple[RobotOutcome, ...] = ()
    # The tracker's recent reports, oldest first, back to a few seconds before the window's
    # first event (the last one is ``state``): what changed around each event.
    states: tuple[SceneState, ...] = ()

    def __post_init__(self) -> None:
        if len(self.frames) > WINDOW_SIZE:
            raise ValueError(f"a window holds at most {WINDOW_SIZE} frames, got {len(self.frames)}")
        if any(not isinstance(f, bytes | bytearray) for f in self.frames):
            raise TypeError("frames must be JPEG bytes")

    @property
    def clock_text(self) -> str:
        """The time a prompt shows: the wall clock if known, else seconds into the day."""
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
class DayObservation:
    """Everything a reflector may know about one day.

    ``frames`` are the day's 1 fps frames (JPEG bytes or paths), oldest first, each the
    back-camera pair; ``states`` the tracker's reports in time order; ``robot`` the robot's
    dispatches and outcomes; ``feedback`` the person's words, or ''.
    """

    day: int  # 1-based
    catalog: TaskCatalog
    events: tuple[SceneEvent, ...] = ()
    states: Sequence[SceneState] = ()
    robot: tuple[RobotOutcome, ...] = ()
    frames: Sequence[bytes | Path] = ()
    fps: float = 1.0
    duration_s: float = 0.0
    feedback: str = ""
    # A replayed day: the robot's decisions were not carried out (no arm moved).
    replayed: bool = field(default=False)

    def __post_init__(self) -> None:
        if self.day < 1:
            raise ValueError(f"day must be 1 or more, got {self.day}")

    @property
    def dispatches(self) -> list[tuple[float, int]]:
        """(t, task index) of every dispatch the robot made (or, replayed, would have)."""
        return [(r.t, r.task_index) for r in self.robot if r.outcome in ("dispatched", "accepted")]


__all__ = [
    "ACTORS",
    "ON_DESK",
    "OUTCOMES",
    "PLACES",
    "POSTURES",
    "WINDOW_SIZE",
    "WINDOW_STRIDE_S",
    "DayObservation",
    "ObjectSeen",
    "Observation",
    "RobotOutcome",
    "SceneEvent",
    "SceneState",
]
