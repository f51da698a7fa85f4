"""Routine files: a person's desk routine as data (``pam.routine/v1``, docs/routines.md).

``load_routine`` reads a YAML file (or a shipped routine by name), checks it against
``routine.schema.json`` and then against itself (objects, steps, tasks and variants that
refer to each other), and raises ``RoutineError`` naming the file, the field path and what
was expected. ``Routine.plan`` applies one day variant and draws the seeded durations,
giving the ``DayPlan`` the person plays.
"""

from __future__ import annotations

import difflib
import json
import random
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import Any

from pam import datafile
from pam.datafile import DataFileError
from pam.memory.action import normalize_object
from pam.memory.catalog import Task, TaskCatalog
from pam.schema import SchemaIssue, SchemaValidator

ROUTINES_DIR = Path(__file__).resolve().parent.parent / "data" / "routines"
SCHEMA_PATH = ROUTINES_DIR / "routine.schema.json"

# Action kinds that need an ``object``; ``pour`` also needs a ``target``.
OBJECT_KINDS = frozenset(
    {
        "place",
        "fetch_from_storage",
        "take",
        "pour",
        "eat",
        "drink",
        "use",
        "take_pill",
        "wipe",
        "type",
        "open",
        "close",
        "set_aside",
        "put_back",
        "throw_away",
    }
)
ACTION_KINDS = OBJECT_KINDS | {"enter", "leave", "sit_down", "stand_up", "idle"}
ROBOT_KINDS = frozenset({"pick_place"})

# Where a catalogue task's location sends an object, and which person action does it.
LOCATION_PLACE = {
    "next to the person": "near_person",
    "in the designated storage area": "storage",
    "in the trash can": "trash",
}
PERSON_KIND_FOR_PLACE = {
    "near_person": "fetch_from_storage",
    "storage": "put_back",
    "trash": "throw_away",
}


class RoutineError(DataFileError):
    """A routine file that cannot be used; ``issues`` holds every problem found."""

    def __init__(self, source: str, issues: list[SchemaIssue]) -> None:
        self.source = source
        self.issues = issues
        lines = "\n".join(f"  {i}" for i in issues)
        super().__init__(source, f"invalid routine ({len(issues)} problem(s)):\n{lines}")


@dataclass(frozen=True)
class ObjectSpec:
    """An object of the routine: where it starts and how it looks (MuJoCo primitive sizes)."""

    name: str
    start: str
    shape: str
    size: tuple[float, ...]
    color: tuple[float, float, float]
    state: str = ""
    at: tuple[float, float] | None = None
    aliases: tuple[str, ...] = ()

    @property
    def half_height(self) -> float:
        """Half the object's height in metres, so it rests on a surface."""
        if self.shape == "box":
            return self.size[2] if len(self.size) > 2 else self.size[0]
        if self.shape == "cylinder":
            return self.size[1] if len(self.size) > 1 else self.size[0]
        if self.shape == "laptop":
            return 0.01
        return self.size[0]


@dataclass(frozen=True)
class Step:
    """One step of the routine as written: an action kind, its objects and its timing."""

    id: str
    do: str
    phase: str
    duration: float
    jitter: float
    object: str | None = None
    target: str | None = None
    carrying: tuple[str, ...] = ()
    sets: tuple[tuple[str, str], ...] = ()
    ends_in: str | None = None
    activity: str | None = None

    @property
    def objects(self) -> tuple[str, ...]:
        """Every object the step touches, main object first."""
        names = [n for n in (self.object, self.target) if n] + list(self.carrying)
        return tuple(dict.fromkeys(names))


@dataclass(frozen=True)
class EventMatch:
    """Matches an action of the log: its kind, object, actor, start/end and resulting state."""

    kind: str
    object: str | None = None
    actor: str = "person"
    at: str = "end"
    state: str | None = None


@dataclass(frozen=True)
class AnnotationRule:
    """When a task is the natural intervention: from an event until the person does it.

    ``until`` None means the default: the person's own action that does the task (fetching
    the object for '-> person' tasks, putting it back for storage, throwing it away for
    trash). A window also closes when the robot completes the task or the person leaves.
    """

    task_id: str
    object: str
    destination: str
    start: EventMatch
    until: EventMatch | None = None
    once: bool = False  # only the first 'from' event of the day opens a window
    occurrence: int | None = None  # only the Nth 'from' event of the day (1-based) opens one


@dataclass(frozen=True)
class Variant:
    """One day variant: timing, desk state and structural changes (see docs/routines.md)."""

    name: str
    description: str = ""
    routine_change: bool = False
    timing_scale: float = 1.0
    durations: Mapping[str, float] = field(default_factory=dict)
    desk: Mapping[str, str] = field(default_factory=dict)
    remove: tuple[str, ...] = ()
    insert: tuple[tuple[str | None, str | None, Step], ...] = ()
    move: tuple[tuple[str, str | None, str | None], ...] = ()
    swap: Mapping[str, str] = field(default_factory=dict)
    annotations: Mapping[str, AnnotationRule] = field(default_factory=dict)


@dataclass(frozen=True)
class PlannedStep:
    """A step of one day with its drawn duration in ticks."""

    step: Step
    ticks: int

    @property
    def id(self) -> str:
        return self.step.id


@dataclass(frozen=True)
class DayPlan:
    """What the person intends to do on one day (before any robot intervenes)."""

    routine: str
    variant: str
    seed: str
    tick_hz: float
    steps: tuple[PlannedStep, ...]
    start_places: Mapping[str, str]
    rules: tuple[AnnotationRule, ...]


