"""The simulated perception module: what a camera-based detector, tracker and captioner report.

The simulator knows the truth; the robot sees only what this module reports, with seeded
errors of the kinds real perception makes:

- **events** (``EventPerceiver``): missed, reported late, or invented (spurious); worded
  by a caption bank; with their structured fields (kind, actor, objects) or, with
  ``Perception.structured`` off, as a plain captioner gives them (text only);
- **scene state** (``StateTracker``): object places, what the person holds or touches and
  their posture, each change possibly seen late (a hold noticed a second after it began),
  plus transient glitches (an object at a wrong place, or not detected, for a moment).

``Perception.to_json`` goes into each day's meta.json, so a day says how it was perceived.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field, replace
from typing import Any

from pam.perception import ObjectSeen, SceneEvent, SceneState
from pam.sim.captions import KINDS, Captioner, load_caption_bank

# Places a glitch may wrongly report (a detector confuses the regions of the desk).
_GLITCH_PLACES = ("storage", "desk", "near_person")


@dataclass(frozen=True)
class PerceptionNoise:
    """Seeded perception noise (all zero: a perfect perceiver).

    Events: ``miss`` is the probability an event is never reported; ``late`` that it is
    reported late, by a delay drawn uniformly in (0, ``late_max_s``]; ``spurious_per_min``
    the rate of invented events (a random kind and a random object of the scene).
    Scene state: ``state_late`` is the probability that a change (an object's place or
    contact, the posture) is seen late, by up to ``state_late_max_s``; ``glitch_per_min``
    the rate of transient tracker errors, each lasting up to ``glitch_max_s``.
    """

    miss: float = 0.0
    late: float = 0.0
    late_max_s: float = 3.0
    spurious_per_min: float = 0.0
    state_late: float = 0.0
    state_late_max_s: float = 1.5
    glitch_per_min: float = 0.0
    glitch_max_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("miss", "late", "state_late"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {value}")
        for name in ("late_max_s", "state_late_max_s", "glitch_max_s"):
            value = getattr(self, name)
            if not 0.0 < value <= 60.0:
                raise ValueError(f"{name} must be in (0, 60] seconds, got {value}")
        for name in ("spurious_per_min", "glitch_per_min"):
            value = getattr(self, name)
            if not 0.0 <= value <= 600.0:
                raise ValueError(f"{name} must be in [0, 600] per minute, got {value}")

    def to_json(self) -> dict[str, float]:
        return {
            "miss": self.miss,
            "late": self.late,
            "late_max_s": self.late_max_s,
            "spurious_per_min": self.spurious_per_min,
            "state_late": self.state_late,
            "state_late_max_s": self.state_late_max_s,
            "glitch_per_min": self.glitch_per_min,
            "glitch_max_s": self.glitch_max_s,
        }


# A plausible camera-based perception module, fixed before any result was seen: an event
# detector that misses one event in ten, reports one in five up to 3 s late and invents one
# every two minutes; a tracker that sees one change in three up to 1.5 s late and glitches
# once a minute (an object at a wrong place, or unseen, for up to 2 s). The evaluation's
# default and robot_sim's.
REALISTIC_NOISE = PerceptionNoise(
    miss=0.1,
    late=0.2,
    late_max_s=3.0,
    spurious_per_min=0.5,
    state_late=0.3,
    state_late_max_s=1.5,
    glitch_per_min=1.0,
    glitch_max_s=2.0,
)
PERCEPTION_PRESETS = {"realistic": REALISTIC_NOISE, "perfect": PerceptionNoise()}


@dataclass(frozen=True)
class Perception:
    """How the simulated perception module reports a day."""

    noise: PerceptionNoise = field(default_factory=PerceptionNoise)
    captions: str = "default"  # a shipped caption bank's name, or a bank file
    structured: bool = True  # events carry kind, actor and objects (False: caption text only)

    def __post_init__(self) -> None:
        load_caption_bank(self.captions)  # fail now, with the file's problems, not mid-day

    def to_json(self) -> dict[str, Any]:
        bank = load_caption_bank(self.captions)
        return {
            "noise": self.noise.to_json(),
            "captions": bank.name,
            "structured": self.structured,
        }


class EventPerceiver:
    """Turns true events into perceived ones, tick by tick, under ``PerceptionNoise``."""

    def __init__(
        self,
        perception: Perception,
        seed: str,
        objects: tuple[str, ...],
        captioner: Captioner,
    ) -> None:
        self.noise = perception.noise
        self.structured = perception.structured
        self.objects = objects
        self.captioner = captioner
        self.rng = random.Random(f"{seed}:noise")
        self._pending: list[tuple[float, int, SceneEvent]] = []
        self._count = 0

    def observe(self, event: SceneEvent) -> None:
        """A true event happened; schedule what perception will report of it."""
        if self.noise.miss and self.rng.random() < self.noise.miss:
            return
        delay = 0.0
        if self.noise.late and self.rng.random() < self.noise.late:
            delay = self.rng.uniform(0.0, self.noise.late_max_s) or self.noise.late_max_s
        self._push(event.t + delay, replace(event, t=event.t + delay))

    def release(self, now: float, dt: float) -> list[SceneEvent]:
        """Events perceived up to ``now`` (including spurious ones of this tick)."""
        if (
            self.noise.spurious_per_min
            and self.rng.random() < self.noise.spurious_per_min * dt / 60.0
        ):
            kind = self.rng.choice(sorted(KINDS))
            obj = (self.rng.choice(self.objects),) if self.objects else ()
            actor = "robot" if kind.startswith("robot") else "person"
            caption = self.captioner.caption(kind, obj, dest="desk")
            self._push(now, SceneEvent(now, caption, kind, actor, obj))
        out = []
        while self._pending and self._pending[0][0] <= now + 1e-9:
            out.append(self._report(self._pending.pop(0)[2]))
        return out

    def flush(self) -> list[SceneEvent]:
        """Every event still pending (late ones), at the end of the day."""
        out = [self._report(e) for _, _, e in self._pending]
        self._pending.clear()
        return out

    def _report(self, event: SceneEvent) -> SceneEvent:
        return event if self.structured else SceneEvent(event.t, event.caption)

    def _push(self, when: float, event: SceneEvent) -> None:
        self._count += 1
        self._pending.append((when, self._count, event))
        self._pending.sort(key=lambda x: (x[0], x[1]))


@dataclass
class _Seen:
    """What the tracker currently reports of one object, and a change waiting to be seen."""

    place: str
    touched: bool
    state: str
    pending: tuple[float, str, bool, str] | None = None  # (visible at, place, touched, state)


class StateTracker:
    """Turns the true scene state into the tracker's report, tick by tick.

    Each change of an object's (place, contact, state) or of the posture is seen at once,
    or (with probability ``state_late``) after a delay; a change that happens while an
    earlier one is still pending replaces it. Glitches, at ``glitch_per_min``, report one
    object at a wrong place of the desk or not at all for a moment.
    """

    def __init__(self, noise: PerceptionNoise, seed: str) -> None:
        self.noise = noise
        self.rng = random.Random(f"{seed}:tracker")
        self._objects: dict[str, _Seen] = {}
        self._posture: tuple[str, tuple[float, str] | None] = ("absent", None)
        self._glitch: tuple[float, str, str | None] | None = None  # (until, object, place)

    def _delay(self) -> float:
        n = self.noise
        if n.state_late and self.rng.random() < n.state_late:
            return self.rng.uniform(0.0, n.state_late_max_s)
        return 0.0

    def observe(self, truth: dict[str, Any], dt: float) -> SceneState:
        """The report for the true state ``truth`` (a truth/state.jsonl record)."""
        t = float(truth["time"]["t_s"])
        objects: list[ObjectSeen] = []
        for o in truth["objects"]:
            name = o["name"]
            true = (o["place"], bool(o.get("touched_by_person")), str(o.get("state") or ""))
            seen = self._objects.get(name)
            if seen is None:
                seen = self._objects[name] = _Seen(*true)
            elif true == (seen.place, seen.touched, seen.state):
                seen.pending = None  # changed back before the change was seen
            elif seen.pending is None or seen.pending[1:] != true:
                seen.pending = (t + self._delay(), *true)
            if seen.pending is not None and seen.pending[0] <= t + 1e-9:
                _, seen.place, seen.touched, seen.state = seen.pending
                seen.pending = None
            pos = (o.get("pose") or {}).get("position")
            objects.append(
                ObjectSeen(name, seen.place, seen.touched, seen.state, tuple(pos) if pos else None)
            )
        objects = self._glitched(t, dt, objects)
        posture = self._seen_posture(truth["person"]["posture"], t)
        holding = tuple(o.name for o in objects if o.place == "hand")
        return SceneState(t=t, posture=posture, holding=holding, objects=tuple(objects))

    def _seen_posture(self, true: str, t: float) -> str:
        seen, pending = self._posture
        if true == seen:
            pending = None
        elif pending is None or pending[1] != true:
            pending = (t + self._delay(), true)
        if pending is not None and pending[0] <= t + 1e-9:
            seen, pending = pending[1], None
        self._posture = (seen, pending)
        return seen

    def _glitched(self, t: float, dt: float, objects: list[ObjectSeen]) -> list[ObjectSeen]:
        n = self.noise
        if self._glitch is not None and self._glitch[0] <= t:
            self._glitch = None
        visible = [o for o in objects if o.place not in ("gone", "hand", "gripper")]
        if (
            self._glitch is None
            and n.glitch_per_min
            and visible
            and self.rng.random() < n.glitch_per_min * dt / 60.0
        ):
            victim = self.rng.choice(visible)
            wrong = [p for p in _GLITCH_PLACES if p != victim.place]
            place = self.rng.choice(wrong) if self.rng.random() < 0.5 else None  # None: missed
            self._glitch = (t + self.rng.uniform(0.2, n.glitch_max_s), victim.name, place)
        if self._glitch is None:
            return objects
        _, name, place = self._glitch
        out = []
        for o in objects:
            if o.name != name:
                out.append(o)
            elif place is not None:
                out.append(replace(o, place=place))
        return out
