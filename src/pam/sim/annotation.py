"""Per-frame labels from the action log, as a human annotator would assign them.

For each catalogue task the routine gives a rule: the event *from* which the task is the
natural intervention. The window stays open until the first of:

* the person starts doing it themselves (the rule's ``until`` event, by default the
  person's own action that does the task: fetching the object for '-> person' tasks,
  putting it back for storage, throwing it away for trash) -> ``person_done`` is the end
  of that action;
* the object reaches the task's destination some other way (the robot did it);
* the person starts to leave, or the day ends (nobody did it; ``person_done`` is None).

A window opens only when the task is not already satisfied (the object is not already at
its destination). A task may occur several times a day; while one occurrence is open, new
``from`` events of the same task are ignored.

Overlaps: when several windows are open at a frame, the one opened most recently wins (it
is the freshest need); opened at the same instant, the task listed first in the catalogue
wins. Frames with no open window are NO_ACT. Frame ``i`` is the scene at ``t = i / fps``.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from pam.day.truth import ActionRecord, TaskOccurrence
from pam.memory.catalog import NO_ACT_LABEL as NO_ACT  # the label (a string)
from pam.memory.catalog import TaskCatalog
from pam.sim.routine import PERSON_KIND_FOR_PLACE, AnnotationRule, EventMatch


class PlaceTimeline:
    """Where each object was over the day, from (time, object, place) changes."""

    def __init__(self, changes: Iterable[tuple[float, str, str]]) -> None:
        self._times: dict[str, list[float]] = {}
        self._places: dict[str, list[str]] = {}
        for t, name, place in changes:
            places = self._places.setdefault(name, [])
            if places and places[-1] == place:
                continue
            self._times.setdefault(name, []).append(t)
            places.append(place)

    @classmethod
    def from_states(cls, states: Iterable[Mapping[str, Any]]) -> PlaceTimeline:
        """Build from state.jsonl records."""
        return cls(
            (float(s["time"]["t_s"]), o["name"], o["place"]) for s in states for o in s["objects"]
        )

    def at(self, name: str, t: float) -> str | None:
        """The object's place at time ``t`` (after any change at exactly ``t``)."""
        times = self._times.get(name)
        if not times:
            return None
        i = bisect.bisect_right(times, t + 1e-9) - 1
        return self._places[name][max(i, 0)]

    def first_arrival(self, name: str, place: str, after: float) -> float | None:
        """The first time after ``after`` the object arrives at ``place``."""
        for t, p in zip(self._times.get(name, ()), self._places.get(name, ()), strict=True):
            if t > after + 1e-9 and p == place:
                return t
        return None


def _matches(m: EventMatch, a: ActionRecord) -> bool:
    if a.kind != m.kind or a.actor != m.actor:
        return False
    if a.kind == "pick_place" and a.result != "done":
        return False
    if m.object is not None and m.object not in a.objects:
        return False
    return m.state is None or (m.object is not None and a.sets.get(m.object) == m.state)


def _time(m: EventMatch, a: ActionRecord) -> float:
    return a.t_start if m.at == "start" else a.t_end


def occurrences(
    actions: Sequence[ActionRecord],
    rules: Sequence[AnnotationRule],
    catalog: TaskCatalog,
    places: PlaceTimeline,
    day_end: float,
) -> list[TaskOccurrence]:
    """Every task occurrence of a day, sorted by the time it became appropriate."""
    leave_times = [a.t_start for a in actions if a.actor == "person" and a.kind == "leave"]
    out: list[TaskOccurrence] = []
    for rule in rules:
        index = catalog.by_id(rule.task_id)
        own_kind = PERSON_KIND_FOR_PLACE[rule.destination]
        opens = sorted(_time(rule.start, a) for a in actions if _matches(rule.start, a))
        busy_until = -1.0
        if rule.once:
            opens = opens[:1]
        elif rule.occurrence is not None:
            opens = opens[rule.occurrence - 1 : rule.occurrence]
        for t_open in opens:
            if t_open < busy_until:
                continue
            if places.at(rule.object, t_open) == rule.destination:
                continue  # already satisfied
            close, done_by, person_done = day_end, None, None
            for a in actions:
                if a.actor != "person" or a.kind in ("skip", "wait"):
                    continue
                if rule.until is not None:
                    hit = _matches(rule.until, a) and _time(rule.until, a) >= t_open
                    t_hit = _time(rule.until, a) if hit else None
                else:
                    hit = a.kind == own_kind and rule.object in a.objects and a.t_start >= t_open
                    t_hit = a.t_start if hit else None
                if t_hit is not None and t_hit < close:
                    close, done_by, person_done = t_hit, "person", a.t_end
                    break
            arrival = places.first_arrival(rule.object, rule.destination, t_open)
            if arrival is not None and arrival < close:
                by_robot = any(
                    a.actor == "robot"
                    and a.result == "done"
                    and rule.object in a.objects
                    and a.destination == rule.destination
                    and abs(a.t_end - arrival) < 1e-6
                    for a in actions
                )
                close = arrival
                done_by, person_done = ("robot", None) if by_robot else ("person", arrival)
            for t_leave in leave_times:
                if t_open <= t_leave < close:
                    close, done_by, person_done = t_leave, None, None
            if close > t_open:
                out.append(
                    TaskOccurrence(
                        rule.task_id, index, rule.object, t_open, close, person_done, done_by
                    )
                )
            busy_until = close
    out.sort(key=lambda o: (o.appropriate_from, o.task_index))
    return out


def frame_labels(occs: Sequence[TaskOccurrence], n_frames: int, fps: float) -> list[str]:
    """The label of each frame (see the module docstring for how overlaps resolve)."""
    labels = []
    for i in range(n_frames):
        t = i / fps
        open_now = [o for o in occs if o.appropriate_from <= t + 1e-9 < o.appropriate_until]
        if not open_now:
            labels.append(NO_ACT)
            continue
        best = max(open_now, key=lambda o: (o.appropriate_from, -o.task_index))
        labels.append(best.task_id)
    return labels


def label_counts(labels: Iterable[str], catalog: TaskCatalog) -> dict[str, int]:
    """Counts per class in Table-2 order: NO_ACT, then the tasks."""
    counts = {NO_ACT: 0, **{t.id: 0 for t in catalog}}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    return counts
