"""System 2 at run time: the 1 Hz loop that turns what arrived on the bus into decisions.

``TickInputs`` buffers what the services publish (scene events, the 1 fps feed, the scene
state) in simulated time; ``PredictorLoop.tick(t)`` builds the window of the tick, asks the
predictor, applies the hard safety rules and, when they allow it, dispatches the task to
System 1. The service (``pam serve predictor``) feeds it from Zenoh; tests feed it by hand.

An executor that is down makes dispatch fail visibly (the decision says so) and the loop
backs off instead of piling tasks up; a task is never dispatched again while it runs.
"""

from __future__ import annotations

import bisect
import threading
import uuid
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from pam.memory.catalog import NO_ACT, TaskCatalog
from pam.predictor.prediction import WINDOW_SIZE, WINDOW_STRIDE_S, SceneEvent, TaskPredictor, Window
from pam.predictor.safety import SafetyFilter
from pam.v1 import perception_pb2

_PLACE_NAMES = {
    v: k.removeprefix("OBJECT_PLACE_").lower() for k, v in perception_pb2.ObjectPlace.items()
}


def state_from_pb(msg: perception_pb2.SceneState) -> dict[str, Any]:
    """A SceneState message as the state.jsonl record the predictors read."""
    return {
        "time": {"day": msg.time.day, "t_s": msg.time.t_s},
        "person": {
            "posture": msg.person.posture,
            "activity": msg.person.activity,
            "holding": list(msg.person.holding),
        },
        "objects": [
            {
                "name": o.name,
                "place": _PLACE_NAMES.get(o.place, "desk"),
                "pose": {"position": [o.pose.position.x, o.pose.position.y, o.pose.position.z]},
                "touched_by_person": o.touched_by_person,
                "state": o.state,
            }
            for o in msg.objects
        ],
    }


class Dispatcher(Protocol):
    """The part of System 1 the loop needs (``pam.executor`` Executor or RemoteExecutor)."""

    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ): ...


@dataclass(frozen=True)
class DecisionRecord:
    """What one tick decided (the fields of pam.v1.Decision)."""

    t: float
    task_index: int
    action: str
    observation: str
    reasoning: str
    error: str | None
    fsm_state: str | None
    dispatched: bool
    veto: str | None


class TickInputs:
    """Thread-safe buffers of the bus inputs, keyed by simulated time."""

    def __init__(self, keep_s: float = 60.0) -> None:
        self._lock = threading.Lock()
        self._events: deque[SceneEvent] = deque()
        self._frames: list[tuple[float, bytes]] = []
        self._state: Mapping[str, Any] | None = None
        self.keep_s = keep_s

    def add_event(self, event: SceneEvent) -> None:
        with self._lock:
            self._events.append(event)

    def add_frame(self, t: float, jpeg: bytes) -> None:
        with self._lock:
            self._frames.append((t, jpeg))
            self._frames = self._frames[-(WINDOW_SIZE * WINDOW_STRIDE_S + 4) :]

    def set_state(self, state: Mapping[str, Any]) -> None:
        with self._lock:
            self._state = state

    def clear(self) -> None:
        with self._lock:
            self._events.clear()
            self._frames.clear()
            self._state = None

    @property
    def state(self) -> Mapping[str, Any] | None:
        with self._lock:
            return self._state

    def window(self, t: float, window_s: float = 9.0) -> Window:
        with self._lock:
            while self._events and self._events[0].t < t - self.keep_s:
                self._events.popleft()
            events = [e for e in self._events if t - window_s < e.t <= t]
            frames = self._frames_at(t)
            state = self._state
        if state is not None:
            from pam.eval.replay import ongoing_caption

            now = ongoing_caption(state)
            if now:
                events.append(SceneEvent(t=t, caption=now, kind="ongoing", actor="person"))
        return Window(t=t, frames=frames, events=tuple(events), state=state)

    def _frames_at(self, t: float) -> tuple[bytes, ...]:
        if not self._frames:
            return ()
        times = [ft for ft, _ in self._frames]
        out = []
        for k in range(WINDOW_SIZE - 1, -1, -1):
            i = bisect.bisect_right(times, t - WINDOW_STRIDE_S * k + 0.5) - 1
            if i >= 0 and (not out or out[-1] is not self._frames[i][1]):
                out.append(self._frames[i][1])
        return tuple(out)


class PredictorLoop:
    """One decision per tick; dispatches through ``executor`` when the safety rules allow."""

    def __init__(
        self,
        catalog: TaskCatalog,
        predictor: TaskPredictor,
        inputs: TickInputs,
        *,
        executor: Dispatcher | None = None,
        on_decision: Callable[[DecisionRecord], None] | None = None,
        backoff_ticks: int = 5,
    ) -> None:
        self.catalog = catalog
        self.predictor = predictor
        self.inputs = inputs
        self.safety = SafetyFilter(catalog)
        self.executor = executor
        self.on_decision = on_decision
        self.backoff_ticks = backoff_ticks
        self._running: int | None = None
        self._running_id: str | None = None
        self._backoff = 0
        self.dispatch_failures = 0
        self.consecutive_errors = 0

    def task_finished(self, task_id: str) -> None:
        """Call when the executor reports a terminal status (from its watch stream)."""
        if task_id == self._running_id:
            self._running = self._running_id = None

    def tick(self, t: float) -> DecisionRecord:
        from pam.eval.replay import facts_of

        window = self.inputs.window(t)
        p = self.predictor.predict(window)
        facts = facts_of(window.state)
        facts = type(facts)(held=facts.held, places=facts.places, running_task=self._running)
        decision = self.safety.check(p, facts)
        self.consecutive_errors = self.consecutive_errors + 1 if p.error else 0
        ok = 0 <= p.task_index < len(self.catalog)
        action = self.catalog[p.task_index].action if ok else ""
        dispatched, veto, error = False, decision.veto, p.error
        if decision.dispatch and self.executor is not None:
            if self._backoff > 0:
                self._backoff -= 1
                veto = "the executor was unreachable; backing off"
            else:
                dispatched, error = self._dispatch(p.task_index, action, p.reasoning, error)
        record = DecisionRecord(
            t=t,
            task_index=p.task_index if ok else NO_ACT,
            action=action,
            observation=p.observation,
            reasoning=p.reasoning,
            error=error,
            fsm_state=getattr(self.predictor, "state", None),
            dispatched=dispatched,
            veto=veto,
        )
        if self.on_decision:
            self.on_decision(record)
        return record

    def _dispatch(
        self, index: int, action: str, reason: str, error: str | None
    ) -> tuple[bool, str | None]:
        request_id = uuid.uuid4().hex[:12]
        try:
            status = self.executor.dispatch(action, index, request_id, reason)
        except Exception as exc:  # any transport failure: visible, and no pile-up
            self.dispatch_failures += 1
            self._backoff = self.backoff_ticks
            return False, f"dispatch_failed: {exc}"
        phase = str(getattr(status, "phase", ""))
        if phase in ("accepted", "running"):
            self._running, self._running_id = index, status.task_id
            return True, error
        return False, f"refused: {getattr(status, 'reason', phase)}" if error is None else error
