"""Frame sources that run in this process: a recorded day folder, replayed, and a local
camera (or video file) through OpenCV. Each runs in its own thread, publishes what it reads
on the bus as a robot_sim would (raw views, and for a day its events, clock and DayEnd) and
hands each message to the camera pipeline through ``sink``."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import zenoh
from google.protobuf.message import Message

from pam.bus import keys
from pam.bus.clock import WallClock
from pam.bus.session import publish
from pam.day import load_day
from pam.perception import wire
from pam.v1 import common_pb2, decision_pb2, perception_pb2
from pam_camera_service.feed import JPEG, encode_jpeg

Sink = Callable[[Message], None]
CLOCK_PERIOD_S = 0.1


def _frame(view: str, day: int, t: float, seq: int, data: bytes, w: int, h: int):
    return perception_pb2.Frame(
        time=common_pb2.SimTime(day=day, t_s=t),
        view=view,
        width=w,
        height=h,
        encoding=JPEG,
        data=data,
        seq=seq,
    )


class DayReplay(threading.Thread):
    """Replays a day folder at ``speed`` (0 = max): raw views, events, the tracker's scene
    states, clock, DayEnd (only the day's perceived part: a recording needs no truth)."""

    def __init__(
        self,
        folder: Path,
        session: zenoh.Session,
        robot: str,
        sink: Sink,
        stop: threading.Event,
        speed: float = 1.0,
    ) -> None:
        super().__init__(name="day-replay", daemon=True)
        self.day = load_day(folder)
        self.folder = Path(folder)
        self.session, self.robot, self.sink, self.stop, self.speed = (
            session,
            robot,
            sink,
            stop,
            speed,
        )
        if not self.day.rendered:
            raise ValueError(f"{folder}: the day has no frames to replay (rendered is false)")

    def _views(self, i: int) -> list[tuple[str, bytes]]:
        views = self.day.meta.get("views", [])
        if "left_back" in views and "right_back" in views:
            return [
                (v, self.day.frame_path(i, v).read_bytes()) for v in ("left_back", "right_back")
            ]
        pair = cv2.imread(str(self.day.frame_path(i, "pair")))
        half = pair.shape[1] // 2
        return [
            ("left_back", encode_jpeg(pair[:, :half], 90)),
            ("right_back", encode_jpeg(pair[:, half:], 90)),
        ]

    def run(self) -> None:
        day_n, fps = int(self.day.meta["day"]), self.day.fps
        events = self.day.events
        states = self.day.states
        ei, si, wall0, next_clock = 0, 0, time.monotonic(), 0.0
        w = int(self.day.meta.get("width") or 0)
        h = int(self.day.meta.get("height") or 0)
        t = 0.0
        for i in range(self.day.n_frames):
            if self.stop.is_set():
                return
            t = i / fps
            if self.speed > 0 and self.stop.wait(
                max(0.0, wall0 + t / self.speed - time.monotonic())
            ):
                return
            while ei < len(events) and events[ei].t <= t:
                self._out(keys.SCENE_EVENTS.key(self.robot), wire.event_to_pb(events[ei], day_n))
                ei += 1
            while si < len(states) and states[si].t <= t:
                self._out(keys.SCENE_STATE.key(self.robot), wire.state_to_pb(states[si], day_n))
                si += 1
            for view, data in self._views(i):
                frame = _frame(view, day_n, t, i, data, w, h)
                self._out(keys.CAMERA_RAW.key(self.robot, view=view), frame)
            if time.monotonic() >= next_clock:
                next_clock = time.monotonic() + CLOCK_PERIOD_S
                self._clock(day_n, t, True)
        self._clock(day_n, t, False)
        self._out(
            keys.DAY_END.key(self.robot),
            decision_pb2.DayEnd(
                time=common_pb2.SimTime(day=day_n, t_s=t), recording_dir=str(self.folder)
            ),
        )

    def _clock(self, day: int, t: float, running: bool) -> None:
        tick = common_pb2.ClockTick(
            now=common_pb2.SimTime(day=day, t_s=t), rate=self.speed or 1.0, day_running=running
        )
        publish(self.session, keys.CLOCK.key(self.robot), tick)

    def _out(self, key: str, msg: Message) -> None:
        publish(self.session, key, msg)
        self.sink(msg)


class OpenCVCapture(threading.Thread):
    """Reads a local camera (index), two cameras ('L,R') or a video file at ``fps``,
    stamped with a wall clock this process owns (so it also publishes the ClockTick)."""

    def __init__(
        self,
        spec: str,
        session: zenoh.Session,
        robot: str,
        sink: Sink,
        stop: threading.Event,
        *,
        fps: float = 30.0,
        day: int = 1,
        quality: int = 85,
    ) -> None:
        super().__init__(name="opencv-capture", daemon=True)
        parts = [p.strip() for p in spec.split(",")]
        self.caps = [cv2.VideoCapture(int(p) if p.isdigit() else p) for p in parts]
        bad = [p for p, c in zip(parts, self.caps, strict=True) if not c.isOpened()]
        if bad:
            raise OSError(f"cannot open camera or video {', '.join(map(json.dumps, bad))}")
        self.session, self.robot, self.sink, self.stop = session, robot, sink, stop
        self.fps, self.quality = fps, quality
        self.clock = WallClock(day=day)
        self.ended = threading.Event()

    def run(self) -> None:
        seq, next_clock = 0, 0.0
        try:
            while not self.stop.is_set():
                t = self.clock.now()
                images = []
                for cap in self.caps:
                    ok, bgr = cap.read()
                    if not ok:
                        return  # the device went away or the video ended
                    images.append(bgr)
                if len(images) == 1:
                    images = images * 2
                for view, bgr in zip(("left_back", "right_back"), images, strict=True):
                    h, w = bgr.shape[:2]
                    frame = _frame(
                        view, self.clock.day, t, seq, encode_jpeg(bgr, self.quality), w, h
                    )
                    publish(self.session, keys.CAMERA_RAW.key(self.robot, view=view), frame)
                    self.sink(frame)
                seq += 1
                if time.monotonic() >= next_clock:
                    next_clock = time.monotonic() + CLOCK_PERIOD_S
                    publish(self.session, keys.CLOCK.key(self.robot), self.clock.tick())
                self.stop.wait(max(0.0, seq / self.fps - self.clock.now()))
        finally:
            self.ended.set()
            for cap in self.caps:
                cap.release()
