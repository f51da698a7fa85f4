"""The person: plays a day's plan step by step and reacts to what the robot did.

Closed loop, at each step boundary the person looks at the world:

* a step the robot already did is skipped (fetching what is already on the desk,
  putting back what is already stored, throwing away what is already in the trash);
* an object a step needs that the robot took away is fetched back from storage first,
  and one the robot is carrying is waited for, as is one the robot's moving gripper is at
  (reaching for it, or just letting go of it);
* a reach that would put the person's arm where the robot's moving hand is waits until
  the hand is still or gone (nobody reaches across a moving arm);
* an object the robot brought that no remaining step needs is put back (undone);
* a step whose object is gone for good (trash) is given up.

Every such decision is in the action log ('skip', 'wait', or an action with a
``reaction``). The robot can never take what the person holds or touches (see robot.py).
"""

from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from pam.day.truth import ActionRecord
from pam.sim.layout import TRASH_CENTRE, TRASH_RIM, Vec3, elbow
from pam.sim.routine import DayPlan, PlannedStep, Step
from pam.sim.world import ON_DESK, World

# Where a held object ends after a step, unless the step says ``ends_in``.
END_PLACE = {
    "place": "near_person",
    "fetch_from_storage": "near_person",
    "pour": "near_person",
    "drink": "near_person",
    "use": "near_person",
    "take_pill": "near_person",
    "set_aside": "desk",
    "put_back": "storage",
    "throw_away": "trash",
    "take": "hand",
    "wipe": "hand",
}
HOLD_KINDS = frozenset(END_PLACE)
TOUCH_KINDS = frozenset({"eat", "type", "open", "close"})
ACTIVITY = {
    "enter": "entering",
    "leave": "leaving",
    "sit_down": "sitting down",
    "stand_up": "standing up",
    "place": "placing",
    "fetch_from_storage": "fetching",
    "take": "taking",
    "pour": "pouring",
    "eat": "eating",
    "drink": "drinking",
    "use": "using",
    "take_pill": "taking a pill",
    "wipe": "wiping",
    "type": "typing",
    "open": "opening",
    "close": "closing",
    "set_aside": "setting aside",
    "put_back": "putting back",
    "throw_away": "throwing away",
}
# A person does not reach for an object while the robot's moving gripper is at it: they
# wait while the gripper is this close to it (m) and has moved in the last GRIPPER_STILL_S
# seconds (a gripper left still after its task, holding nothing, is not in the way).
GRIPPER_NEAR = 0.15
GRIPPER_STILL_S = 1.5
GRIPPER_MOVE = 0.005  # m per tick: less is standing still
# Nor do they reach across the moving hand: a reach waits while the arm it would put out
# (shoulder, elbow, hand) passes this close to the hand's column, from the TCP up to
# HAND_HEIGHT above it (the FR3's hand and wrist stand on its fingertips).
HAND_HEIGHT = 0.15
# Seconds of the actions the person adds when reacting to the robot (jittered ±15 %).
REACTION_SECONDS = {"fetch_from_storage": 5.0, "put_back": 5.0, "open": 2.5}

Emit = Callable[[str, str, tuple[str, ...], dict], None]


@dataclass
class _Activity:
    step: Step
    start_tick: int
    end_tick: int
    reaction: str | None


