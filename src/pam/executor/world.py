"""What the executor needs to know about the world, and how catalogue names map onto it.

:class:`World` is deliberately small so that both the standalone tabletop
(:mod:`pam.executor.tabletop`, physics in-process) and the simulated desk (``pam.sim``)
can implement it. Places are those of ``pam.perception.PLACES``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np

from pam.memory.action import normalize_object
from pam.memory.catalog import Task
from pam.robot.skill import PlaceRegion

# A catalogue location -> the place an object is in once the task is done.
DESTINATION_PLACE = {
    "next to the person": "near_person",
    "in the designated storage area": "storage",
    "in the trash can": "trash",
}


class World(Protocol):
    """The executor's view of the scene. Poses are world frame, SI units.

    The executor calls these from one thread at a time: at dispatch, to decide whether to
    refuse, and at each control tick of a running task, to judge success.
    """

    def object_names(self) -> Sequence[str]:
        """The objects the robot may be asked to move, e.g. ('cereal', 'milk', 'wet_wipe')."""
        ...

    def place_of(self, name: str) -> str:
        """Where ``name`` is now: one of :data:`PLACES` ('hand' is the person's hand)."""
        ...

    def pose_of(self, name: str) -> np.ndarray:
        """The object's pose as a 7-vector (x, y, z, qw, qx, qy, qz)."""
        ...

    def half_extents(self, name: str) -> tuple[float, float, float]:
        """Half sizes (m) of the object's bounding box in its own frame, for the grasp."""
        ...

    def person_contacts(self) -> frozenset[str]:
        """The objects the person holds or touches now (from contacts in simulation)."""
        ...

    def destination(self, location: str, name: str) -> PlaceRegion | None:
        """Where to put ``name`` for a catalogue ``location`` ('next to the person', 'in the
        designated storage area', 'in the trash can'): a free spot in that area, or
        ``None`` when the world has no such area."""
        ...


def _words(text: str) -> tuple[str, ...]:
    return tuple(normalize_object(re.sub(r"[_\-]+", " ", text)).split())


def resolve_object(task: Task, names: Iterable[str]) -> str | None:
    """The world object a catalogue task names, or ``None``.

    Matches the task's object and aliases against the world's names, with underscores as
    spaces: an exact match first, else the longest world name whose words all occur in
    the task's object ('used wet wipe' -> 'wet_wipe', 'medicine bottle' -> 'medicine').
    """
    candidates = [_words(n) for n in (task.parsed.object, *task.aliases)]
    by_words = {_words(n): n for n in names}
    for cand in candidates:
        if cand in by_words:
            return by_words[cand]
    best: tuple[int, str] | None = None
    for words, name in by_words.items():
        matches = words and any(set(words) <= set(cand) for cand in candidates)
        if matches and (best is None or len(words) > best[0]):
            best = (len(words), name)
    return None if best is None else best[1]
