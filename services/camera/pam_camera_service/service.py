"""``CameraService``: raw views in, the 1 fps back_pair feed and the day recording out.

Every input (raw frames, scene events, DayEnd) goes through one queue to one worker thread,
so the recorder sees them in arrival order (a day is finalised after its last frame) and no
Zenoh callback does more than an append. Raw frames are dropped, and counted, when the
worker falls more than ``MAX_BACKLOG`` items behind; events and DayEnd never are.

With frames from the bus it is a lockstep participant (``pam.bus.lockstep``): a lockstep
tick joins the same queue behind the frames robot_sim published before it, and the worker
acks it once it got there, i.e. after the feed frames those made were published.
"""

from __future__ import annotations

import os
import queue
import threading
from pathlib import Path

import zenoh
from google.protobuf.message import Message

from pam.bus import keys
from pam.bus.keys import CAMERA_DAY_RECORDED, SIM_EVENTS
from pam.bus.lockstep import Participant
from pam.bus.service import declare_health
from pam.bus.session import decode, open_session, publish, subscribe
from pam.day.transfer import RecordingServer
from pam.memory.catalog import TaskCatalog, builtin_catalog
from pam.v1 import common_pb2, decision_pb2, perception_pb2
from pam_camera_service import feed
from pam_camera_service.aligner import VIEWS, Pair, PairAligner
from pam_camera_service.config import CameraConfig
from pam_camera_service.recorder import DayRecorder

MAX_BACKLOG = 2000


def load_catalog(name_or_path: str) -> TaskCatalog:
    """A shipped catalogue name ('scenario_a') or a YAML file."""
    return (
        TaskCatalog.load(name_or_path)
        if Path(name_or_path).is_file()
        else builtin_catalog(name_or_path)
    )


