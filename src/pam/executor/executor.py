"""The executor: System 1's task dispatch, independent of transport.

:class:`TaskExecutor` is the programming contract (the gRPC client in
:mod:`pam.executor.client` implements it too). :class:`Executor` checks a dispatched
action against the catalogue and the :class:`~pam.executor.world.World`, refuses it with
a reason or accepts it, and runs it on its own worker thread: a policy from the factory is
driven by the :class:`~pam.executor.runtime.ArmRuntime` at 20 Hz until it ends, the task
is cancelled, or it times out. Success is judged from the world, not from the policy: the
object at its destination and nothing else moved (but what the person handled meanwhile).
"""

from __future__ import annotations

import difflib
import logging
import queue
import threading
import uuid
from dataclasses import dataclass, field

import numpy as np

from pam.executor.interface import PolicyFactory, TaskExecutor, skill_factory
from pam.executor.runtime import ArmRuntime
from pam.executor.status import Phase, Refusal, TaskStatus, refused
from pam.executor.watch import StatusStream, Subscription
from pam.executor.world import DESTINATION_PLACE, World, resolve_object
from pam.memory.catalog import TaskCatalog
from pam.robot.policy import Outcome, Policy
from pam.robot.skill import PickPlaceTask, WithdrawSkill

log = logging.getLogger(__name__)
__all__ = ["Executor", "ExecutorConfig", "PolicyFactory", "TaskExecutor", "skill_factory"]

SETTLE_TICKS = 10  # 0.5 s at 20 Hz
# m: another object whose place changed during a task was disturbed only if it also moved
# this far (a tracker's pose noise is a few mm; a knocked object moves centimetres)
DISTURB_DISTANCE = 0.02
WITHDRAW_S = 8.0  # s of runtime clock the withdraw may take (about 3 s from anywhere)
# The skill's phases after it let go of the object at its destination: the person taking it
# then ends the task as handed over (a success), not as taken from the robot.
_LET_GO = ("release", "retreat")
# Rough share of the skill's time spent before each phase ends, for ``progress``.
_SKILL_PROGRESS = {
    "approach": 0.05, "descend": 0.15, "close": 0.3, "lift": 0.4,
    "carry": 0.55, "lower": 0.7, "release": 0.85, "retreat": 0.95,
}  # fmt: skip


@dataclass(frozen=True)
class ExecutorConfig:
    """How long tasks may run and how cancel waits."""

    max_task_time: float = 40.0  # s of runtime clock per task (the skill needs 10-20 s)
    cancel_timeout_s: float = 10.0  # wall s a cancel waits for the worker to stop the arm
    # End a task as soon as the world reports the object released at its destination (the
    # skill in its release or retreat phase), the arm holding there: a live person who was
    # waiting for it may take it at once, before the skill's own end.
    success_on_release: bool = False
    # A task for the object the gripper already holds (a task that failed mid-carry left
    # it there) carries it on from the grasp (``PickPlaceTask.held``: the skill plans it);
    # off, such a task is refused as "object unavailable" (a policy that cannot resume).
    resume_held: bool = False
    # After a task that failed or was cancelled with nothing in the gripper, the arm goes
    # back to its home pose (:class:`pam.robot.skill.WithdrawSkill`) before the next task:
    # out of the person's way, and the next task planned from the home posture.
    withdraw: bool = True

    def __post_init__(self) -> None:
        if self.max_task_time <= 0:
            raise ValueError(f"max_task_time must be positive, got {self.max_task_time}")
        if self.cancel_timeout_s <= 0:
            raise ValueError(f"cancel_timeout_s must be positive, got {self.cancel_timeout_s}")


@dataclass
class _Job:
    status: TaskStatus
    policy: Policy
    object_name: str
    place: str  # where the object must end up
    cancel: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)


