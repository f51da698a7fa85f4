"""A recorded (or simulated) day replayed tick by tick, as System 2 would have seen it.

For each frame ``i`` (t = i / fps) a ``Tick`` holds the predictor's ``Window`` (the frames
t, t-2, ..., t-8 of the 1 fps stream when the day is rendered; the scene events of the
same nine seconds; a caption of what the person is visibly doing, which a VLM reads off
every frame but an event stream reports only when it starts; the scene state), the
``SceneFacts`` the safety rules need, and the frame's true label.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from pam.memory.catalog import NO_ACT
from pam.predictor.embedded import WINDOW_S
from pam.predictor.prediction import WINDOW_SIZE, WINDOW_STRIDE_S, SceneEvent, Window
from pam.predictor.safety import SceneFacts
from pam.sim.dataset import Day

_QUIET = {"idle", "absent", ""}


@dataclass(frozen=True)
class Tick:
    index: int
    t: float
    window: Window
    facts: SceneFacts
    truth: int  # catalogue index or NO_ACT


def ongoing_caption(state: Mapping[str, Any]) -> str | None:
    """What the person is visibly doing right now, e.g. 'Person is eating, holding the bowl'."""
    person = state.get("person") or {}
    posture, activity = person.get("posture", "absent"), person.get("activity", "idle")
    if posture == "absent":
        return None
    held = [h.replace("_", " ") for h in person.get("holding", [])]
    text = f"Person is {activity}" if activity not in _QUIET else f"Person is {posture} at the desk"
    if held:
        text += ", holding the " + " and the ".join(held)
    return text


def facts_of(state: Mapping[str, Any] | None) -> SceneFacts:
    if not state:
        return SceneFacts()
    held = {o["name"] for o in state.get("objects", []) if o.get("touched_by_person")}
    held |= set((state.get("person") or {}).get("holding", []))
    places = {o["name"]: o["place"] for o in state.get("objects", [])}
    return SceneFacts(held=frozenset(held), places=places)


class DayReplay:
    """Iterate the ticks of a day. ``frames=True`` reads the JPEG window (rendered days only)."""

    def __init__(self, day: Day, *, frames: bool = False, window_s: float = WINDOW_S) -> None:
        if frames and not day.rendered:
            raise ValueError(f"{day.path}: the day has no frames (generated with --no-render)")
        self.day = day
        self.frames = frames
        self.window_s = window_s
        self.events = [
            SceneEvent(
                t=e.time, caption=e.caption, kind=e.kind, actor=e.actor, objects=tuple(e.objects)
            )
            for e in sorted(day.events, key=lambda e: e.time)
        ]
        self._event_t = [e.t for e in self.events]
        states = list(day.states())
        self._states = states
        self._state_t = [float(s["time"]["t_s"]) for s in states]
        index = {t.id: i for i, t in enumerate(day.catalog)}
        self.truth = [NO_ACT if lab.label == "NO_ACT" else index[lab.label] for lab in day.labels]

    def __len__(self) -> int:
        return self.day.n_frames

    def state_at(self, t: float) -> Mapping[str, Any] | None:
        i = bisect.bisect_right(self._state_t, t + 1e-6) - 1
        return self._states[i] if i >= 0 else None

    def _frames_at(self, i: int) -> tuple[bytes, ...]:
        step = int(round(WINDOW_STRIDE_S * self.day.fps))
        idx = [i - step * k for k in range(WINDOW_SIZE - 1, -1, -1) if i - step * k >= 0]
        return tuple(self.day.frame_path(j).read_bytes() for j in idx)

    def tick(self, i: int) -> Tick:
        t = i / self.day.fps
        lo = bisect.bisect_right(self._event_t, t - self.window_s)
        hi = bisect.bisect_right(self._event_t, t + 1e-6)
        events = list(self.events[lo:hi])
        state = self.state_at(t)
        now = ongoing_caption(state) if state else None
        if now:
            events.append(SceneEvent(t=t, caption=now, kind="ongoing", actor="person"))
        window = Window(
            t=t,
            frames=self._frames_at(i) if self.frames else (),
            events=tuple(events),
            state=state,
        )
        return Tick(index=i, t=t, window=window, facts=facts_of(state), truth=self.truth[i])

    def __iter__(self) -> Iterator[Tick]:
        for i in range(len(self)):
            yield self.tick(i)