class CameraService:
    """One camera process: ``run`` until the source ends, the step limit, or ``stop``."""

    def __init__(self, config: CameraConfig, stop: threading.Event | None = None) -> None:
        self.config = config
        self.stop = stop or threading.Event()
        self.aligner = PairAligner(config.feed_fps, config.pair_tolerance_s)
        self.recorder = (
            DayRecorder(
                config.record_dir,
                load_catalog(config.catalog),
                config.feed_fps,
                config.retention_days,
            )
            if config.record_dir is not None
            else None
        )
        self.inbox: queue.Queue[Message] = queue.Queue()
        self.feed_frames = 0
        self.dropped = 0
        self.caught_up = 0  # events recovered from robot_sim's history
        self._history_days: set[int] = set()
        self.lockstep: Participant | None = None

    def _put(self, msg: Message) -> None:
        droppable = isinstance(msg, perception_pb2.Frame | perception_pb2.SceneState)
        if droppable and self.inbox.qsize() > MAX_BACKLOG:
            self.dropped += 1
            return
        self.inbox.put(msg)

    def run(self) -> int:
        cfg, robot = self.config, self.config.robot
        with open_session(cfg.zenoh) as session:
            self.session = session
            subs = []
            source = None
            if cfg.source.kind == "zenoh":
                for view in VIEWS:
                    subs.append(
                        subscribe(
                            session,
                            keys.CAMERA_RAW.key(robot, view=view),
                            perception_pb2.Frame,
                            self._put,
                        )
                    )
            if cfg.source.kind != "day":  # a replay hands its events and DayEnd over itself
                subs.append(
                    subscribe(
                        session, keys.SCENE_EVENTS.key(robot), perception_pb2.SceneEvent, self._put
                    )
                )
                subs.append(
                    subscribe(session, keys.DAY_END.key(robot), decision_pb2.DayEnd, self._put)
                )
                if self.recorder is not None:  # the tracker's reports go into the recording
                    subs.append(
                        subscribe(
                            session,
                            keys.SCENE_STATE.key(robot),
                            perception_pb2.SceneState,
                            self._put,
                        )
                    )
            # Finished days go to hosts that share no disk with this one (the reflector).
            served = RecordingServer(session, robot, cfg.record_dir) if cfg.record_dir else None
            source = self._start_source(session)
            if cfg.source.kind == "zenoh":  # robot_sim's ticks wait for this camera's frames
                self.lockstep = Participant(session, robot, "camera", on_release=self.inbox.put)
            # Declared last, so that a peer that sees the token also sees the subscriptions.
            token = declare_health(session, robot, "camera")
            print(
                f"camera running: source {cfg.source.kind}, feed on {keys.CAMERA_FEED.key(robot)}"
                + (f", recording into {cfg.record_dir}" if cfg.record_dir else ""),
                flush=True,
            )
            try:
                self._work(source)
            finally:
                self.stop.set()
                if self.lockstep is not None:
                    self.lockstep.close()
                if source is not None:
                    source.join(timeout=5)
                for sub in subs:
                    sub.undeclare()
                if self.recorder is not None:
                    self.recorder.close()
                if served is not None:
                    served.close()
                token.undeclare()
        return 0

    def _start_source(self, session: zenoh.Session) -> threading.Thread | None:
        cfg = self.config
        if cfg.source.kind == "day":
            from pam_camera_service.sources import DayReplay

            src = DayReplay(
                Path(cfg.source.arg), session, cfg.robot, self._put, self.stop, cfg.speed
            )
        elif cfg.source.kind == "opencv":
            from pam_camera_service.sources import OpenCVCapture

            src = OpenCVCapture(
                cfg.source.arg,
                session,
                cfg.robot,
                self._put,
                self.stop,
                fps=cfg.raw_fps,
                day=cfg.day,
                quality=cfg.jpeg_quality,
            )
        else:
            return None
        src.start()
        return src

    def _work(self, source: threading.Thread | None) -> None:
        limit = self.config.max_feed_frames
        while not self.stop.is_set():
            try:
                msg = self.inbox.get(timeout=0.1)
            except queue.Empty:
                if source is not None and not source.is_alive():
                    return  # the replay or the capture ended and everything is handled
                continue
            if isinstance(msg, perception_pb2.Frame):
                self._catch_up(msg.time.day)
                for pair in self.aligner.push(msg):
                    self._emit(pair)
                    if limit is not None and self.feed_frames >= limit:
                        return
            elif isinstance(msg, perception_pb2.SceneEvent):
                if self.recorder is not None:
                    self.recorder.event(msg)
            elif isinstance(msg, perception_pb2.SceneState):
                if self.recorder is not None:
                    self.recorder.state(msg)
            elif isinstance(msg, decision_pb2.DayEnd):
                self._day_end(msg)
            elif isinstance(msg, common_pb2.ClockTick) and self.lockstep is not None:
                self.lockstep.ack(msg)  # every frame published before the tick is forwarded

    def _catch_up(self, day: int) -> None:
        """Once per day and run, fetch the events published before this process listened.

        Done on the first frame of the day (which proves the route to robot_sim exists),
        not at start, when the queryable may not be known yet.
        """
        if self.recorder is None or self.config.source.kind != "zenoh" or day in self._history_days:
            return
        self._history_days.add(day)
        replies = self.session.get(
            SIM_EVENTS.key(self.config.robot),
            timeout=2.0,
            consolidation=zenoh.ConsolidationMode.NONE,  # every reply has the same key
        )
        for reply in replies:
            if reply.ok is None:
                continue
            try:
                event = decode(reply.ok, perception_pb2.SceneEvent)
            except ValueError:
                continue
            if event.time.day == day and self.recorder.event(event):
                self.caught_up += 1

    def _emit(self, pair: Pair) -> None:
        q = self.config.jpeg_quality
        try:
            data, w, h = feed.side_by_side(pair.left, pair.right, q)
        except ValueError as exc:
            print(f"camera: frame {pair.index} of day {pair.day} skipped: {exc}", flush=True)
            return
        frame = perception_pb2.Frame(
            time=common_pb2.SimTime(day=pair.day, t_s=pair.t_s),
            view="back_pair",
            width=w,
            height=h,
            encoding=feed.JPEG,
            data=data,
            seq=pair.index,
        )
        publish(self.session, keys.CAMERA_FEED.key(self.config.robot), frame)
        self.feed_frames += 1
        if self.recorder is not None:
            views = {
                "pair": data,
                "left_back": feed.jpeg_bytes(pair.left, q),
                "right_back": feed.jpeg_bytes(pair.right, q),
            }
            self.recorder.frame(pair.day, pair.index, views, (pair.left.width, pair.left.height))

    def _day_end(self, msg: decision_pb2.DayEnd) -> None:
        if self.recorder is None:
            return
        folder = self.recorder.finish(msg.time.day, msg.time.t_s)
        if folder is None:
            return
        print(f"camera recorded day {msg.time.day} into {folder}", flush=True)
        publish(
            self.session,
            CAMERA_DAY_RECORDED.key(self.config.robot),
            decision_pb2.DayEnd(
                time=msg.time, recording_dir=os.fspath(folder), feedback=msg.feedback
            ),
        )
