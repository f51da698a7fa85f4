"""``PairAligner``: pairs left_back and right_back frames by nearest timestamp at each feed
instant ``k / fps`` of a day."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from pam.v1 import perception_pb2

VIEWS = ("left_back", "right_back")
_EPS = 1e-6


@dataclass(frozen=True)
class Pair:
    """The two views chosen for feed frame ``index`` of ``day`` (at ``t_s = index / fps``)."""

    day: int
    index: int
    t_s: float
    left: perception_pb2.Frame
    right: perception_pb2.Frame


class PairAligner:
    """Feed frames out of two raw streams.

    ``push`` a raw frame of either view; it returns the pairs that became decidable: feed
    instant ``k / fps`` is decided once both views have a frame at or after it, then each
    view's frame nearest to it is taken. When a view has no frame within ``tolerance_s`` of
    an instant (the source paused, or this process restarted mid-day) that instant is
    skipped, never paired with a stale frame. A frame of a later day starts that day at k=0;
    frames of earlier days are ignored.
    """

    def __init__(self, fps: float, tolerance_s: float, depth: int = 256) -> None:
        self.fps = fps
        self.tolerance_s = tolerance_s
        self.day = 0
        self.next_index = 0
        self.skipped = 0
        self._buf: dict[str, deque[perception_pb2.Frame]] = {v: deque(maxlen=depth) for v in VIEWS}

    def push(self, frame: perception_pb2.Frame) -> list[Pair]:
        if frame.view not in self._buf or frame.time.day < self.day:
            return []
        if frame.time.day > self.day:
            self.day, self.next_index = frame.time.day, 0
            for buf in self._buf.values():
                buf.clear()
        buf = self._buf[frame.view]
        if buf and frame.time.t_s < buf[-1].time.t_s:
            return []  # out of order: keep each buffer sorted
        buf.append(frame)
        return self._decide()

    def _decide(self) -> list[Pair]:
        out: list[Pair] = []
        bufs = [self._buf[v] for v in VIEWS]
        while True:
            target = self.next_index / self.fps
            if any(not b or b[-1].time.t_s < target - _EPS for b in bufs):
                return out
            picks = [min(b, key=lambda f: abs(f.time.t_s - target)) for b in bufs]
            if any(abs(p.time.t_s - target) > self.tolerance_s for p in picks):
                first = max(b[0].time.t_s for b in bufs) - self.tolerance_s
                jump = math.ceil(first * self.fps - _EPS)
                self.skipped += max(1, jump - self.next_index)
                self.next_index = max(self.next_index + 1, jump)
                continue
            out.append(Pair(self.day, self.next_index, target, picks[0], picks[1]))
            self.next_index += 1
            horizon = self.next_index / self.fps - self.tolerance_s
            for b in bufs:
                while len(b) > 1 and b[0].time.t_s < horizon:
                    b.popleft()
