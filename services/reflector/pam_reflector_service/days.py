"""``DayJoin``: the two end-of-day messages of one day, joined by day number.

robot_sim announces the end of a day (``day/end``: the day number, the person's feedback,
its own folder, which has no frames); the camera then announces the folder it recorded
(``camera/day_recorded``: frames, perceived events and scene states, with the DayEnd's
time and feedback copied). The reflector needs the camera's folder (the VLM backend
reflects on frames) and whatever day/end said. The two may arrive in either order, and
either may never come (the camera down, a reflector started after day/end): a day is
handed out once both arrived, or ``wait_s`` after the first of them, saying which is
missing. Zenoh callbacks call ``end`` and ``recorded``; the service's loop polls ``ready``.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from pam.v1 import decision_pb2


@dataclass(frozen=True)
class FinishedDay:
    """One day to reflect on: what each message said ("" where it did not come)."""

    day: int
    recording_dir: str  # the camera's folder, "" when no camera recording came
    sim_dir: str  # day/end's folder (robot_sim's: no frames), "" when none was named
    feedback: str  # day/end's feedback, then the camera's copy when it says more
    missing: str | None  # "day/end", "camera recording", or None when both came

    def as_day_end(self, folder: str) -> decision_pb2.DayEnd:
        """The DayEnd the reflection step takes, on ``folder``."""
        end = decision_pb2.DayEnd(recording_dir=folder, feedback=self.feedback)
        end.time.day = self.day
        return end


class DayJoin:
    """Pairs day/end and camera/day_recorded per day; thread-safe."""

    def __init__(self, wait_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        if wait_s < 0:
            raise ValueError(f"wait_s must be >= 0, got {wait_s}")
        self.wait_s = wait_s
        self._clock = clock
        self._lock = threading.Lock()
        # day -> [day/end or None, recorded or None, when the first came]
        self._pending: dict[int, list] = {}
        self._done: set[int] = set()
        self._late: list[tuple[int, str]] = []  # (day, which) that came after the day went out

    def end(self, msg: decision_pb2.DayEnd) -> None:
        self._add(msg, 0, "day/end")

    def recorded(self, msg: decision_pb2.DayEnd) -> None:
        self._add(msg, 1, "camera recording")

    def _add(self, msg: decision_pb2.DayEnd, slot: int, which: str) -> None:
        day = msg.time.day
        with self._lock:
            if day in self._done:
                self._late.append((day, which))
                return
            entry = self._pending.setdefault(day, [None, None, self._clock()])
            entry[slot] = msg

    def take_late(self) -> list[tuple[int, str]]:
        """(day, which message) that came after their day was handed out, since the last call."""
        with self._lock:
            late, self._late = self._late, []
        return late

    def ready(self) -> list[FinishedDay]:
        """The days complete, or waited for long enough, oldest first (each once)."""
        now = self._clock()
        out = []
        with self._lock:
            for day in sorted(self._pending):
                end, rec, first = self._pending[day]
                if (end is None or rec is None) and now - first < self.wait_s:
                    continue
                del self._pending[day]
                self._done.add(day)
                out.append(_joined(day, end, rec))
        return out


def _joined(
    day: int, end: decision_pb2.DayEnd | None, rec: decision_pb2.DayEnd | None
) -> FinishedDay:
    texts = [m.feedback.strip() for m in (end, rec) if m is not None and m.feedback.strip()]
    feedback = "\n".join(dict.fromkeys(texts))  # the camera copies day/end's: once
    missing = "day/end" if end is None else "camera recording" if rec is None else None
    return FinishedDay(
        day=day,
        recording_dir=rec.recording_dir if rec is not None else "",
        sim_dir=end.recording_dir if end is not None else "",
        feedback=feedback,
        missing=missing,
    )
