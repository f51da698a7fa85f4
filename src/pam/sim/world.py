"""The world model of the simulated desk, in plain Python (no rendering).

It holds where each object is (one of ``PLACES``), its free-form state and who moved it
last, and the person's posture, activity and what they hold or touch. The person model
and the robot change it; ``snapshot`` gives the per-tick state (the shape of
``pam.v1.SceneState``) with object poses from the shared ``DeskLayout``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pam.perception import PLACES
from pam.sim.layout import GRIPPER_HOME, DeskLayout, Vec3
from pam.sim.routine import ObjectSpec

ON_DESK = ("desk", "near_person")


@dataclass
class ObjectRecord:
    """One object's state. ``moved_by`` is 'person', 'robot' or '' (never moved)."""

    name: str
    place: str
    state: str = ""
    moved_by: str = ""


@dataclass
class PersonRecord:
    """The person's posture ('absent', 'standing', 'seated'), activity and hands."""

    posture: str = "absent"
    activity: str = "absent"
    holding: list[str] = field(default_factory=list)
    touching: set[str] = field(default_factory=set)
    reach: Vec3 | None = None  # where the right hand is, when it is not at rest


class World:
    """Object places and the person's state at the current tick."""

    def __init__(
        self, objects: tuple[ObjectSpec, ...], start: dict[str, str], tick_hz: float
    ) -> None:
        self.layout = DeskLayout(objects)
        self.specs = {o.name: o for o in objects}
        self.objects: dict[str, ObjectRecord] = {}
        self.person = PersonRecord()
        self.tick = 0
        self.tick_hz = tick_hz
        # The robot's gripper point (world frame); an arm model or the ScriptedArm moves it.
        self.gripper: Vec3 = GRIPPER_HOME
        for o in objects:
            place = start.get(o.name, o.start)
            # Objects that start in the hand are carried in on 'enter'; until then they are
            # outside the scene.
            self.objects[o.name] = ObjectRecord(
                o.name, "gone" if place == "hand" else place, o.state
            )
        self.arrives_with = [o.name for o in objects if start.get(o.name, o.start) == "hand"]

    @property
    def time(self) -> float:
        """Seconds since the day started."""
        return self.tick / self.tick_hz

    def place_of(self, name: str) -> str:
        """The object's place, one of PLACES."""
        return self.objects[name].place

    def move(self, name: str, place: str, by: str) -> None:
        """Put an object in a place, keeping the person's hands consistent."""
        assert place in PLACES, place
        rec = self.objects[name]
        if rec.place == "hand" and place != "hand" and name in self.person.holding:
            self.person.holding.remove(name)
        if place == "hand" and name not in self.person.holding:
            self.person.holding.append(name)
        rec.place = place
        rec.moved_by = by

    def is_touched(self, name: str) -> bool:
        """Held by the person or in contact with their hands (the robot may not take it)."""
        return name in self.person.holding or name in self.person.touching

    def position(self, name: str) -> Vec3:
        """Where the object is (metres, world frame), from its place and the person's pose."""
        rec = self.objects[name]
        if rec.place == "hand":
            p = self.person
            hand = self.layout.hand_point(p.posture, p.activity, p.reach)
            return (hand[0], hand[1], hand[2] - 0.02)
        if rec.place == "gripper":
            g = self.gripper
            return (g[0], g[1], g[2] - 0.05)
        return self.layout.resting(name, rec.place)

    def snapshot(self, day: int) -> dict[str, Any]:
        """The state of this tick, as written to state.jsonl (fields of pam.v1.SceneState)."""
        p = self.person
        return {
            "time": {"day": day, "t_s": round(self.time, 3)},
            "person": {"posture": p.posture, "activity": p.activity, "holding": list(p.holding)},
            "objects": [
                {
                    "name": r.name,
                    "place": r.place,
                    "pose": {"position": [round(c, 3) for c in self.position(r.name)]},
                    "touched_by_person": self.is_touched(r.name),
                    "state": r.state,
                }
                for r in self.objects.values()
            ],
        }
