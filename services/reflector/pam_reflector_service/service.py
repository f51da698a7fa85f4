"""The reflector service: when a day ends, rewrite the memory from that day.

It listens for the end of each day twice over: robot_sim's ``day/end`` (the day number and
the person's feedback; its folder has no frames) and the camera's ``camera/day_recorded``
(the folder it recorded: frames, perceived events and scene states). ``DayJoin`` pairs them
by day in whichever order they come and waits ``join_wait_s`` for a missing one; the day is
reflected on the camera's folder, or, with the embedded backend and no recording, on
robot_sim's (events only); never on a folder without frames with the vlm backend. With
``--days-from robot_sim`` only ``day/end`` is read. It collects the day's dispatched
decisions from the predictor's stream, and then runs the same reflector the evaluation uses on what was
perceived that day (``Day.observation``: the recording's events, scene states and frames,
and the robot's own dispatches; never a ground truth) and what the person said about the
day: the feedback entries the memory service keeps for that day (``pam feedback``), after
the ``DayEnd``'s own feedback text, if any. The new memory is written as a new version with
optimistic concurrency (a person's edit in between is not overwritten: the reflection is
redone on top of it). A day whose reflection could not be written (the memory service
down) stays queued and is retried, so no day is lost.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import threading
from functools import partial
from pathlib import Path

import zenoh

from pam.bus import keys
from pam.bus.keys import CAMERA_DAY_RECORDED
from pam.bus.service import declare_health
from pam.bus.session import open_session, subscribe
from pam.day import DayFormatError, load_day
from pam.day.transfer import TransferError, fetch_day
from pam.memory import diff
from pam.memory.store import MemoryKey, MemoryStore, NotFound, StoreError, VersionConflict
from pam.perception import RobotOutcome
from pam.predictor.step import TOO_LATE
from pam.sim.routine import load_routine
from pam.threads import run_together
from pam.v1 import decision_pb2
from pam_reflector_service.config import ReflectorServiceConfig
from pam_reflector_service.days import DayJoin, FinishedDay

log = logging.getLogger("pam.reflector")


class ReflectorService:
    def __init__(self, config: ReflectorServiceConfig, stop: threading.Event) -> None:
        self.config = config
        self.stop = stop
        self.catalog = load_routine(config.routine).catalog
        camera = config.days_from == "camera"
        self.days = DayJoin(config.join_wait_s if camera else 0.0)
        # day -> (t, task, outcome): 'accepted' when dispatched, 'dispatched' (what the robot
        # would have done) when the predictor decided it but did not start it in time
        self._decisions: dict[int, list[tuple[float, int, str]]] = {}
        self._held_back: dict[tuple[int, int], float] = {}  # (day, task) -> its latest such tick
        self._lock = threading.Lock()
        self.reflected = 0
        self.reflector = self._make_reflector()
        self.session: zenoh.Session | None = None

    def _make_reflector(self):
        c = self.config
        if c.backend == "vlm":
            from pam.reflector.vlm import VlmReflector
            from pam.vlm.chat import VlmConfig

            cfg = VlmConfig.for_reflector(
                base_url=c.vlm_url, model=c.vlm_model, api_key=c.vlm_api_key
            )
            return VlmReflector(c.kind, cfg, catalog=self.catalog)
        from pam.reflector.embedded import EmbeddedReflector

        return EmbeddedReflector(c.kind, self.catalog)

    def _on_decision(self, msg: decision_pb2.Decision) -> None:
        """Keep what the robot was asked to do: each dispatch, and the first tick of a task
        the predictor decided but did not start, as the person usually does it before the
        arm could (``pam.predictor.step.TOO_LATE``). That rule fired in time: the arm's speed
        is no reason to change it."""
        if msg.dispatched:
            kind = "accepted"
        elif msg.veto.startswith(TOO_LATE):
            kind = "dispatched"
        else:
            return
        t, k = msg.time.t_s, msg.task_index
        with self._lock:
            if kind == "dispatched":  # one ask per run of such ticks
                before = self._held_back.get((msg.time.day, k))
                self._held_back[(msg.time.day, k)] = t
                if before is not None and t - before <= 1.5:
                    return
            self._decisions.setdefault(msg.time.day, []).append((t, k, kind))

    def reflect_day(self, end: decision_pb2.DayEnd) -> bool:
        """Reflect one finished day; False when it must be retried later."""
        from pam.memory.client import RemoteMemoryStore

        c = self.config
        key = MemoryKey(c.memory_user, c.memory_name)
        try:
            day = load_day(Path(end.recording_dir), check_frames=c.backend == "vlm")
        except DayFormatError as exc:
            log.error(
                "day %d: cannot reflect on %s: %s (skipped)", end.time.day, end.recording_dir, exc
            )
            return True
        if c.backend == "vlm" and not day.frame_paths():
            log.error(
                "day %d: %s has no frames, and the vlm backend reflects on frames: not "
                "reflected (record the day with the camera service, robot_sim rendering)",
                end.time.day,
                end.recording_dir,
            )
            return True
        with self._lock:
            decisions = self._decisions.pop(end.time.day, [])
        robot = tuple(
            RobotOutcome(t, k, self.catalog[k].action, kind)
            for t, k, kind in sorted(decisions)
            if 0 <= k < len(self.catalog)
        )
        store = RemoteMemoryStore(
            c.memory_addr, token=c.memory_token, tls_ca=c.memory_tls_ca, timeout=10.0
        )
        try:
            feedback = self._feedback(store, key, end)
            material = day.observation(feedback=feedback, robot=robot or None)
            for _ in range(3):  # a concurrent write by a person: reflect again on top of it
                try:
                    current = store.get(key)
                    prior, version = current.memory, current.info.version
                except NotFound:
                    prior, version = None, 0
                result = self.reflector.reflect(material, prior)
                if result.memory is None or result.error:
                    log.error(
                        "day %d: reflection failed (%s); the memory is unchanged (%d model "
                        "call(s), %d prompt tokens spent)",
                        end.time.day,
                        result.error,
                        result.calls,
                        result.prompt_tokens,
                    )
                    return True
                reason = f"reflection after day {end.time.day}"
                try:
                    if version == 0:
                        store.create(key, result.memory, author="reflector", reason=reason)
                    else:
                        store.update(
                            key,
                            result.memory,
                            expected_version=version,
                            author="reflector",
                            reason=reason,
                        )
                except VersionConflict:
                    continue
                print(
                    diff(prior, result.memory).format(f"memory after day {end.time.day}"),
                    flush=True,
                )
                print(
                    f"day {end.time.day}: reflected in {result.calls} model call(s), "
                    f"{result.prompt_tokens} prompt + {result.completion_tokens} completion "
                    "tokens",
                    flush=True,
                )
                for sentence in result.unused_feedback:
                    log.warning("day %d: feedback unused: %s", end.time.day, sentence)
                self.reflected += 1
                return True
            return False
        except StoreError as exc:
            with self._lock:
                self._decisions.setdefault(end.time.day, []).extend(decisions)
            log.warning("day %d: memory service: %s; will retry", end.time.day, exc)
            return False
        finally:
            store.close()

    def _feedback(self, store: MemoryStore, key: MemoryKey, end: decision_pb2.DayEnd) -> str:
        """The day's feedback for the reflector: the DayEnd's text, then the entries kept for
        that day, one per line (so sentences of two entries never run together)."""
        if end.time.day < 1:  # days are 1-based; asking would be refused, and retried forever
            log.warning("day %d is not a day number; no feedback entries read", end.time.day)
            return end.feedback
        entries = store.list_feedback(key, end.time.day)
        if entries:
            used = ", ".join(f"{e.id} ({e.author})" for e in entries)
            print(f"day {end.time.day}: reflecting with feedback entries {used}", flush=True)
        texts = [end.feedback] if end.feedback.strip() else []
        return "\n".join(texts + [e.text for e in entries])

    def folder_for(self, finished: FinishedDay) -> decision_pb2.DayEnd | None:
        """The DayEnd to reflect ``finished`` on, or None (logged) when there is no folder
        this backend can use."""
        n, c = finished.day, self.config
        if c.days_from == "robot_sim":
            if not finished.sim_dir:
                log.warning("day %d ended without a recording folder; nothing to reflect on", n)
                return None
            return finished.as_day_end(finished.sim_dir)
        wait = f"{self.days.wait_s:g} s"
        if finished.recording_dir:
            if finished.missing:
                log.warning(
                    "day %d: no day/end within %s of the camera's recording; reflecting on the "
                    "recording with the feedback it carries",
                    n,
                    wait,
                )
            return finished.as_day_end(finished.recording_dir)
        if c.backend == "vlm":
            log.error(
                "day %d: no camera recording within %s of day/end, and the vlm backend "
                "reflects on frames (robot_sim's folder has none): not reflected",
                n,
                wait,
            )
            return None
        if not finished.sim_dir:
            log.warning("day %d: no camera recording and no folder in day/end; not reflected", n)
            return None
        log.warning(
            "day %d: no camera recording within %s of day/end; reflecting on robot_sim's "
            "folder %s (its perceived events, no frames)",
            n,
            wait,
            finished.sim_dir,
        )
        return finished.as_day_end(finished.sim_dir)

    def fetched(self, end: decision_pb2.DayEnd, into: Path) -> decision_pb2.DayEnd | None:
        """``end`` itself when its folder is on this host; else the camera's recording
        fetched over the bus into ``into`` (hosts that share no disk), or None (logged)."""
        folder = Path(end.recording_dir)
        if folder.is_dir() or self.session is None:
            return end
        try:
            local = fetch_day(
                self.session, self.config.robot, folder.name, into, self.config.fetch_timeout_s
            )
        except TransferError as exc:
            log.error("day %d: %s is not on this host: %s", end.time.day, folder, exc)
            return None
        files = sum(1 for p in local.rglob("*") if p.is_file())
        print(f"day {end.time.day}: fetched {folder.name} over the bus ({files} files)", flush=True)
        copy = decision_pb2.DayEnd()
        copy.CopyFrom(end)
        copy.recording_dir = str(local)
        return copy

    def run(self) -> int:
        with open_session(self.config.zenoh) as session:
            return self.serve(session)

    def serve(self, session: zenoh.Session) -> int:
        """Reflect this robot's days until stopped (or ``max_days``), on an open session."""
        c = self.config
        self.session = session
        # Where recordings from another host are fetched to (each removed once reflected).
        self._fetch_dir = Path(tempfile.mkdtemp(prefix="pam-reflector-"))
        subs = [
            subscribe(
                session, keys.DECISION.key(c.robot), decision_pb2.Decision, self._on_decision
            ),
            subscribe(session, keys.DAY_END.key(c.robot), decision_pb2.DayEnd, self.days.end),
        ]
        if c.days_from == "camera":
            subs.append(
                subscribe(
                    session,
                    CAMERA_DAY_RECORDED.key(c.robot),
                    decision_pb2.DayEnd,
                    self.days.recorded,
                )
            )
        token = declare_health(session, c.robot, "reflector")
        print(
            f"reflector service running for robot {c.robot!r} ({c.backend}, {c.kind})",
            flush=True,
        )
        try:
            self._serve_days()
        finally:
            shutil.rmtree(self._fetch_dir, ignore_errors=True)
            token.undeclare()
            for s in subs:
                s.undeclare()
        return 0

    def _serve_days(self) -> None:
        c = self.config
        while not self.stop.wait(0.2):
            for n, which in self.days.take_late():
                log.warning("day %d: a %s came after the day was handled; ignored", n, which)
            for finished in self.days.ready():
                end = self.folder_for(finished)
                if end is not None and finished.recording_dir:
                    end = self.fetched(end, self._fetch_dir)
                if end is None:
                    continue
                while not self.reflect_day(end) and not self.stop.wait(1.0):
                    pass
                if end.recording_dir.startswith(str(self._fetch_dir)):
                    shutil.rmtree(end.recording_dir, ignore_errors=True)  # the camera keeps it
                if c.max_days and self.reflected >= c.max_days:
                    return


def serve_robots(configs: list[ReflectorServiceConfig], stop: threading.Event) -> int:
    """One reflector for several robots: one Zenoh session, one ``ReflectorService`` per
    robot (its own person's memory and routine), each in its own thread. Returns when all
    are done (``max_days``) or ``stop`` is set; if one fails, the others are stopped too."""
    if len(configs) == 1:
        return ReflectorService(configs[0], stop).run()
    services = [ReflectorService(c, stop) for c in configs]
    with open_session(configs[0].zenoh) as session:
        jobs = {f"reflector-{s.config.robot}": partial(s.serve, session) for s in services}
        run_together(jobs, on_failure=stop.set)
    return 0
