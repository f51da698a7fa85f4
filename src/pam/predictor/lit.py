"""The LIT baseline (paper section 4.1, [4]): a task graph over detected objects and progress.

``LitPredictor`` has no memory of this user. Its task graph is built from the catalogue and
the objects the tracker reports in ``window.state`` (a perceived ``SceneState``): a node
per detected object that some catalogue task moves, with that object's tasks (bring: "next
to the person"; put away: "in the designated storage area"; discard: "in the trash can").
Each tick it moves every node through generic stages, from the object's reported place,
state and contact (held or touched by the person):

    storage -> brought_out -> in_use -> released -> idle
                    (carried: held for transport, e.g. fetching or putting back)
    robot: in the gripper;  away: in the trash or out of the scene

A hold that begins where the object was not in reach (storage, or out of the scene: it is
being fetched or carried in) is transport; one that begins on the desk is use. Once used
and let go on the desk the object is ``released``, and ``idle`` after a stall time without
being touched again; bringing an object in and setting it down is not use. A reported
place must hold for ``LitConfig.settle_s`` before the graph believes it (longer,
``jump_settle_s``, for a move between resting places that nothing carried), so a tracker's
momentary glitch does not move a node.

Prediction from progress, conservative as the paper's LIT (which rarely fires):

- the put-away (or discard) task of an ``idle`` object. The stall time is short (20 s)
  when the evidence of completion is strong: the object was pushed away from the person
  (place ``desk``) or its reported state reads as spent (``SPENT_STATES``); otherwise
  (left next to the person) it is long (45 s), as the person may still need it. With
  several idle objects, the most recently released.
- a bring task only on graph evidence that the object is still needed: the robot took it
  to storage while it was ``released`` but not yet ``idle`` (a premature put-away). A
  person's own fetch is never anticipated: nothing generic says what this person wants
  next.

Nothing here reads the routine file, labels or memory; the safety filter still applies.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass, replace

from pam.memory.action import normalize_object
from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.perception import ON_DESK, Observation, SceneState
from pam.predictor.prediction import Prediction

STAGES: tuple[str, ...] = (
    "storage",
    "brought_out",
    "carried",
    "in_use",
    "released",
    "idle",
    "robot",
    "away",
)
# Object states that say the person is finished with it.
SPENT_STATES = frozenset({"empty", "used", "finished", "dirty", "spent"})
# Where a hold that starts is a transport (fetching, carrying in), not a use.
_OUT_OF_REACH = frozenset({"storage", "gone", "trash", ""})
_BRING, _STORE, _DISCARD = (
    "next to the person",
    "in the designated storage area",
    "in the trash can",
)


@dataclass(frozen=True)
class LitConfig:
    """Stall times of the progress tracker, in seconds."""

    # Released and untouched this long after use, with strong evidence of completion
    # (pushed away from the person, or a spent state): the person is done with it.
    stall_s: float = 20.0
    # The same, left next to the person with no such evidence: they may still need it.
    stall_near_s: float = 45.0
    # A reported place must hold this long before the graph believes it (tracker glitches).
    settle_s: float = 1.0
    # Objects do not jump between resting places: a move nothing carried (desk straight to
    # storage) is a detector's mistake unless it holds this long.
    jump_settle_s: float = 5.0

    def __post_init__(self) -> None:
        if not 0 < self.stall_s <= self.stall_near_s:
            raise ValueError(
                f"need 0 < stall_s <= stall_near_s, got {self.stall_s}, {self.stall_near_s}"
            )
        if not 0 <= self.settle_s < self.stall_s:
            raise ValueError(f"need 0 <= settle_s < stall_s, got {self.settle_s}")


@dataclass
class ObjectProgress:
    """One node of the task graph: a detected object and where it is in its progress."""

    name: str  # the object's name in the scene state, e.g. "paper_cup"
    stage: str  # one of STAGES
    since: float  # when the object entered ``stage`` (for idle: when it was released)
    used: bool = False  # the person used it today
    place: str = ""
    state: str = ""
    taken_early: bool = False  # the robot picked it while it was released, not yet idle
    premature_store: bool = False  # ... and put it in storage: evidence it is still needed
    hold_from: str = ""  # where it was when the current hold began
    seen: tuple[str, bool] = ("", False)  # the (place, held) the graph believes
    pending: tuple[str, bool, float] | None = None  # a new report, and since when

    @property
    def spent(self) -> bool:
        return self.state.strip().lower() in SPENT_STATES


class LitPredictor:
    """A ``TaskPredictor`` that tracks object progress through a task graph; no memory.

    ``progress`` maps each tracked object (by normalised name: "paper cup" for the
    tracker's "paper_cup") to its ``ObjectProgress``;
    ``fired`` counts the ticks that proposed a task.
    """

    def __init__(self, catalog: TaskCatalog, config: LitConfig | None = None) -> None:
        self.catalog = catalog
        self.config = config or LitConfig()
        self._lock = threading.Lock()
        # Every name an object goes by -> {location: task index}: the graph's task edges.
        self._tasks: dict[str, dict[str, int]] = {}
        for i, task in enumerate(catalog):
            for name in (task.object, *task.aliases):
                self._tasks.setdefault(normalize_object(name), {})[task.location] = i
        self._progress: dict[str, ObjectProgress] = {}
        self.ticks = 0
        self.fired = 0

    @property
    def progress(self) -> Mapping[str, ObjectProgress]:
        """The task graph's nodes now (copies: later ticks do not change them)."""
        with self._lock:
            return {k: replace(n) for k, n in self._progress.items()}

    def set_memory(self, memory: Memory | None) -> None:
        """Ignored: the LIT baseline has no memory of the user."""

    def reset(self) -> None:
        """Forget the day's graph (a new day starts with every object unseen)."""
        with self._lock:
            self._progress.clear()

    def predict(self, window: Observation) -> Prediction:
        """Update the graph from ``window.state`` and propose the task its progress makes due."""
        with self._lock:
            self.ticks += 1
            if not window.state:
                return Prediction.no_act(reasoning="no scene state: LIT tracks detected objects")
            try:
                self._update(window.t, window.state)
                out = self._decide(window.t)
            except Exception as exc:  # a malformed state must not stop the tick loop
                return Prediction.no_act(f"internal: {type(exc).__name__}: {exc}")
            if not out.is_no_act:
                self.fired += 1
            return out

    # --- internals ---------------------------------------------------------------------

    def tasks_of(self, name: str) -> dict[str, int]:
        """The catalogue tasks that move the object ``name``, by destination."""
        return self._tasks.get(normalize_object(name), {})

    def _update(self, t: float, state: SceneState) -> None:
        holding = {normalize_object(h) for h in state.holding}
        for obj in state.objects:
            name = obj.name
            if not self.tasks_of(name):
                continue  # no task moves it: not part of the graph
            key = normalize_object(name)
            held = obj.touched or key in holding or obj.place == "hand"
            node = self._progress.get(key)
            if node is None:
                node = ObjectProgress(name=name, stage="", since=t, seen=(obj.place, held))
                self._progress[key] = node
            report = (obj.place, held)
            if report != node.seen:
                if node.pending is None or node.pending[:2] != report:
                    node.pending = (*report, t)
                carried = {node.seen[0], obj.place} & {"hand", "gripper"}
                jump = node.seen[0] != obj.place and not carried
                need = self.config.jump_settle_s if jump else self.config.settle_s
                if t - node.pending[2] + 1e-9 < need:
                    continue  # not believed yet
                if held and not node.seen[1]:
                    node.hold_from = node.seen[0]
                node.seen, node.pending = report, None
            else:
                node.pending = None
            place, held = node.seen
            node.place, node.state = place, obj.state
            stage = self._stage(node, place, held, t)
            if stage != node.stage:
                if stage == "robot":
                    # Whether the robot took it before the person was done with it.
                    node.taken_early = node.stage == "released"
                elif stage == "storage" and node.stage == "robot":
                    node.premature_store = node.taken_early
                elif stage != "storage":
                    node.premature_store = False
                if not (node.stage == "released" and stage == "idle"):
                    node.since = t  # idle keeps the release time
                node.stage = stage

    def _stage(self, node: ObjectProgress, place: str, held: bool, t: float) -> str:
        if place == "gripper":
            return "robot"
        if place in ("trash", "gone"):
            return "away"
        if place == "storage":
            return "storage"
        if held:
            if node.hold_from in _OUT_OF_REACH:
                return "carried"
            node.used = True
            return "in_use"
        if place in ON_DESK:
            if not node.used:
                return "brought_out"
            released = node.since if node.stage in ("released", "idle") else t
            return "idle" if t - released >= self._stall(node) else "released"
        return node.stage or "brought_out"

    def _stall(self, node: ObjectProgress) -> float:
        strong = node.place == "desk" or node.spent
        return self.config.stall_s if strong else self.config.stall_near_s

    def _decide(self, t: float) -> Prediction:
        idle = [n for n in self._progress.values() if n.stage == "idle"]
        observation = "; ".join(
            f"{n.name}: {n.stage.replace('_', ' ')}" for n in self._progress.values()
        )
        for node in sorted(idle, key=lambda n: -n.since):
            tasks = self.tasks_of(node.name)
            order = (_DISCARD, _STORE) if node.spent else (_STORE, _DISCARD)
            index = next((tasks[loc] for loc in order if loc in tasks), None)
            if index is not None:
                why = f"{node.name} released after use and idle {t - node.since:.0f} s"
                return Prediction(
                    observation=observation,
                    reasoning=f"LIT progress: {why}; next: {self.catalog[index].id}",
                    task_index=index,
                )
        for node in self._progress.values():
            index = self.tasks_of(node.name).get(_BRING)
            if node.premature_store and node.stage == "storage" and index is not None:
                return Prediction(
                    observation=observation,
                    reasoning=f"LIT progress: {node.name} was stored before the person was done",
                    task_index=index,
                )
        return Prediction.no_act(observation=observation, reasoning="no task is due by progress")


__all__ = [
    "SPENT_STATES",
    "STAGES",
    "LitConfig",
    "LitPredictor",
    "ObjectProgress",
]
