"""A scenario's task catalogue: the atomic tasks System 1 can carry out (T1..Tn).

The predictor answers with a task index (-1 for NO_ACT); memories and VLMs write action
strings. ``TaskCatalog.index_of`` maps between the two, tolerant of case, articles,
trailing punctuation and the object aliases the catalogue lists ('the cereal bag' is the
cereal).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pam import datafile
from pam.memory.action import Action, ActionFormatError, normalize_object, parse_action

NO_ACT = -1  # the task index meaning "no task is appropriate now" (predictions, labels)
# The same class where labels are task ids (frame labels, tables): one name for both.
NO_ACT_LABEL = "NO_ACT"


@dataclass(frozen=True)
class Task:
    """One catalogue task. ``id`` is the paper's label (T1..), ``action`` the canonical string."""

    id: str
    action: str
    aliases: tuple[str, ...] = ()  # other names of the object, e.g. ("cereal bag", "cereal box")

    @property
    def parsed(self) -> Action:
        return parse_action(self.action)

    @property
    def object(self) -> str:
        return self.parsed.object_key

    @property
    def location(self) -> str:
        return self.parsed.location


@dataclass(frozen=True)
class TaskCatalog:
    """An ordered list of tasks; the position of a task is its index."""

    name: str
    tasks: tuple[Task, ...]
    _lookup: dict[tuple[str, str], int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lookup: dict[tuple[str, str], int] = {}
        seen_ids: set[str] = set()
        for i, task in enumerate(self.tasks):
            if task.id in seen_ids:
                raise ValueError(f"catalogue {self.name!r}: duplicate task id {task.id!r}")
            seen_ids.add(task.id)
            try:
                parsed = task.parsed
            except ActionFormatError as exc:
                raise ValueError(f"catalogue {self.name!r}: task {task.id}: {exc}") from None
            for name in (parsed.object, *task.aliases):
                key = (normalize_object(name), parsed.location)
                if key in lookup and lookup[key] != i:
                    other = self.tasks[lookup[key]].id
                    raise ValueError(
                        f"catalogue {self.name!r}: {task.id} and {other} both match {key[0]!r} "
                        f"-> {key[1]!r}"
                    )
                lookup[key] = i
        object.__setattr__(self, "_lookup", lookup)

    def __len__(self) -> int:
        return len(self.tasks)

    def __iter__(self):
        return iter(self.tasks)

    def __getitem__(self, index: int) -> Task:
        if not 0 <= index < len(self.tasks):
            raise IndexError(f"task index {index} out of range 0..{len(self.tasks) - 1}")
        return self.tasks[index]

    @property
    def actions(self) -> list[str]:
        return [t.action for t in self.tasks]

    @property
    def labels(self) -> list[str]:
        """Class names for metrics: the task ids, then NO_ACT."""
        return [t.id for t in self.tasks] + ["NO_ACT"]

    def index_of(self, action: str) -> int | None:
        """The index of the task an action string names, or None if none matches."""
        try:
            parsed = parse_action(action)
        except ActionFormatError:
            return None
        return self._lookup.get((parsed.object_key, parsed.location))

    def by_id(self, task_id: str) -> int:
        for i, t in enumerate(self.tasks):
            if t.id == task_id:
                return i
        raise KeyError(
            f"no task {task_id!r} in catalogue {self.name!r}; ids: {[t.id for t in self]}"
        )

    def label_of(self, index: int) -> str:
        return "NO_ACT" if index == NO_ACT else self[index].id

    def render(self) -> str:
        """The Available Tasks block of a prompt: one '<index>: <action>' line per task."""
        return "\n".join(f"{i}: {t.action}" for i, t in enumerate(self.tasks))

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "tasks": [
                {
                    "id": t.id,
                    "action": t.action,
                    **({"aliases": list(t.aliases)} if t.aliases else {}),
                }
                for t in self.tasks
            ],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "catalogue") -> TaskCatalog:
        if not isinstance(data, Mapping):
            raise ValueError(
                f"{source}: expected a mapping with 'tasks', got {type(data).__name__}"
            )
        raw = data.get("tasks")
        if not isinstance(raw, Sequence) or isinstance(raw, str) or not raw:
            raise ValueError(f"{source}: tasks: expected a non-empty list of tasks")
        tasks = []
        for i, item in enumerate(raw):
            if not isinstance(item, Mapping) or "action" not in item:
                raise ValueError(f"{source}: tasks[{i}]: expected a mapping with 'id' and 'action'")
            aliases = item.get("aliases") or ()
            if isinstance(aliases, str) or not isinstance(aliases, Iterable):
                raise ValueError(f"{source}: tasks[{i}].aliases: expected a list of strings")
            tasks.append(
                Task(
                    id=str(item.get("id", f"T{i + 1}")),
                    action=str(item["action"]),
                    aliases=tuple(str(a) for a in aliases),
                )
            )
        return cls(name=str(data.get("name", source)), tasks=tuple(tasks))

    @classmethod
    def load(cls, path: str | Path) -> TaskCatalog:
        """A catalogue YAML file; ValueError (``pam.datafile.DataFileError`` for a file that
        cannot be read or parsed) naming the file and the field."""
        return cls.from_dict(datafile.load(path, "yaml"), source=str(path))


_DATA = Path(__file__).resolve().parent.parent / "data" / "catalogs"


def builtin_catalog(name: str) -> TaskCatalog:
    """A shipped catalogue: 'scenario_a' (the paper's cereal routine) or 'scenario_b' (medication)."""
    path = _DATA / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in _DATA.glob("*.yaml"))
        raise KeyError(f"no built-in catalogue {name!r}; known: {known}")
    return TaskCatalog.load(path)