@dataclass(frozen=True)
class Routine:
    """A validated routine file."""

    name: str
    description: str
    source: str
    catalog: TaskCatalog
    tick_hz: float
    robot_reach_s: float
    robot_carry_s: float
    objects: tuple[ObjectSpec, ...]
    steps: tuple[Step, ...]
    rules: Mapping[str, AnnotationRule]
    variants: Mapping[str, Variant]
    days: tuple[str, ...]
    raw: Mapping[str, Any] = field(repr=False, compare=False, default_factory=dict)

    def object(self, name: str) -> ObjectSpec:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(f"routine {self.name!r} has no object {name!r}")

    def task_object(self, task: Task) -> str:
        """The routine object a catalogue task moves (matched by name and aliases)."""
        found = match_task_object(task, self.objects)
        if found is None:
            raise KeyError(f"no object of routine {self.name!r} matches task {task.id}")
        return found

    def day_variant(self, day: int) -> str:
        """The variant of 1-based ``day``: the ``days`` list, repeated when there are more days."""
        return self.days[(day - 1) % len(self.days)]

    def plan(self, variant: str, seed: str | int) -> DayPlan:
        """Apply a variant and draw the day's durations; same seed, same plan."""
        if variant not in self.variants:
            raise KeyError(f"no variant {variant!r}{did_you_mean(variant, self.variants)}")
        v = self.variants[variant]
        steps = apply_variant(self.steps, v)
        rng = random.Random(f"{seed}:durations")
        planned = []
        for s in steps:
            base = v.durations.get(s.id)
            seconds = base if base is not None else s.duration * v.timing_scale
            seconds *= 1.0 + s.jitter * rng.uniform(-1.0, 1.0)
            planned.append(PlannedStep(s, max(1, round(seconds * self.tick_hz))))
        places = {o.name: o.start for o in self.objects}
        places.update(v.desk)
        for old, new in v.swap.items():
            places[new], places[old] = places[old], "gone"
        rules = dict(self.rules)
        rules.update(v.annotations)
        order = [t.id for t in self.catalog]
        return DayPlan(
            routine=self.name,
            variant=variant,
            seed=str(seed),
            tick_hz=self.tick_hz,
            steps=tuple(planned),
            start_places=places,
            rules=tuple(rules[i] for i in order if i in rules),
        )


def did_you_mean(name: str, options: Any) -> str:
    """A '; did you mean X?' suffix for error messages (or the known names)."""
    close = difflib.get_close_matches(name, list(options), n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; known: {sorted(options)}"


def match_task_object(task: Task, objects: tuple[ObjectSpec, ...]) -> str | None:
    """The object a catalogue task moves, matched by object name and aliases (None if none)."""
    wanted = {normalize_object(task.parsed.object), *(normalize_object(a) for a in task.aliases)}
    for obj in objects:
        names = {
            normalize_object(obj.name.replace("_", " ")),
            *(normalize_object(a) for a in obj.aliases),
        }
        if wanted & names:
            return obj.name
    return None


def apply_variant(steps: tuple[Step, ...], v: Variant) -> list[Step]:
    """The steps of a day: remove, insert, move, then swap. KeyError names a missing step."""
    out = [s for s in steps if s.id not in v.remove]

    def index(step_id: str) -> int:
        for i, s in enumerate(out):
            if s.id == step_id:
                return i
        raise KeyError(step_id)

    for after, before, step in v.insert:
        anchor = index(after) + 1 if after else index(before)  # type: ignore[arg-type]
        # The inserted step joins the phase of the step it follows (or precedes).
        neighbour = out[anchor - 1] if after else out[anchor]
        out.insert(anchor, replace(step, phase=neighbour.phase))
    for step_id, after, before in v.move:
        moved = out.pop(index(step_id))
        anchor = index(after) + 1 if after else index(before)  # type: ignore[arg-type]
        out.insert(anchor, moved)
    if v.swap:
        out = [
            replace(
                s,
                object=v.swap.get(s.object, s.object) if s.object else None,
                target=v.swap.get(s.target, s.target) if s.target else None,
                carrying=tuple(v.swap.get(c, c) for c in s.carrying),
                sets=tuple((v.swap.get(k, k), val) for k, val in s.sets),
            )
            for s in out
        ]
    return out


@cache
def _validator() -> SchemaValidator:
    return SchemaValidator(json.loads(SCHEMA_PATH.read_text()))


def shipped_routines() -> list[str]:
    """Names of the routines shipped in pam/data/routines."""
    return sorted(p.stem for p in ROUTINES_DIR.glob("*.yaml"))


def resolve_routine_path(name_or_path: str | Path) -> Path:
    """A path as given, or the shipped routine of that name ('scenario_a')."""
    path = Path(name_or_path)
    if path.exists():
        return path
    shipped = ROUTINES_DIR / f"{name_or_path}.yaml"
    if shipped.exists():
        return shipped
    raise FileNotFoundError(
        f"no routine file {str(name_or_path)!r}{did_you_mean(str(name_or_path), shipped_routines())}"
    )


def load_routine(name_or_path: str | Path) -> Routine:
    """Load and validate a routine file (or a shipped routine by name).

    Raises RoutineError (file, field path, expectation) for an invalid file, and
    FileNotFoundError when there is no such file.
    """
    path = resolve_routine_path(name_or_path)
    source = str(path)
    try:
        data = datafile.parse_yaml(datafile.read_text(path), source)
    except DataFileError as exc:
        raise RoutineError(source, [exc.as_issue()]) from None
    return parse_routine(data, source=source)


def parse_routine(data: Any, *, source: str = "<routine>") -> Routine:
    """Validate an already parsed routine document; see load_routine."""
    issues = _validator().issues(data)
    if issues:
        raise RoutineError(source, issues)
    from pam.sim.routine_validator import RoutineValidator  # it imports this module's types

    return RoutineValidator(data, source).build()
