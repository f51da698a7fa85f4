"""The predictor service: the same ``PredictorLoop`` the tests drive, fed from Zenoh.

It follows the shared clock (robot_sim's ClockTick), ticks once per simulated second,
reads the memory once and then follows the memory service's watch stream, dispatches to
the executor over gRPC, and publishes every decision. When the backend keeps failing
(a VLM server down or slow) it keeps answering NO_ACT and withdraws its liveliness token
until the backend recovers; when the memory or executor service is down it keeps going
and reconnects.

Latest window first: it decides one tick at a time (one backend request in flight) and,
when the backend is slower than the clock, goes on to the newest due tick and skips the
stale ones (``LatestTick``); each decision carries how many it skipped (``dropped_ticks``)
and when it was made (``decided_at_s``), and the log says so. A VLM call is bounded by
``vlm_deadline_s`` however the server answers.

Lockstep (``pam.bus.lockstep``): it is a participant that reads the camera's feed, so a
tick reaches it once the camera acked it (the tick's frames are in); time holds at the tick,
every due second is decided (none skipped: robot_sim waits), and then it acks. The
cadence is the simulated time's whole seconds either way, so a lockstep day decides the same
windows at any speed.

A task's end reaches the decisions at a tick, never in between: the executor's status
stream is read into a mailbox that each decision empties. In lockstep the decision also asks
the executor (``GetTask``) for the running task, since the stream may still be on its way:
robot_sim holds at the tick until every RobotState up to it was answered, and the executor
records a task's end before it answers the state that ended it, so the answer is the same
on every run.
"""

from __future__ import annotations

import logging
import threading
import time

from pam.bus import keys
from pam.bus.clock import RemoteClock
from pam.bus.lockstep import Participant
from pam.bus.service import declare_health
from pam.bus.session import open_session, publish, subscribe
from pam.executor.status import TaskStatus
from pam.memory.store import MemoryDeleted, MemoryKey, NotFound, StoreError
from pam.perception import wire
from pam.predictor.gate import GatedPredictor, model_calls
from pam.predictor.loop import DecisionRecord, LatestTick, PredictorLoop
from pam.predictor.window import TickInputs
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, decision_pb2, perception_pb2
from pam_predictor_service.config import PredictorServiceConfig

log = logging.getLogger("pam.predictor")
# A tick's time plus this reaches the whole second it stands for (3 x 0.1 s is 0.30000000000000004).
TICK_EPS_S = 1e-6


