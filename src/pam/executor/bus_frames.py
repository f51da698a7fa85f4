"""``BusFrames``: the latest camera frame of each view a policy reads, from the bus.

robot_sim (``--render WxH``) or a camera source publishes one JPEG ``Frame`` per view on
``pam/<robot>/camera/<view>/raw``. A subscriber per watched view keeps only the latest
frame and its wall time of arrival; the image is decoded when the runtime asks for it, and
once per frame (the control loop at 20 Hz asks twice per frame of a 10 fps render, and a
frame nobody reads costs nothing). Frames come at the source's own rate, so an observation
holds the latest frame of each view, up to one frame period old (0.1 s of simulated time
at robot_sim's default ``--render-fps 10``), not one rendered for that control period.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable

import cv2
import numpy as np
import zenoh

from pam.bus import keys
from pam.bus.session import subscribe
from pam.perception.wire import frame_bgr
from pam.v1 import perception_pb2


class FrameError(ValueError):
    """A frame that does not decode; the message names the view."""


def decode_rgb(frame: perception_pb2.Frame) -> np.ndarray:
    """A Frame's image as (H, W, 3) uint8 RGB (JPEG, PNG or raw RGB8); FrameError if not."""
    try:
        return cv2.cvtColor(frame_bgr(frame), cv2.COLOR_BGR2RGB)
    except ValueError as exc:
        raise FrameError(str(exc)) from None


class BusFrames:
    """The latest frame of each watched view of ``robot`` (thread-safe).

    ``clock`` is the wall clock that ages frames (``time.monotonic``); staleness is a
    matter of wall time, since a source that stopped rendering stops its frames, not the
    arm's clock.
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        views: Iterable[str] = (),
        *,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.session, self.robot, self.clock = session, robot, clock
        self._lock = threading.Lock()
        self._subs: dict[str, zenoh.Subscriber] = {}
        self._since: dict[str, float] = {}  # view -> when its subscriber was declared
        self._latest: dict[str, tuple[perception_pb2.Frame, float]] = {}  # frame, arrival
        self._decoded: dict[str, tuple[perception_pb2.Frame, np.ndarray]] = {}  # its RGB
        self.watch(views)

    def watch(self, views: Iterable[str]) -> None:
        """Subscribe to the views not watched yet (declared here, outside any callback)."""
        for view in views:
            if view in self._subs:
                continue
            key = keys.CAMERA_RAW.key(self.robot, view=view)
            with self._lock:
                self._since[view] = self.clock()
            self._subs[view] = subscribe(
                self.session, key, perception_pb2.Frame, lambda f, v=view: self._put(v, f)
            )

    def _put(self, view: str, frame: perception_pb2.Frame) -> None:
        with self._lock:
            self._latest[view] = (frame, self.clock())

    def stale(self, views: Iterable[str], max_age_s: float) -> list[str]:
        """The views with no frame for ``max_age_s`` wall seconds (or none since watched
        that long ago)."""
        now = self.clock()
        with self._lock:
            return [
                v
                for v in views
                if now - (self._latest[v][1] if v in self._latest else self._since[v]) > max_age_s
            ]

    def waiting(self, views: Iterable[str]) -> list[str]:
        """The views that have had no frame yet."""
        with self._lock:
            return [v for v in views if v not in self._latest]

    def images(self, views: Iterable[str]) -> dict[str, np.ndarray]:
        """View -> the latest frame as (H, W, 3) uint8 RGB (the views that have one);
        :class:`FrameError` if one does not decode."""
        out: dict[str, np.ndarray] = {}
        for view in views:
            with self._lock:
                latest = self._latest.get(view)
                cached = self._decoded.get(view)
            if latest is None:
                continue
            frame = latest[0]
            if cached is None or cached[0] is not frame:
                cached = (frame, decode_rgb(frame))
                with self._lock:
                    self._decoded[view] = cached
            out[view] = cached[1]
        return out

    def close(self) -> None:
        for sub in self._subs.values():
            sub.undeclare()
        self._subs.clear()
