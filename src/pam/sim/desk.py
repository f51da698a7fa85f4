"""``DeskSim``: one simulated day at the desk, stepped tick by tick.

It owns the world model, the person, the robot (a ``RobotHand`` for a real arm model and a
``ScriptedArm`` for scripted pick-and-place), the ground-truth action log, the true and the
perceived event streams and the place timeline. No rendering: thousands of ticks per
second. A closed-loop caller steps it and acts through ``pick_place`` / ``perform``::

    sim = DeskSim(load_routine("scenario_a"), variant="day1", seed=7)
    while not sim.done:
        for event in sim.step():      # perceived events of this tick
            ...
        if wants_cereal:
            sim.perform("T1")         # or sim.pick_place("cereal", "near_person")
    result = sim.result()             # labels, occurrences, logs

An arm model (the FR3 in MuJoCo) drives ``sim.hand`` instead of the scripted arm: it sets
``sim.world.gripper`` (the gripper point, world frame) each tick, calls
``sim.hand.grasp(name)`` when its fingers close (refused with a reason when the person
holds or touches the object) and ``sim.hand.release(place)`` when they open.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pam.day.truth import ActionRecord
from pam.memory.catalog import Task
from pam.perception import SceneEvent, SceneState
from pam.sim.annotation import PlaceTimeline, TaskOccurrence, frame_labels, occurrences
from pam.sim.captions import AT_START, Captioner, load_caption_bank
from pam.sim.perception import EventPerceiver, Perception, StateTracker
from pam.sim.person import Person
from pam.sim.robot import RobotHand, RobotReply, ScriptedArm
from pam.sim.routine import LOCATION_PLACE, DayPlan, Routine
from pam.sim.world import World

# A day that has not ended after this long is a routine bug (a person waiting forever).
MAX_DAY_S = 4 * 3600.0


@dataclass(frozen=True)
class DayResult:
    """Everything a finished day produced, ready to be written as a day folder."""

    plan: DayPlan
    day: int
    fps: float
    n_frames: int
    end_time: float
    actions: list[ActionRecord]
    events: list[SceneEvent]
    true_events: list[SceneEvent]
    occurrences: list[TaskOccurrence]
    labels: list[str]


class DeskSim:
    """A day of a routine, closed loop. Same routine, variant, seed and robot calls: same day."""

    def __init__(
        self,
        routine: Routine,
        variant: str | None = None,
        seed: int | str = 0,
        *,
        day: int = 1,
        perception: Perception | None = None,
        fps: float = 1.0,
        record_states: bool = True,
    ) -> None:
        self.routine = routine
        self.day = day
        self.fps = fps
        variant = variant or routine.day_variant(day)
        self.plan = routine.plan(variant, f"{seed}/{day}")
        self.world = World(routine.objects, dict(self.plan.start_places), routine.tick_hz)
        self.actions: list[ActionRecord] = []
        self.true_events: list[SceneEvent] = []
        self.events: list[SceneEvent] = []
        self.states: list[dict[str, Any]] = []  # the true state of every tick
        self.perceived_states: list[SceneState] = []  # what the tracker reported
        self.last_seen: SceneState | None = None  # the tracker's latest report
        self.record_states = record_states
        self._changes: list[tuple[float, str, str]] = [
            (0.0, name, rec.place) for name, rec in self.world.objects.items()
        ]
        self._last_places = {name: rec.place for name, rec in self.world.objects.items()}
        self.perception = perception or Perception()
        self.captioner = Captioner(
            self.plan.seed,
            load_caption_bank(self.perception.captions),
            {o.name: o.aliases for o in routine.objects},
        )
        self.perceiver = EventPerceiver(
            self.perception, self.plan.seed, tuple(o.name for o in routine.objects), self.captioner
        )
        self.tracker = StateTracker(self.perception.noise, self.plan.seed)
        self.person = Person(self.plan, self.world, self.actions, self._person_event)
        self.hand = RobotHand(self.world, self._robot_event)
        self.arm = ScriptedArm(
            self.hand, routine.robot_reach_s, routine.robot_carry_s, self.actions, self._robot_event
        )
        self._ticks_per_frame = max(1, round(routine.tick_hz / fps))
        self._end_tick: int | None = None
        self.on_frame: Callable[[DeskSim], None] | None = None

    # -- stepping ---------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Seconds since the day started (of the tick the next ``step`` simulates)."""
        return self.world.time

    @property
    def done(self) -> bool:
        """True when the day is over (the person left and the last frame was taken)."""
        return self._end_tick is not None and self.world.tick > self._end_tick

    def step(self) -> list[SceneEvent]:
        """Simulate one tick (1 / tick_hz s); returns the events perceived in it."""
        if self.done:
            return []
        w = self.world
        self.person.update()
        self.arm.update()
        self._track_places()
        truth = w.snapshot(self.day)
        seen = self.tracker.observe(truth, 1.0 / w.tick_hz)
        if self.record_states:
            self.states.append(truth)
            self.perceived_states.append(seen)
        self.last_seen = seen
        released = self.perceiver.release(w.time, 1.0 / w.tick_hz)
        self.events.extend(released)
        if w.tick % self._ticks_per_frame == 0 and self.on_frame is not None:
            self.on_frame(self)
        if self._end_tick is None and self.person.done and not self.arm.busy:
            # End at the next frame boundary so the last frame shows the empty desk.
            per = self._ticks_per_frame
            self._end_tick = ((w.tick + per - 1) // per) * per
        if w.time > MAX_DAY_S:
            raise RuntimeError(
                f"day {self.day} of {self.routine.name!r} did not end within {MAX_DAY_S} s"
            )
        w.tick += 1
        return released

    def run(self) -> DayResult:
        """Step until the day is over and return the result."""
        while not self.done:
            self.step()
        return self.result()

    def state(self) -> dict[str, Any]:
        """The true scene state now (a truth/state.jsonl record), for the simulator's own use."""
        return self.world.snapshot(self.day)

    @property
    def frame_count(self) -> int:
        """Frames taken so far (one each 1 / fps s, the first at t = 0)."""
        return (self.world.tick + self._ticks_per_frame - 1) // self._ticks_per_frame

    # -- the robot --------------------------------------------------------------------

    def pick_place(self, name: str, destination: str) -> RobotReply:
        """Scripted pick-and-place of an object to 'near_person', 'storage', 'trash' or 'desk'."""
        return self.arm.pick_place(name, destination)

    def perform(self, task: Task | str | int) -> RobotReply:
        """Carry out a catalogue task (a Task, its id 'T1' or its index) with the scripted arm."""
        cat = self.routine.catalog
        if isinstance(task, str):
            task = cat[cat.by_id(task)]
        elif isinstance(task, int):
            task = cat[task]
        return self.pick_place(self.routine.task_object(task), LOCATION_PLACE[task.location])

    # -- results ----------------------------------------------------------------------

    def place_timeline(self) -> PlaceTimeline:
        """Where each object was over the day so far."""
        return PlaceTimeline(self._changes)

    def result(self) -> DayResult:
        """Labels and occurrences from the logs so far (call when ``done``)."""
        self.events.extend(self.perceiver.flush())
        n = self.frame_count
        end = (n - 1) / self.fps if n else 0.0
        occs = occurrences(
            self.actions,
            self.plan.rules,
            self.routine.catalog,
            self.place_timeline(),
            day_end=end + 1.0 / self.fps,
        )
        labels = frame_labels(occs, n, self.fps)
        return DayResult(
            self.plan,
            self.day,
            self.fps,
            n,
            end,
            sorted(self.actions, key=_action_key),
            list(self.events),
            list(self.true_events),
            occs,
            labels,
        )

    # -- internals --------------------------------------------------------------------

    def _track_places(self) -> None:
        t = self.world.time
        for name, rec in self.world.objects.items():
            if self._last_places[name] != rec.place:
                self._last_places[name] = rec.place
                self._changes.append((t, name, rec.place))

    def _event(self, kind: str, actor: str, objects: tuple[str, ...], caption: str) -> None:
        event = SceneEvent(self.world.time, caption, kind, actor, objects)
        self.true_events.append(event)
        self.perceiver.observe(event)

    def _person_event(self, kind: str, actor: str, objects: tuple[str, ...], extra: dict) -> None:
        caption = self.captioner.caption(kind, objects, carrying=tuple(extra.get("carrying", ())))
        self._event(
            kind,
            actor,
            objects if kind not in AT_START else tuple(extra.get("carrying", ())),
            caption,
        )

    def _robot_event(self, kind: str, objects: tuple[str, ...], dest: str) -> None:
        self._event(kind, "robot", objects, self.captioner.caption(kind, objects, dest=dest))


def _action_key(a: ActionRecord) -> tuple[float, float, str]:
    return (a.t_start, a.t_end, a.actor)