class PredictorService:
    def __init__(self, config: PredictorServiceConfig, stop: threading.Event) -> None:
        self.config = config
        self.stop = stop
        self.catalog = load_routine(config.routine).catalog
        self.inputs = TickInputs()
        self.clock = RemoteClock()
        self.memory_version = ""
        self.ticks = 0
        self._spent: dict[str, int] = {}  # the predictor's counters at the last decision
        self._day_cost: dict[str, int] = {}  # calls and tokens of the day so far
        self.schedule = LatestTick()
        self._day = 0
        self._day_ticks = 0
        self._started = None  # the lockstep tick (seq 0) the current day started at
        self._warned_at = -1e9  # when the last "behind the clock" warning was logged (wall)
        self._token = None  # the liveliness token while healthy
        self._ended: dict[str, TaskStatus] = {}  # task id -> its end, as the stream brought it
        self._ended_lock = threading.Lock()
        self._executor_api = None
        self._warned_task: str | None = None  # the task whose status question last failed
        self.predictor = self._make_predictor()
        if config.gate:
            self.predictor = GatedPredictor(self.predictor)

    def _make_predictor(self):
        if self.config.backend == "vlm":
            from pam.predictor.vlm import VlmPredictor
            from pam.vlm.chat import VlmConfig

            c = self.config
            return VlmPredictor(
                self.catalog,
                None,
                VlmConfig(
                    base_url=c.vlm_url,
                    model=c.vlm_model,
                    api_key=c.vlm_api_key,
                    deadline_s=c.vlm_deadline_s,
                ),
            )
        from pam.predictor.embedded import EmbeddedPredictor

        return EmbeddedPredictor(self.catalog, None)

    # --- memory ------------------------------------------------------------------------

    def _follow_memory(self) -> None:
        """Get the memory once, then every new version; reconnect when the service is down."""
        from pam.memory.client import RemoteMemoryStore

        key = MemoryKey(self.config.memory_user, self.config.memory_name)
        after = 0
        while not self.stop.is_set():
            store = RemoteMemoryStore(
                self.config.memory_addr, tls_ca=self.config.memory_tls_ca, timeout=5.0
            )
            try:
                for event in store.watch(key, after_version=after, stop=self.stop):
                    if isinstance(event, MemoryDeleted):
                        self.predictor.set_memory(None)
                        self.memory_version, after = "", 0
                        break
                    self.predictor.set_memory(event.memory)
                    after = event.info.version
                    self.memory_version = f"{key.user}/{key.name}@{after}"
                    print(f"predictor follows memory {self.memory_version}", flush=True)
            except NotFound:
                pass  # not written yet: zero-shot until the reflector writes one
            except StoreError as exc:
                log.warning("memory service: %s; retrying", exc)
            finally:
                store.close()
            self.stop.wait(1.0)

    # --- executor ----------------------------------------------------------------------

    def _executor(self):
        if not self.config.executor_addr:
            return None
        from pam.executor.client import RemoteExecutor

        return RemoteExecutor(self.config.executor_addr, self.catalog, timeout=5.0)

    def _follow_tasks(self, executor, loop: PredictorLoop) -> None:
        while not self.stop.is_set():
            try:
                stream = executor.watch()
                for status in stream:
                    if self.stop.is_set():
                        break
                    if status.phase.terminal:  # the next decision applies it
                        with self._ended_lock:
                            self._ended[status.task_id] = status
            except Exception as exc:  # the executor is down: retry, the loop backs off meanwhile
                log.warning("executor status stream: %s", exc)
            self.stop.wait(1.0)

    # --- bus -----------------------------------------------------------------------------

    def _on_event(self, msg: perception_pb2.SceneEvent) -> None:
        self.inputs.add_event(wire.event_from_pb(msg))

    def _publish(self, session, record: DecisionRecord) -> None:
        msg = decision_pb2.Decision(
            time=common_pb2.SimTime(day=self.clock.day, t_s=record.t),
            observation=record.observation,
            reasoning=record.reasoning,
            task_index=record.task_index,
            action=record.action,
            error=record.error or "",
            fsm_state=record.fsm_state or "",
            memory_version=self.memory_version,
            dispatched=record.dispatched,
            veto=record.veto or "",
            dropped_ticks=record.dropped_ticks,
            decided_at_s=self.clock.now(),
            **self._cost_since_last(),
        )
        publish(session, keys.DECISION.key(self.config.robot), msg)

    def _cost_since_last(self) -> dict[str, int]:
        """Model calls and tokens since the previous decision (the predictor's counters)."""
        p = self.predictor
        gated = model_calls(p)
        stats = getattr(p, "stats", None)
        now = {
            "model_calls": gated if gated is not None else self.ticks + 1,
            "prompt_tokens": getattr(stats, "prompt_tokens", 0) or 0,
            "completion_tokens": getattr(stats, "completion_tokens", 0) or 0,
        }
        cost = {k: v - self._spent.get(k, 0) for k, v in now.items()}
        self._spent = now
        for k, v in cost.items():
            self._day_cost[k] = self._day_cost.get(k, 0) + v
        return cost

    def run(self) -> int:
        c = self.config
        robot = c.robot
        executor = self._executor_api = self._executor()
        with open_session(c.zenoh) as session:
            subs = [
                subscribe(
                    session, keys.SCENE_EVENTS.key(robot), perception_pb2.SceneEvent, self._on_event
                ),
                subscribe(
                    session,
                    keys.SCENE_STATE.key(robot),
                    perception_pb2.SceneState,
                    lambda m: self.inputs.set_state(wire.state_from_pb(m)),
                ),
                subscribe(
                    session,
                    keys.CAMERA_FEED.key(robot),
                    perception_pb2.Frame,
                    lambda m: self.inputs.add_frame(m.time.t_s, m.data),
                ),
            ]
            loop = PredictorLoop(self.catalog, self.predictor, self.inputs, executor=executor,
                                 on_decision=lambda r: self._publish(session, r),
                                 start_lead_s=c.start_lead_s)  # fmt: skip
            threads = []
            if c.memory_addr:
                threads.append(
                    threading.Thread(target=self._follow_memory, daemon=True, name="memory")
                )
            if executor is not None:
                threads.append(
                    threading.Thread(
                        target=self._follow_tasks, args=(executor, loop), daemon=True, name="tasks"
                    )
                )
            for t in threads:
                t.start()
            # The clock's ticks come through the lockstep participant (as they are when free running).
            self.lockstep = Participant(session, robot, "predictor", self.clock, after=("camera",))
            self._token = declare_health(session, robot, "predictor")
            print(
                f"predictor service running for robot {robot!r} ({c.backend} backend)", flush=True
            )
            try:
                self._tick_loop(loop, session)
            finally:
                self.lockstep.close()
                if self._token is not None:
                    self._token.undeclare()
                for s in subs:
                    s.undeclare()
                if executor is not None:
                    executor.close()
        return 0

    def _tick_loop(self, loop: PredictorLoop, session) -> None:
        try:
            self._run_ticks(loop, session)
        finally:
            self._day_summary()

    def _run_ticks(self, loop: PredictorLoop, session) -> None:
        while not self.stop.is_set():
            if not self.clock.wait_synced(0.1):
                continue
            held = self.lockstep.pending()  # a lockstep tick to finish, or None
            day, now = self.clock.day, self.clock.now()
            if held is not None:
                day, now = held.now.day, held.now.t_s
            restart = held is not None and held.seq == 0 and held is not self._started
            if day != self._day or restart:  # a new day (or robot_sim played it again)
                self._started = held
                self._day_summary()
                self._day, self._day_ticks = day, 0
                self.schedule.start(now)
                self.predictor.reset()
                self.inputs.clear()
            due = self.schedule.due(now + TICK_EPS_S)
            if due is None:
                if held is not None:
                    self.lockstep.ack(held)  # every second due by this tick is decided
                self.lockstep.wait_pending(0.005)
                continue
            t, skipped = due
            self._apply_task_end(loop, t, lockstep=held is not None)
            if self.config.tick_delay_s:
                time.sleep(self.config.tick_delay_s)
            if skipped:
                self._behind(t, skipped)
            loop.tick(t, dropped_ticks=skipped)
            self.ticks += 1
            self._day_ticks += 1
            if self.config.max_ticks and self.ticks >= self.config.max_ticks:
                return
            failing = loop.consecutive_errors >= self.config.unhealthy_after
            if failing and self._token is not None:
                log.warning("backend failing: withdrawing the liveliness token")
                self._token.undeclare()
                self._token = None
            elif not failing and self._token is None:
                self._token = declare_health(session, self.config.robot, "predictor")

    def _apply_task_end(self, loop: PredictorLoop, t: float, *, lockstep: bool) -> None:
        """Before deciding ``t``: tell the loop that its running task ended, if it did (the
        stream's word, or in lockstep the executor's answer when the stream has none yet)."""
        task_id = loop.running_id
        with self._ended_lock:
            status = self._ended.pop(task_id, None) if task_id else None
            self._ended.clear()  # ends of tasks the loop no longer runs: nothing to apply
        if task_id and status is None and lockstep and self._executor_api is not None:
            try:
                asked = self._executor_api.status(task_id)
            except KeyError:  # a restarted executor: the task died with the old one
                loop.task_finished(task_id, "failed", "the executor no longer knows it", at=t)
                return
            except (ConnectionError, RuntimeError) as exc:
                if task_id != self._warned_task:  # once a task, not once a decision
                    self._warned_task = task_id
                    log.warning("executor status of %s: %s", task_id, exc)
            else:
                status = asked if asked.phase.terminal else None
        if status is not None:
            at = min(status.time, t)  # the robot's outcome is stamped when it happened
            loop.task_finished(task_id, str(status.phase), status.reason, at=at)

    def _behind(self, t: float, skipped: int) -> None:
        """Count skipped ticks; say so at most every 10 s (wall), with the day's total."""
        wall = time.monotonic()
        if wall - self._warned_at >= 10.0:
            self._warned_at = wall
            log.warning(
                "day %d: the backend is slower than the clock: skipped %d stale tick(s) to "
                "decide t=%g (%d skipped today)",
                self._day,
                skipped,
                t,
                self.schedule.dropped,
            )

    def _day_summary(self) -> None:
        if self._day and self._day_ticks:
            cost = self._day_cost
            print(
                f"predictor day {self._day}: {self._day_ticks} decisions, "
                f"{self.schedule.dropped} stale ticks skipped, {cost.get('model_calls', 0)} "
                f"model calls, {cost.get('prompt_tokens', 0)} prompt + "
                f"{cost.get('completion_tokens', 0)} completion tokens",
                flush=True,
            )
            self._day_ticks, self._day_cost = 0, {}