class Person:
    """A seeded behaviour model playing one DayPlan in a World."""

    def __init__(self, plan: DayPlan, world: World, log: list[ActionRecord], emit: Emit) -> None:
        self.plan = plan
        self.world = world
        self.log = log
        self._emit = emit
        self.queue: deque[tuple[PlannedStep, str | None]] = deque((s, None) for s in plan.steps)
        self.current: _Activity | None = None
        self.waiting: tuple[float, str, tuple[str, ...]] | None = None
        self.rng = random.Random(f"{plan.seed}:reactions")
        self.left = False
        self._gripper = world.gripper  # where the gripper was when it last moved
        self._gripper_moved = -GRIPPER_STILL_S  # and when (s)

    @property
    def done(self) -> bool:
        """True once the plan is played out (the person has left)."""
        return self.current is None and not self.queue and self.waiting is None

    def update(self) -> None:
        """Advance to the world's current tick: finish the activity due, begin the next."""
        tick = self.world.tick
        if math.dist(self.world.gripper, self._gripper) > GRIPPER_MOVE:
            self._gripper, self._gripper_moved = self.world.gripper, self.world.time
        if self.current is not None and tick >= self.current.end_tick:
            self._finish(self.current)
            self.current = None
        guard = 0
        while self.current is None and self.queue and guard < 64:
            guard += 1
            planned, reaction = self.queue[0]
            verdict = self._consider(planned.step)
            if verdict is None:
                self._end_wait()
                self.queue.popleft()
                self._begin(planned, reaction)
            elif verdict[0] == "skip":
                self._end_wait()
                self.queue.popleft()
                self._record_instant("skip", planned.step, verdict[1])
            elif verdict[0] == "wait":
                if self.waiting is None:
                    self.waiting = (self.world.time, verdict[1], planned.step.objects)
                    self.world.person.activity = "waiting"
                return
            else:  # "first": do the reaction steps, then reconsider this one
                self._end_wait()
                for extra in reversed(verdict[2]):
                    self.queue.appendleft((extra, verdict[1]))

    # -- deciding ---------------------------------------------------------------------

    def _needed_later(self, name: str) -> bool:
        return any(name in s.step.objects for s, _ in self.queue) or (
            self.current is not None and name in self.current.step.objects
        )

    def _reaction(self, kind: str, obj: str, step_id: str) -> PlannedStep:
        seconds = REACTION_SECONDS[kind] * self.rng.uniform(0.85, 1.15)
        step = Step(
            id=f"{step_id}__{kind}_{obj}",
            do=kind,
            phase=self.queue[0][0].step.phase,
            duration=seconds,
            jitter=0.0,
            object=obj,
        )
        return PlannedStep(step, max(1, round(seconds * self.world.tick_hz)))

    def _consider(self, step: Step) -> tuple | None:
        """None to go ahead, or ('skip', why), ('wait', why), ('first', why, [steps])."""
        w = self.world
        # Undo deliveries nobody asked for before anything else.
        # (Once the person puts it back, moved_by is 'person' and this no longer fires.)
        for name, rec in w.objects.items():
            if rec.place in ON_DESK and rec.moved_by == "robot" and not self._needed_later(name):
                return (
                    "first",
                    f"the robot brought the {name}, which is not needed: putting it back",
                    [self._reaction("put_back", name, step.id)],
                )
        obj = step.object
        if obj is None:
            return None
        place = w.place_of(obj)
        kind = step.do
        if place == "gripper":
            return ("wait", f"the robot is holding the {obj}")
        if place != "hand" and self._gripper_at(obj):
            return ("wait", f"the robot's gripper is at the {obj}")
        if self._across_the_hand(step):
            return ("wait", "the robot's moving hand is in the way of the reach")
        if kind == "fetch_from_storage":
            if place == "storage":
                return None
            return (
                "skip",
                f"the {obj} is already {'in hand' if place == 'hand' else 'on the desk'}"
                if place in ("hand", *ON_DESK)
                else f"the {obj} is gone ({place})",
            )
        if kind == "put_back":
            if place == "storage":
                return ("skip", f"the {obj} is already in storage")
            if place in ("trash", "gone"):
                return ("skip", f"the {obj} is gone ({place})")
            return None
        if kind == "throw_away":
            if place in ("trash", "gone", "storage"):
                return (
                    "skip",
                    f"the {obj} is already {'in the trash' if place == 'trash' else place}",
                )
            return None
        if kind in ("place", "set_aside") and place in ("storage", "trash", "gone"):
            return ("skip", f"the {obj} is no longer on the desk ({place})")
        if kind == "open" and w.objects[obj].state == "open":
            return ("skip", f"the {obj} is already open")
        if kind == "close" and w.objects[obj].state == "closed":
            return ("skip", f"the {obj} is already closed")
        needs = [n for n in (obj, step.target) if n]
        for name in needs:
            where = w.place_of(name)
            if where == "gripper":
                return ("wait", f"the robot is holding the {name}")
            if name != obj and where != "hand" and self._gripper_at(name):
                return ("wait", f"the robot's gripper is at the {name}")
            if where == "storage":
                return (
                    "first",
                    f"the {name} was taken away but is still needed: fetching it back",
                    [self._reaction("fetch_from_storage", name, step.id)],
                )
            if where in ("trash", "gone"):
                return ("skip", f"cannot {kind}: the {name} is gone ({where})")
        if kind == "type" and w.objects[obj].state == "closed":
            return (
                "first",
                f"the {obj} is closed: opening it first",
                [self._reaction("open", obj, step.id)],
            )
        return None

    def _gripper_at(self, name: str) -> bool:
        """The robot's gripper is moving at ``name`` (reaching for it, or just let go)."""
        w = self.world
        moving = w.time - self._gripper_moved <= GRIPPER_STILL_S
        return moving and math.dist(w.gripper, w.position(name)) < GRIPPER_NEAR

    def _across_the_hand(self, step: Step) -> bool:
        """The reach ``step`` begins with would put the person's right arm within
        :data:`GRIPPER_NEAR` of the robot's moving hand (the hand's column: the TCP and up to
        :data:`HAND_HEIGHT` above it)."""
        w = self.world
        reach = self._reach(step)
        if reach is None or w.time - self._gripper_moved > GRIPPER_STILL_S:
            return False
        posture = w.person.posture
        hand = w.layout.hand_point(posture, "", reach)
        pose = w.layout.person(posture, "", hand)
        if not pose.visible:
            return False
        shoulder = pose.shoulders[1]
        bend = elbow(shoulder, hand)
        x, y, z = w.gripper
        column = [(x, y, z + HAND_HEIGHT * k / 4) for k in range(5)]
        return any(
            _to_segment(p, a, b) < GRIPPER_NEAR
            for p in column
            for a, b in ((shoulder, bend), (bend, hand))
        )

    # -- acting -----------------------------------------------------------------------

    def _begin(self, planned: PlannedStep, reaction: str | None) -> None:
        w, p, step = self.world, self.world.person, planned.step
        kind = step.do
        self.current = _Activity(step, w.tick, w.tick + planned.ticks, reaction)
        p.activity = step.activity or ACTIVITY.get(kind, "idle")
        if kind == "enter":
            p.posture = "standing"
            for name in step.carrying or tuple(w.arrives_with):
                w.move(name, "hand", "person")
            self._emit("enter", "person", (), {"carrying": tuple(p.holding)})
        elif kind == "leave" and p.posture == "seated":
            p.posture = "standing"
        if kind == "leave":
            self._emit("leave", "person", (), {})
        if kind in HOLD_KINDS and step.object:
            w.move(step.object, "hand", "person")
        if kind in TOUCH_KINDS and step.object:
            p.touching.add(step.object)
        if kind == "pour" and step.target:
            p.touching.add(step.target)
        p.reach = self._reach(step)
        if kind in ("pour", "eat", "drink", "use", "wipe", "type"):
            self._emit(f"{kind}_start", "person", step.objects, {})

    def _finish(self, act: _Activity) -> None:
        w, p, step = self.world, self.world.person, act.step
        kind = step.do
        if kind == "sit_down":
            p.posture = "seated"
        elif kind == "stand_up":
            p.posture = "standing"
        elif kind == "leave":
            for name in list(p.holding):
                w.move(name, "gone", "person")
            p.posture = "absent"
            self.left = True
        if kind == "open" and step.object:
            w.objects[step.object].state = "open"
        if kind == "close" and step.object:
            w.objects[step.object].state = "closed"
        for name, value in step.sets:
            w.objects[name].state = value
        if kind in HOLD_KINDS and step.object and w.place_of(step.object) == "hand":
            w.move(step.object, step.ends_in or END_PLACE[kind], "person")
        elif step.ends_in and step.object:
            w.move(step.object, step.ends_in, "person")
        p.touching.clear()
        p.reach = None
        p.activity = "absent" if p.posture == "absent" else "idle"
        sets = dict(step.sets)
        if kind in ("open", "close") and step.object:
            sets[step.object] = w.objects[step.object].state
        self.log.append(
            ActionRecord(
                act.start_tick / w.tick_hz,
                w.time,
                "person",
                kind,
                step.objects,
                step=step.id,
                phase=step.phase,
                reaction=act.reaction,
                sets=sets,
            )
        )
        if kind in ("pour", "eat", "drink", "use", "wipe", "type"):
            self._emit(f"{kind}_end", "person", step.objects, {})
        elif kind not in ("enter", "leave", "idle"):
            self._emit(kind, "person", step.objects, {})

    def _record_instant(self, kind: str, step: Step, reason: str) -> None:
        t = self.world.time
        self.log.append(
            ActionRecord(
                t, t, "person", kind, step.objects, step=step.id, phase=step.phase, reaction=reason
            )
        )

    def _end_wait(self) -> None:
        if self.waiting is None:
            return
        since, reason, objects = self.waiting
        self.waiting = None
        step = self.queue[0][0].step
        self.log.append(
            ActionRecord(
                since,
                self.world.time,
                "person",
                "wait",
                objects,
                step=step.id,
                phase=step.phase,
                reaction=reason,
            )
        )
        self.world.person.activity = "idle"

    def _reach(self, step: Step) -> Vec3 | None:
        """Where the right hand goes during a step (None: at rest)."""
        w = self.world
        lay = w.layout
        kind, obj = step.do, step.object
        if obj is None:
            return None
        if kind in ("fetch_from_storage", "put_back"):
            x, y, z = lay.resting(obj, "storage")
            return (x - 0.05, y, z + 0.05)
        if kind == "throw_away":
            return (TRASH_CENTRE[0] + 0.05, TRASH_CENTRE[1], TRASH_RIM + 0.12)
        if kind == "pour" and step.target:
            x, y, z = lay.resting(step.target, w.place_of(step.target))
            return (x + 0.04, y, z + 0.14)
        if kind == "eat":
            x, y, z = lay.resting(obj, w.place_of(obj))
            return (x + 0.03, y + 0.03, z + 0.06)
        if kind in ("drink", "wipe", "take_pill"):
            return (0.06, 0.66, 1.08 if w.person.posture == "seated" else 1.5)
        if kind in ("place", "set_aside"):
            x, y, z = lay.resting(obj, step.ends_in or END_PLACE[kind])
            return (x, y, z + 0.04)
        return None


def _to_segment(p: Vec3, a: Vec3, b: Vec3) -> float:
    """Distance (m) from point ``p`` to the segment ``a``-``b``."""
    ab = [bb - aa for aa, bb in zip(a, b, strict=True)]
    ap = [pp - aa for aa, pp in zip(a, p, strict=True)]
    n = sum(c * c for c in ab)
    t = 0.0 if n == 0 else max(0.0, min(1.0, sum(u * v for u, v in zip(ab, ap, strict=True)) / n))
    return math.dist(p, [aa + t * c for aa, c in zip(a, ab, strict=True)])
