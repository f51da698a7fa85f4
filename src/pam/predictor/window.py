"""The one window builder: what perception reported, buffered, cut into a tick's Observation.

``TickInputs`` holds what arrived (scene events, the 1 fps feed, the tracker's scene state,
the robot's own dispatches) keyed by simulated time. The predictor service feeds it from
Zenoh; ``pam.predictor.replay`` feeds it from a recorded day; both then ask
``window(t)`` for the tick's ``Observation``, so a replayed day and a live day give a
predictor the same input.
"""

from __future__ import annotations

import bisect
import threading
from collections import deque

from pam.perception import (
    WINDOW_SIZE,
    WINDOW_STRIDE_S,
    Observation,
    RobotOutcome,
    SceneEvent,
    SceneState,
)
from pam.perception.timeline import SETTLE_S, SIGNATURE_BEFORE_S

# Frames t-8 .. t cover nine seconds of the 1 fps stream: the events of the same span.
WINDOW_S = WINDOW_STRIDE_S * (WINDOW_SIZE - 1) + 1.0
# Tracker reports reach back this much before the window, to see what changed at its start.
STATES_BEFORE_S = SIGNATURE_BEFORE_S + 2 * SETTLE_S


class TickInputs:
    """Thread-safe buffers of the perceived inputs, keyed by simulated time."""

    def __init__(self, keep_s: float = 60.0, window_s: float = WINDOW_S) -> None:
        if window_s <= 0 or keep_s < window_s:
            raise ValueError(f"need 0 < window_s <= keep_s, got {window_s}, {keep_s}")
        self._lock = threading.Lock()
        self._events: deque[SceneEvent] = deque()
        self._frames: list[tuple[float, bytes]] = []
        self._states: deque[SceneState] = deque()
        self._robot: deque[RobotOutcome] = deque()
        self.keep_s = keep_s
        self.window_s = window_s

    def add_event(self, event: SceneEvent) -> None:
        with self._lock:
            self._events.append(event)

    def add_frame(self, t: float, jpeg: bytes) -> None:
        with self._lock:
            self._frames.append((t, jpeg))
            self._frames = self._frames[-(WINDOW_SIZE * WINDOW_STRIDE_S + 4) :]

    def set_state(self, state: SceneState) -> None:
        """A new tracker report (the latest one is the window's ``state``)."""
        with self._lock:
            self._states.append(state)

    def add_outcome(self, outcome: RobotOutcome) -> None:
        with self._lock:
            self._robot.append(outcome)

    def clear(self) -> None:
        with self._lock:
            self._events.clear()
            self._frames.clear()
            self._states.clear()
            self._robot.clear()

    @property
    def state(self) -> SceneState | None:
        with self._lock:
            return self._states[-1] if self._states else None

    def window(self, t: float) -> Observation:
        """The Observation of the tick whose last frame is at ``t``."""
        with self._lock:
            for buf in (self._events, self._robot):
                while buf and buf[0].t < t - self.keep_s:
                    buf.popleft()
            since = t - self.window_s - STATES_BEFORE_S
            while self._states and self._states[0].t < since:
                self._states.popleft()
            events = sorted(
                (e for e in self._events if t - self.window_s < e.t <= t), key=lambda e: e.t
            )
            robot = tuple(r for r in self._robot if t - self.window_s < r.t <= t)
            frames = self._frames_at(t)
            states = tuple(s for s in self._states if s.t <= t + 1e-6)
        return Observation(
            t=t,
            frames=frames,
            events=tuple(events),
            state=states[-1] if states else None,
            robot=robot,
            states=states,
        )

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
