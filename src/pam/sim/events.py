"""Scene events as a perception module would report them, worded from a paraphrase bank.

Each event kind has several phrasings and the one used is drawn from a seeded generator,
so no consumer can rely on exact strings (they should use ``kind`` and ``objects``, or
read the caption as language). ``PerceptionNoise`` makes the stream imperfect: events are
missed, reported late, or invented (spurious), all seeded.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

# {o}: the main object, {t}: the target (pour), {dest}: where the robot put something.
PARAPHRASES: dict[str, tuple[str, ...]] = {
    "enter": (
        "Person walks up to the desk{carrying}",
        "Person arrives at the desk{carrying}",
        "Someone comes to the desk{carrying}",
    ),
    "leave": (
        "Person leaves the desk",
        "Person walks away from the desk",
        "The person exits the scene",
    ),
    "sit_down": (
        "Person sits down at the desk",
        "Person takes a seat at the desk",
        "Person settles into the chair",
    ),
    "stand_up": ("Person stands up", "Person gets up from the chair", "Person rises from the seat"),
    "place": (
        "Person places the {o} on the desk",
        "Person puts the {o} down on the desk",
        "Person sets the {o} down in front of them",
    ),
    "fetch_from_storage": (
        "Person takes the {o} from the storage corner",
        "Person grabs the {o} from storage",
        "Person brings the {o} over from the shelf",
    ),
    "take": ("Person picks up the {o}", "Person takes the {o}", "Person grabs the {o}"),
    "pour_start": (
        "Person starts pouring {o} into the {t}",
        "Person begins to pour the {o} into the {t}",
        "Person tilts the {o} over the {t}",
    ),
    "pour_end": (
        "Person finishes pouring {o}",
        "Person is done pouring the {o}",
        "Person stops pouring and puts the {o} down",
    ),
    "eat_start": (
        "Person starts eating from the {o}",
        "Person begins to eat",
        "Person digs into the {o}",
    ),
    "eat_end": ("Person finishes eating", "Person stops eating", "Person is done with the {o}"),
    "drink_start": (
        "Person drinks from the {o}",
        "Person takes a sip of the {o}",
        "Person raises the {o} to drink",
    ),
    "drink_end": (
        "Person puts the {o} down after drinking",
        "Person stops drinking",
        "Person lowers the {o}",
    ),
    "use_start": ("Person uses the {o}", "Person handles the {o}", "Person is busy with the {o}"),
    "use_end": (
        "Person puts the {o} down",
        "Person is done with the {o}",
        "Person stops using the {o}",
    ),
    "take_pill": (
        "Person takes a pill from the {o}",
        "Person shakes a pill out of the {o}",
        "Person swallows a pill from the {o}",
    ),
    "wipe_start": (
        "Person wipes their mouth with the {o}",
        "Person uses the {o} on their face",
        "Person starts wiping with the {o}",
    ),
    "wipe_end": (
        "Person finishes wiping",
        "Person is done wiping their mouth",
        "Person lowers the {o}",
    ),
    "type_start": (
        "Person starts typing on the {o}",
        "Person begins working on the {o}",
        "Person types on the {o}",
    ),
    "type_end": (
        "Person stops typing",
        "Person pauses their work on the {o}",
        "Person takes their hands off the {o}",
    ),
    "open": (
        "Person opens the {o}",
        "Person flips the {o} open",
        "Person lifts the lid of the {o}",
    ),
    "close": ("Person closes the {o}", "Person shuts the {o}", "Person folds the {o} closed"),
    "set_aside": (
        "Person pushes the {o} aside",
        "Person sets the {o} aside",
        "Person moves the {o} out of the way",
    ),
    "put_back": (
        "Person puts the {o} back in storage",
        "Person returns the {o} to the storage corner",
        "Person puts the {o} away",
    ),
    "throw_away": (
        "Person throws the {o} in the trash",
        "Person discards the {o}",
        "Person drops the {o} into the trash can",
    ),
    "robot_pick": ("The robot picks up the {o}", "Robot grasps the {o}", "The arm lifts the {o}"),
    "robot_place": (
        "The robot places the {o} {dest}",
        "Robot puts the {o} down {dest}",
        "The arm sets the {o} {dest}",
    ),
    "robot_refused": (
        "The robot stops short of the {o}",
        "Robot backs off from the {o}",
        "The arm withdraws without the {o}",
    ),
}

# Kinds reported at their start and at their end; every other kind is reported once.
DURATIVE = frozenset({"pour", "eat", "drink", "use", "wipe", "type"})
# Kinds reported when they begin (the rest when they are done).
AT_START = frozenset({"enter", "leave"})

DESTINATION_WORDS = {
    "near_person": "next to the person",
    "storage": "in the storage area",
    "trash": "in the trash can",
    "desk": "on the desk",
}


def display_name(name: str) -> str:
    """The object as a caption names it: 'wet_wipe' -> 'wet wipe'."""
    return name.replace("_", " ")


@dataclass(frozen=True)
class SceneEvent:
    """One perceived event (the fields of pam.v1.SceneEvent; ``time`` is seconds of ``day``)."""

    day: int
    time: float
    caption: str
    kind: str
    actor: str
    objects: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "time": {"day": self.day, "t_s": round(self.time, 3)},
            "caption": self.caption,
            "kind": self.kind,
            "actor": self.actor,
            "objects": list(self.objects),
        }


class Captioner:
    """Words events from the paraphrase bank with its own seeded generator."""

    def __init__(self, seed: str) -> None:
        self.rng = random.Random(f"{seed}:captions")

    def caption(
        self, kind: str, objects: tuple[str, ...], dest: str = "", carrying: tuple[str, ...] = ()
    ) -> str:
        template = self.rng.choice(PARAPHRASES[kind])
        names = [display_name(o) for o in objects]
        carried = (
            " carrying the " + " and the ".join(display_name(c) for c in carrying)
            if carrying
            else ""
        )
        return template.format(
            o=names[0] if names else "object",
            t=names[1] if len(names) > 1 else "bowl",
            dest=DESTINATION_WORDS.get(dest, dest),
            carrying=carried,
        )


@dataclass(frozen=True)
class PerceptionNoise:
    """Seeded perception noise on the event stream (all zero: a perfect perceiver).

    ``miss``: probability an event is never reported. ``late``: probability it is reported
    late, by a delay drawn uniformly in (0, ``late_max_s``]. ``spurious_per_min``: rate of
    invented events (a random kind and a random object of the scene).
    """

    miss: float = 0.0
    late: float = 0.0
    late_max_s: float = 3.0
    spurious_per_min: float = 0.0

    def __post_init__(self) -> None:
        for name in ("miss", "late"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {value}")
        if self.late_max_s <= 0:
            raise ValueError(f"late_max_s must be > 0, got {self.late_max_s}")
        if self.spurious_per_min < 0:
            raise ValueError(f"spurious_per_min must be >= 0, got {self.spurious_per_min}")

    def to_json(self) -> dict[str, float]:
        return {
            "miss": self.miss,
            "late": self.late,
            "late_max_s": self.late_max_s,
            "spurious_per_min": self.spurious_per_min,
        }


@dataclass
class Perceiver:
    """Turns true events into perceived ones, tick by tick, under ``PerceptionNoise``."""

    noise: PerceptionNoise
    seed: str
    day: int
    objects: tuple[str, ...]
    captioner: Captioner
    _pending: list[tuple[float, int, SceneEvent]] = field(default_factory=list)
    _count: int = 0

    def __post_init__(self) -> None:
        self.rng = random.Random(f"{self.seed}:noise")

    def observe(self, event: SceneEvent) -> None:
        """A true event happened; schedule what perception will report of it."""
        if self.noise.miss and self.rng.random() < self.noise.miss:
            return
        delay = 0.0
        if self.noise.late and self.rng.random() < self.noise.late:
            delay = self.rng.uniform(0.0, self.noise.late_max_s) or self.noise.late_max_s
        self._push(event.time + delay, event if not delay else _at(event, event.time + delay))

    def release(self, now: float, dt: float) -> list[SceneEvent]:
        """Events perceived up to ``now`` (including spurious ones of this tick)."""
        if (
            self.noise.spurious_per_min
            and self.rng.random() < self.noise.spurious_per_min * dt / 60.0
        ):
            kind = self.rng.choice(sorted(PARAPHRASES))
            obj = (self.rng.choice(self.objects),) if self.objects else ()
            actor = "robot" if kind.startswith("robot") else "person"
            caption = self.captioner.caption(kind, obj, dest="desk")
            self._push(now, SceneEvent(self.day, now, caption, kind, actor, obj))
        out = []
        while self._pending and self._pending[0][0] <= now + 1e-9:
            out.append(self._pending.pop(0)[2])
        return out

    def flush(self) -> list[SceneEvent]:
        """Every event still pending (late ones), at the end of the day."""
        out = [e for _, _, e in self._pending]
        self._pending.clear()
        return out

    def _push(self, when: float, event: SceneEvent) -> None:
        self._count += 1
        self._pending.append((when, self._count, event))
        self._pending.sort(key=lambda x: (x[0], x[1]))


def _at(event: SceneEvent, time: float) -> SceneEvent:
    return SceneEvent(event.day, time, event.caption, event.kind, event.actor, event.objects)
