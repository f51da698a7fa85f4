"""``RunClock``: one continuous ``run`` timeline over a multi-day run.

Every bus message carries ``SimTime(day, t_s)``, seconds since *its* day started, so on the
``sim`` timeline the days pile up on top of each other. ``RunClock`` lays the days end to end:
day ``d`` starts where day ``d - 1`` ended (its ``DayEnd`` time, or failing that the last
time seen on it) plus ``DAY_GAP_S``, so the ``run`` timeline is cumulative simulated seconds
and never goes back. The gap keeps a day's last sample and the next day's first apart.
"""

from __future__ import annotations

from pam.v1 import common_pb2

DAY_GAP_S = 1.0  # simulated seconds between one day's end and the next day's start


class RunClock:
    """Maps ``(day, t_s)`` to seconds on the ``run`` timeline; ``now`` is the latest seen."""

    def __init__(self) -> None:
        self.start: dict[int, float] = {}  # run seconds at which each day starts
        self.end: dict[int, float] = {}  # the day's own t_s at its end (DayEnd, else the latest)
        self.ended: set[int] = set()  # days whose DayEnd arrived
        self.now = 0.0  # the latest run time mapped
        self.day = 0  # the latest day seen

    def run_s(self, t: common_pb2.SimTime) -> float:
        """Run seconds of ``t``; the first message of a new day opens that day."""
        day, t_s = t.day, t.t_s
        if day not in self.start:
            before = [d for d in self.start if d < day]
            if before:
                last = max(before)
                self.start[day] = self.start[last] + self.end.get(last, 0.0) + DAY_GAP_S
            else:
                self.start[day] = 0.0 if not self.start else max(self.start.values())
        if day not in self.ended:
            self.end[day] = max(self.end.get(day, 0.0), t_s)
        run = self.start[day] + t_s
        if day >= self.day:
            self.day = day
            self.now = max(self.now, run)
        return run

    def day_ended(self, t: common_pb2.SimTime) -> float:
        """Record day ``t.day``'s end at ``t.t_s``; returns its run time."""
        run = self.run_s(t)
        self.end[t.day] = t.t_s
        self.ended.add(t.day)
        return run