class Executor:
    """The local :class:`TaskExecutor` over a world, an arm runtime and a policy factory."""

    def __init__(
        self,
        catalog: TaskCatalog,
        world: World,
        runtime: ArmRuntime,
        policy_factory: PolicyFactory,
        config: ExecutorConfig | None = None,
    ) -> None:
        self.catalog, self.world, self.runtime = catalog, world, runtime
        self.policy_factory = policy_factory
        self.config = config or ExecutorConfig()
        self._lock = threading.Lock()
        self._tasks: dict[str, TaskStatus] = {}
        self._jobs: dict[str, _Job] = {}
        self._current: _Job | None = None
        self._subscriptions: set[Subscription] = set()
        self._closed = False
        self._queue: queue.Queue[_Job | None] = queue.Queue()
        self._worker = threading.Thread(target=self._work, name="executor", daemon=True)
        self._worker.start()

    # --- TaskExecutor ---------------------------------------------------------------------
    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ) -> TaskStatus:
        with self._lock:
            if request_id and request_id in self._jobs:  # a retry of an accepted task
                return self._tasks[request_id]
            task_id = request_id or uuid.uuid4().hex[:12]
            status = self._check(task_id, action, task_index)
            if isinstance(status, _Job):
                self._current = status
                self._jobs[task_id] = status
                status = status.status
            self._publish(status)
        if status.phase is Phase.ACCEPTED:
            log.info("accepted %s %r (%s)", task_id, status.action, reason)
            self._queue.put(self._jobs[task_id])
        return status

    def cancel(self, task_id: str) -> TaskStatus:
        with self._lock:
            if task_id not in self._tasks:
                raise KeyError(f"no task {task_id!r}")
            job = self._jobs.get(task_id)
        if job is not None and not job.done.is_set():
            job.cancel.set()
            job.done.wait(self.config.cancel_timeout_s)
        with self._lock:
            return self._tasks[task_id]

    def watch(self) -> StatusStream:
        sub = Subscription(self._forget)
        with self._lock:
            closed = self._closed
            if not closed:
                self._subscriptions.add(sub)
        if closed:
            sub.close()
        return sub

    # --- local extras ---------------------------------------------------------------------
    @property
    def idle(self) -> bool:
        """No task accepted and unfinished (a lockstep participant is done when idle)."""
        with self._lock:
            return self._current is None

    def status(self, task_id: str) -> TaskStatus:
        """The latest status of ``task_id`` (KeyError when unknown)."""
        with self._lock:
            return self._tasks[task_id]

    def wait(self, task_id: str, timeout: float | None = None) -> TaskStatus:
        """Block until ``task_id`` is terminal (or ``timeout`` wall s pass); its status."""
        with self._lock:
            job = self._jobs.get(task_id)
        if job is not None:
            job.done.wait(timeout)
        return self.status(task_id)

    def close(self) -> None:
        """Cancel the running task, stop the worker and end every watch stream."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            job = self._current
        if job is not None:
            job.cancel.set()
        self._queue.put(None)
        self._worker.join(self.config.cancel_timeout_s)
        with self._lock:
            subs, self._subscriptions = self._subscriptions, set()
        for sub in subs:
            sub.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- checks (under the lock, with no task running) --------------------------------------
    def _check(self, task_id: str, action: str, task_index: int) -> TaskStatus | _Job:
        now = self.runtime.time

        def refuse(kind: Refusal, detail: str = "", index: int = -1) -> TaskStatus:
            return refused(task_id, action, kind, detail, task_index=index, time=now)

        if self._closed:
            return refuse(Refusal.CLOSED)
        index = self.catalog.index_of(action)
        if index is None:
            close = difflib.get_close_matches(action, self.catalog.actions, n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            return refuse(
                Refusal.UNKNOWN_ACTION,
                f"{action!r} is not in catalogue {self.catalog.name!r}{hint}",
            )
        task = self.catalog[index]
        if task_index >= 0 and task_index != index:
            named = self.catalog[task_index].id if task_index < len(self.catalog) else "no task"
            return refuse(
                Refusal.INDEX_MISMATCH,
                f"task_index {task_index} is {named}, but {action!r} is {task.id}",
                index,
            )
        if self._current is not None:
            cur = self._current.status
            return refuse(
                Refusal.BUSY, f"task {cur.task_id} ({cur.action!r}) is {cur.phase.value}", index
            )
        name = resolve_object(task, self.world.object_names())
        if name is None:
            return refuse(
                Refusal.UNKNOWN_OBJECT,
                f"no {task.object!r} in the world (objects: {', '.join(self.world.object_names())})",
                index,
            )
        region = self.world.destination(task.location, name)
        if region is None:
            return refuse(
                Refusal.UNKNOWN_DESTINATION, f"the world has no place {task.location!r}", index
            )
        place, goal = self.world.place_of(name), DESTINATION_PLACE[task.location]
        if place == "hand" or name in self.world.person_contacts():
            return refuse(
                Refusal.PERSON_HOLDS, f"the person is holding or touching the {name}", index
            )
        if place == "gone" or (place == "gripper" and not self.config.resume_held):
            return refuse(Refusal.OBJECT_UNAVAILABLE, f"the {name} is {place}", index)
        # A task that failed holding something (an e-stop mid-carry, the executor killed)
        # left it in the gripper: the next task would open the fingers over whatever is
        # below; a task for that very object carries it on from the grasp.
        held = self._in_gripper()
        if held is not None and held != name:
            return refuse(Refusal.BUSY, f"the gripper still holds the {held}", index)
        if place == goal:
            return refuse(Refusal.SATISFIED, f"the {name} is already {task.location}", index)
        spec = PickPlaceTask(
            name, self.world.half_extents(name), region, task.action, held=held == name
        )
        try:
            policy = self.policy_factory(spec)
        except (ValueError, RuntimeError) as exc:
            return refuse(Refusal.POLICY, str(exc), index)
        status = TaskStatus(task_id, task.action, Phase.ACCEPTED, index, time=now)
        return _Job(status, policy, name, goal)

    # --- the worker -------------------------------------------------------------------------
    def _work(self) -> None:
        while (job := self._queue.get()) is not None:
            try:
                final = self._run(job)
            except Exception as exc:  # a bug in a policy or the runtime must not kill the worker
                log.exception("task %s crashed", job.status.task_id)
                final = (Phase.FAILED, f"internal error: {type(exc).__name__}: {exc}")
            with self._lock:
                self._publish(
                    job.status.advance(
                        final[0],
                        time=self.runtime.time,
                        reason=final[1],
                        progress=1.0 if final[0] is Phase.SUCCEEDED else None,
                    )
                )
                self._current = None
            if final[0] in (Phase.FAILED, Phase.CANCELLED) and self.config.withdraw:
                self._withdraw(job.status.task_id)
            release = getattr(self.runtime, "release", None)  # the bus arm's, in lockstep
            if release is not None and self._queue.empty():
                release()  # no task next: the arm's states are answered idle again
            job.done.set()

    def _withdraw(self, task_id: str) -> None:
        """Back to the home pose after an unfinished task, if the gripper holds nothing."""
        if self._in_gripper() is not None:
            return
        policy = WithdrawSkill()
        try:
            self.runtime.start(policy)
            t0, outcome = self.runtime.time, None
            while outcome is None and self.runtime.time - t0 < WITHDRAW_S:
                outcome = self.runtime.tick(policy, "")
            if outcome is None:
                self.runtime.hold()
        except Exception:  # the arm stays where it is; the next task plans from there
            log.exception("executor: the withdraw after task %s crashed", task_id)
            return
        if outcome is None or not outcome.success:
            why = outcome.reason if outcome is not None else f"not home after {WITHDRAW_S:g} s"
            log.warning("executor: withdraw after task %s: %s", task_id, why)

    def _in_gripper(self) -> str | None:
        """The object the gripper holds, if any."""
        names = self.world.object_names()
        return next((n for n in names if self.world.place_of(n) == "gripper"), None)

    def _run(self, job: _Job) -> tuple[Phase, str]:
        if job.cancel.is_set():
            return Phase.CANCELLED, ""
        self._update(job, Phase.RUNNING, 0.0)
        before = {
            n: (self.world.place_of(n), self._position(n))
            for n in self.world.object_names()
            if n != job.object_name
        }
        policy, text = job.policy, job.status.action
        self.runtime.start(policy)
        t0, last_phase, settled = self.runtime.time, None, 0
        # A policy that cannot tell when it is done (``stops_itself`` False: a learned one)
        # is stopped once the object has rested at its destination for SETTLE_TICKS ticks.
        judge_placement = not getattr(policy, "stops_itself", True)
        while True:
            if job.cancel.is_set():
                self.runtime.hold()
                return Phase.CANCELLED, ""
            outcome = self.runtime.tick(policy, text)
            # What the person handles meanwhile moves by their hand, not the robot's.
            for name in self.world.person_contacts():
                before.pop(name, None)
            phase = getattr(policy, "phase", None)
            if phase != last_phase and phase in _SKILL_PROGRESS:
                self._update(job, Phase.RUNNING, _SKILL_PROGRESS[phase])
            last_phase = phase
            if judge_placement and outcome is None:
                settled = settled + 1 if self._placed(job) else 0
                if settled >= SETTLE_TICKS:
                    self.runtime.hold()  # the policy would go on: stop the arm there
                    outcome = Outcome(True, "", self.runtime.time - t0)
            if outcome is not None:
                return self._judge(job, outcome, before)
            released = phase in _LET_GO and self.config.success_on_release
            if outcome is None and released and self._placed(job):
                self.runtime.hold()
                return self._judge(job, Outcome(True, "", self.runtime.time - t0), before)
            if job.object_name in self.world.person_contacts():
                self.runtime.hold()
                if phase in _LET_GO:  # let go at its destination, then taken: handed over
                    outcome = Outcome(True, "", self.runtime.time - t0)
                    return self._judge(job, outcome, before, handed_over=True)
                where = self.world.place_of(job.object_name)
                return (
                    Phase.FAILED,
                    f"the person took or touched the {job.object_name} (phase {phase}, "
                    f"the {job.object_name} at {where!r})",
                )
            if self.runtime.time - t0 > self.config.max_task_time:
                self.runtime.hold()
                return Phase.FAILED, f"timeout after {self.config.max_task_time:g} s"

    def _placed(self, job: _Job) -> bool:
        return self.world.place_of(job.object_name) == job.place

    def _position(self, name: str) -> np.ndarray | None:
        try:
            return np.asarray(self.world.pose_of(name), dtype=float)[:3]
        except (KeyError, ValueError):
            return None

    def _disturbed(self, name: str, place: str, position: np.ndarray | None) -> bool:
        """``name`` left ``place`` and moved: a place label that changed while the object
        stayed where it was is the tracker's noise (measured: a notebook reported in storage
        for 1.1 s, 0 mm from where it lay, failed a task that never came near it)."""
        if self.world.place_of(name) == place:
            return False
        now = self._position(name)
        return (
            now is None
            or position is None
            or bool(np.linalg.norm(now - position) > DISTURB_DISTANCE)
        )

    def _judge(
        self,
        job: _Job,
        outcome: Outcome,
        before: dict[str, tuple[str, np.ndarray | None]],
        handed_over: bool = False,
    ) -> tuple[Phase, str]:
        """A policy's end as the task's: it succeeded if the object is at its place (or the
        person took it from there, ``handed_over``) and nothing else was disturbed."""
        if not outcome.success:
            return Phase.FAILED, outcome.reason
        place = self.world.place_of(job.object_name)
        if place != job.place and not handed_over:
            return Phase.FAILED, f"the {job.object_name} ended at {place!r}, not {job.place!r}"
        moved = [
            f"{n} {p} -> {self.world.place_of(n)}"
            for n, (p, position) in before.items()
            if self._disturbed(n, p, position)
        ]
        if moved:
            return Phase.FAILED, f"disturbed other objects: {', '.join(moved)}"
        return Phase.SUCCEEDED, ""

    def _update(self, job: _Job, phase: Phase, progress: float) -> None:
        with self._lock:
            job.status = job.status.advance(phase, time=self.runtime.time, progress=progress)
            self._publish(job.status)

    def _publish(self, status: TaskStatus) -> None:
        """Record and broadcast ``status`` (call with the lock held)."""
        self._tasks[status.task_id] = status
        job = self._jobs.get(status.task_id)
        if job is not None:
            job.status = status
        for sub in self._subscriptions:
            sub.put(status)

    def _forget(self, sub: Subscription) -> None:
        with self._lock:
            self._subscriptions.discard(sub)
