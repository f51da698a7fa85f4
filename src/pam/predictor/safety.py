"""Hard safety rules applied to every backend's prediction before anything is dispatched.

Whatever the model says, a task is not dispatched when:
1. the person is holding or touching the task's object (the robot must wait until it is
   set down, appendix E's rule made binding);
2. the object is already where the task would put it (e.g. it is already next to the person);
3. the same task is still running on the executor;
and, as a matter of fact rather than policy, when the object is not in the scene.

The facts come from perception (``SceneFacts.of`` the tracker's latest ``SceneState``),
never from the simulator's truth: a hold the tracker has not seen yet blocks nothing here,
and System 1 (the executor and the arm's own checks) still refuses what it finds held.
The filter never changes what the model predicted: the decision keeps its task index
for the log and the metrics, and ``dispatch`` says whether it may go to System 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from pam.memory.action import normalize_object
from pam.memory.catalog import TaskCatalog
from pam.perception import PLACES, SceneState
from pam.predictor.prediction import Prediction

# Where each catalogue location leaves the object.
_DESTINATION: dict[str, str] = {
    "next to the person": "near_person",
    "in the designated storage area": "storage",
    "in the trash can": "trash",
}


def destination(location: str) -> str | None:
    """The place (one of ``PLACES``) a catalogue location leaves an object in, or None."""
    return _DESTINATION.get(location)


@dataclass(frozen=True)
class SceneFacts:
    """What the scene says right now, keyed by catalogue object names (``Task.object``).

    ``held`` are objects the person holds or touches; ``places`` maps an object to one of
    ``PLACES`` (an object absent from it is unknown and blocks nothing); ``running_task``
    is the catalogue index of the task the executor is carrying out, or None.
    """

    held: frozenset[str] = frozenset()
    places: Mapping[str, str] = field(default_factory=dict)
    running_task: int | None = None

    @classmethod
    def of(cls, state: SceneState | None, running_task: int | None = None) -> SceneFacts:
        """The facts in a tracker report (no report: nothing is known, nothing is blocked)."""
        if state is None:
            return cls(running_task=running_task)
        return cls(held=state.held, places=state.places, running_task=running_task)

    def __post_init__(self) -> None:
        bad = {k: v for k, v in self.places.items() if v not in PLACES}
        if bad:
            raise ValueError(f"unknown places {bad}; expected one of {PLACES}")
        object.__setattr__(self, "held", frozenset(normalize_object(h) for h in self.held))
        places = {normalize_object(k): v for k, v in self.places.items()}
        object.__setattr__(self, "places", MappingProxyType(places))


@dataclass(frozen=True)
class SafetyDecision:
    """A prediction after the safety rules: ``dispatch`` is False for NO_ACT or a veto."""

    prediction: Prediction
    dispatch: bool
    veto: str | None = None  # why a rule blocked the task; None when none did


class SafetyFilter:
    """The hard rules for one catalogue; stateless, so one instance serves every tick."""

    def __init__(self, catalog: TaskCatalog) -> None:
        self._catalog = catalog
        # Every name an object goes by, so facts keyed by an alias still match.
        self._names = [
            frozenset({t.object, *(normalize_object(a) for a in t.aliases)}) for t in catalog
        ]

    def check(self, prediction: Prediction, facts: SceneFacts) -> SafetyDecision:
        """Whether ``prediction`` may be dispatched given ``facts``, and if not, why."""
        index = prediction.task_index
        if prediction.is_no_act or not 0 <= index < len(self._catalog):
            return SafetyDecision(prediction, dispatch=False)
        veto = self.veto(index, facts)
        return SafetyDecision(prediction, dispatch=veto is None, veto=veto)

    def veto(self, index: int, facts: SceneFacts) -> str | None:
        """The reason task ``index`` must not be dispatched now, or None."""
        task = self._catalog[index]
        names = self._names[index]
        obj = task.object
        if facts.running_task == index:
            return f"{task.id} is already running"
        place = next((facts.places[n] for n in names if n in facts.places), None)
        if names & facts.held or place == "hand":
            return f"the person is holding or touching the {obj}"
        if place == _DESTINATION.get(task.location):
            return f"the {obj} is already {task.location}"
        if place == "gone":
            return f"the {obj} is not in the scene"
        return None
