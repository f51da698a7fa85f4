"""``Dashboard``: subscribes to the bus and follows the memory service, and hands every
message to a ``DashboardLogger`` on one worker thread.

Zenoh callbacks only enqueue (no Zenoh or rerun work in them). The memory follower reads
``RemoteMemoryStore.watch``; when the service goes away it reconnects with
``after_version`` set to the last version it logged, so a restart loses no version.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import rerun as rr

from pam.bus import keys
from pam.bus.service import declare_health
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.dashboard.logger import DashboardLogger
from pam.memory.store import MemoryKey, MemoryVersion, StoreError
from pam.v1 import decision_pb2, perception_pb2, robot_pb2

RECONNECT_S = 1.0


@dataclass(frozen=True)
class MemorySource:
    """Which memory to follow, and where."""

    address: str  # HOST:PORT of the memory service
    user: str
    name: str = "fsm"
    token: str | None = None


class Dashboard:
    """Bus + memory -> rerun. ``run(stop)`` until ``stop`` is set or ``max_seconds`` pass."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        zenoh: ZenohConfig,
        robot: str = "desk",
        memory: MemorySource | None = None,
        raw_views: bool = False,
        routine: str | None = None,
        codec: str | None = None,
    ) -> None:
        # Raw views at full rate only when asked; otherwise at most one frame a second each.
        period = 0.0 if raw_views else 0.999
        self.logger = DashboardLogger(rec, routine=routine, codec=codec, frame_period_s=period)
        self.zenoh, self.robot, self.memory, self.raw_views = zenoh, robot, memory, raw_views
        self.inbox: queue.Queue[tuple[Callable, tuple]] = queue.Queue(maxsize=10_000)
        self.ready = threading.Event()

    def _put(self, fn: Callable, *args: object) -> None:
        # When the viewer is behind, dropping is better than blocking Zenoh.
        with contextlib.suppress(queue.Full):
            self.inbox.put_nowait((fn, args))

    def run(self, stop: threading.Event, max_seconds: float | None = None) -> int:
        log, robot = self.logger, self.robot
        deadline = None if max_seconds is None else time.monotonic() + max_seconds
        with open_session(self.zenoh) as session:
            topics = [
                (keys.CAMERA_FEED.key(robot), perception_pb2.Frame, log.frame),
                (keys.SCENE_EVENTS.key(robot), perception_pb2.SceneEvent, log.scene_event),
                (keys.SCENE_STATE.key(robot), perception_pb2.SceneState, log.scene_state),
                (keys.DECISION.key(robot), decision_pb2.Decision, log.decision),
                (keys.ARM_STATE.key(robot), robot_pb2.RobotState, log.arm),
                (keys.DAY_END.key(robot), decision_pb2.DayEnd, log.day_end),
            ]
            # The wrist camera is not in the back_pair feed: its raw view (thinned to 1 fps
            # unless every raw view is asked for).
            raw = "*" if self.raw_views else "wrist"
            topics.append((keys.CAMERA_RAW.key(robot, view=raw), perception_pb2.Frame, log.frame))
            subs = [
                subscribe(session, key, msg, lambda m, fn=fn: self._put(fn, m))
                for key, msg, fn in topics
            ]
            token = declare_health(session, robot, "dashboard")  # after the subscriptions
            follower = None
            if self.memory is not None:
                follower = threading.Thread(
                    target=self._follow_memory, args=(self.memory, stop), daemon=True
                )
                follower.start()
            self.ready.set()
            try:
                while not stop.is_set():
                    if deadline is not None and time.monotonic() >= deadline:
                        break
                    try:
                        fn, args = self.inbox.get(timeout=0.1)
                    except queue.Empty:
                        continue
                    fn(*args)
            finally:
                stop.set()
                for sub in subs:
                    sub.undeclare()
                token.undeclare()
                if follower is not None:
                    follower.join(timeout=5)
        self.logger.rec.flush()
        return 0

    def _follow_memory(self, src: MemorySource, stop: threading.Event) -> None:
        from pam.memory.client import RemoteMemoryStore

        key = MemoryKey(src.user, src.name)
        last = 0
        said = None  # the last problem noted: a retry that meets it again says nothing
        while not stop.is_set():
            try:
                with RemoteMemoryStore(src.address, token=src.token) as store:
                    for event in store.watch(key, after_version=last, stop=stop):
                        if isinstance(event, MemoryVersion):
                            last, said = event.version, None
                            self._put(self.logger.memory_version, event)
            except StoreError as exc:
                text = f"memory {src.address}: {exc}"
                if text != said:
                    said = text
                    self._put(self.logger.note, text)
            stop.wait(RECONNECT_S)
