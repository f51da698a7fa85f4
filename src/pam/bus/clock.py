"""The shared clock: seconds since the start of the current day, simulated or wall.

The logic never reads ``time`` directly; it is handed a ``Clock``. A simulated day runs
at any rate, and every service agrees on the time by following the ``ClockTick``
messages of whoever owns time (``RemoteClock``). In lockstep (``pam.bus.lockstep``) a
tick's time is exact and the clock stands still at it until the next one.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol

from pam.v1 import common_pb2


class Clock(Protocol):
    """Time of day as every service sees it."""

    def now(self) -> float:
        """Seconds since the current day started."""
        ...

    @property
    def day(self) -> int:
        """The 1-based index of the current day."""
        ...


class ManualClock:
    """A clock that moves only when told to: for tests and for the in-process evaluation."""

    def __init__(self, t: float = 0.0, day: int = 1) -> None:
        self._t = t
        self._day = day

    def now(self) -> float:
        return self._t

    @property
    def day(self) -> int:
        return self._day

    def advance(self, dt: float) -> float:
        if dt < 0:
            raise ValueError(f"time cannot go backwards (dt={dt})")
        self._t += dt
        return self._t

    def new_day(self, day: int | None = None) -> None:
        self._day = self._day + 1 if day is None else day
        self._t = 0.0


class WallClock:
    """Monotonic wall time, optionally sped up: ``rate`` simulated seconds per wall second."""

    def __init__(self, rate: float = 1.0, day: int = 1) -> None:
        if rate <= 0:
            raise ValueError(f"clock rate must be positive, got {rate}")
        self.rate = rate
        self._day = day
        self._t0 = time.monotonic()

    def now(self) -> float:
        return (time.monotonic() - self._t0) * self.rate

    @property
    def day(self) -> int:
        return self._day

    def tick(self, day_running: bool = True) -> common_pb2.ClockTick:
        return common_pb2.ClockTick(
            now=common_pb2.SimTime(day=self._day, t_s=self.now()),
            rate=self.rate,
            day_running=day_running,
        )


class RemoteClock:
    """Follows ClockTick messages and interpolates between them at the announced rate; a
    lockstep tick is held (time never runs past it until the next tick)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._t = 0.0
        self._day = 0
        self._rate = 1.0
        self._at = time.monotonic()
        self._running = False
        self._lockstep = False
        self._waiting: dict[int, float] = {}  # thread id -> the time it waits for (wait_until)
        self._seen = threading.Event()

    def on_tick(self, tick: common_pb2.ClockTick) -> None:
        with self._changed:
            self._t, self._day, self._rate = tick.now.t_s, tick.now.day, tick.rate or 1.0
            self._running = tick.day_running
            self._lockstep = tick.lockstep
            self._at = time.monotonic()
            self._changed.notify_all()
        self._seen.set()

    def wait_until(self, t: float, poll_s: float = 0.002) -> bool:
        """Block until the day's time reaches ``t`` (True) or the day stops, changes or
        starts over (False; ``halt`` too). While blocked the thread counts as waiting for
        ``t`` (``waiting_past``)."""
        me = threading.get_ident()
        with self._changed:
            day, since = self._day, self._t
            self._waiting[me] = t
            try:
                while True:
                    if not self._running or self._day != day or self._t < since:
                        return False
                    if self._now() >= t:
                        return True
                    # Free running, time moves between ticks: look again soon.
                    self._changed.wait(None if self._lockstep else poll_s)
            finally:
                del self._waiting[me]

    def halt(self) -> None:
        """Stop the clock here (the service is shutting down): ``wait_until`` returns False."""
        with self._changed:
            self._t, self._running = self._now(), False
            self._changed.notify_all()

    def waiting_past(self, t: float) -> bool:
        """Whether a thread is blocked in ``wait_until`` for a time later than ``t`` (it
        is done with everything up to ``t``)."""
        with self._lock:
            return any(w > t for w in self._waiting.values())

    def wait_synced(self, timeout: float) -> bool:
        """Block until the first tick arrived; False on timeout."""
        return self._seen.wait(timeout)

    def now(self) -> float:
        with self._lock:
            return self._now()

    def _now(self) -> float:
        if not self._running or self._lockstep:
            return self._t
        return self._t + (time.monotonic() - self._at) * self._rate

    @property
    def day(self) -> int:
        with self._lock:
            return self._day

    @property
    def lockstep(self) -> bool:
        """Whether the last tick was a lockstep one (time is held at it)."""
        with self._lock:
            return self._lockstep

    @property
    def running(self) -> bool:
        """Whether the day is running (time moves on); False before the first tick and after
        the day's last one."""
        with self._lock:
            return self._running
