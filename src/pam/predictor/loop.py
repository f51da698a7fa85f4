"""System 2 at run time: the 1 Hz loop that turns what arrived on the bus into decisions.

``TickInputs`` (``pam.predictor.window``) buffers what perception publishes (scene events,
the 1 fps feed, the tracker's scene state) in simulated time; ``PredictorLoop.tick(t)``
takes the window of the tick through the one decision step (``pam.predictor.step``) and,
when the hard rules allow it, dispatches the task to System 1. The service (``pam serve
predictor``) feeds it from Zenoh; tests feed it by hand.

An executor that is down makes dispatch fail visibly (the decision says so) and the loop
backs off instead of piling tasks up; a task is never dispatched again while it runs.

``LatestTick`` says which tick to decide next on a running clock: the newest one due. A
backend slower than the clock (a VLM server taking 1 s per answer at rate 2) would
otherwise fall behind for good, deciding ever staler windows whose frames have left the
buffer; the skipped ticks are counted and carried by the next decision.
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from pam.memory.catalog import NO_ACT, TaskCatalog
from pam.perception import RobotOutcome
from pam.predictor.prediction import TaskPredictor
from pam.predictor.safety import SafetyFilter
from pam.predictor.step import Decision, decide
from pam.predictor.window import TickInputs


class Dispatcher(Protocol):
    """The part of System 1 the loop needs (``pam.executor`` Executor or RemoteExecutor)."""

    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ): ...


@dataclass(frozen=True)
class DecisionRecord:
    """What one tick decided (the fields of pam.v1.Decision)."""

    t: float
    task_index: int
    action: str
    observation: str
    reasoning: str
    error: str | None
    fsm_state: str | None
    dispatched: bool
    veto: str | None
    dropped_ticks: int = 0  # stale ticks skipped just before this one (a slow backend)


class LatestTick:
    """The tick to decide next: the newest one due on a ``period_s`` grid, never a stale one.

    ``start(now)`` begins a day's grid at the whole period before ``now``; ``due(now)``
    returns ``(t, skipped)`` once ``now`` reached the next tick (``t`` the newest due tick,
    ``skipped`` how many older due ticks it jumps over), else None. One caller deciding one
    tick at a time keeps one request in flight.
    """

    def __init__(self, period_s: float = 1.0) -> None:
        if period_s <= 0:
            raise ValueError(f"period_s must be positive, got {period_s}")
        self.period_s = period_s
        self.next_t: float | None = None
        self.dropped = 0  # skipped since start() (the day's)

    def start(self, now: float) -> None:
        self.next_t = math.floor(now / self.period_s) * self.period_s
        self.dropped = 0

    def due(self, now: float) -> tuple[float, int] | None:
        if self.next_t is None or now < self.next_t:
            return None
        skipped = math.floor((now - self.next_t) / self.period_s + 1e-9)
        t = self.next_t + skipped * self.period_s
        self.next_t = t + self.period_s
        self.dropped += skipped
        return t, skipped


class PredictorLoop:
    """One decision per tick; dispatches through ``executor`` when the safety rules allow."""

    def __init__(
        self,
        catalog: TaskCatalog,
        predictor: TaskPredictor,
        inputs: TickInputs,
        *,
        executor: Dispatcher | None = None,
        on_decision: Callable[[DecisionRecord], None] | None = None,
        backoff_ticks: int = 5,
        start_lead_s: float = 0.0,
    ) -> None:
        self.catalog = catalog
        self.predictor = predictor
        self.inputs = inputs
        self.safety = SafetyFilter(catalog)
        self.executor = executor
        self.on_decision = on_decision
        self.backoff_ticks = backoff_ticks
        # s from dispatch until the robot has the object in hand: a task that the person
        # usually does themselves sooner than that is not started (``decide``). 0: every
        # task is started.
        if start_lead_s < 0:
            raise ValueError(f"start_lead_s must not be negative, got {start_lead_s}")
        self.start_lead_s = start_lead_s
        self._running: int | None = None
        self._running_id: str | None = None
        self._backoff = 0
        self._now = 0.0
        self.dispatch_failures = 0
        self.consecutive_errors = 0
        self.last_decision: Decision | None = None  # the latest tick's, for the evaluation

    @property
    def running_task(self) -> int | None:
        """The catalogue index of the task System 1 is carrying out, or None."""
        return self._running

    @property
    def running_id(self) -> str | None:
        """The executor's id of that task, or None."""
        return self._running_id

    def task_finished(
        self, task_id: str, phase: str = "succeeded", reason: str = "", at: float | None = None
    ) -> None:
        """Call when the executor reports a terminal status (from its watch stream); the
        outcome joins the robot's own record that the next windows carry, stamped ``at``
        (simulated s; the latest decision's time when None)."""
        if task_id != self._running_id:
            return
        index = self._running
        self._running = self._running_id = None
        if index is not None:
            outcome = phase if phase in ("succeeded", "failed", "refused") else "failed"
            action = self.catalog[index].action
            when = self._now if at is None else at
            self.inputs.add_outcome(RobotOutcome(when, index, action, outcome, reason))

    def tick(self, t: float, *, dropped_ticks: int = 0) -> DecisionRecord:
        """Decide the window ending at ``t``; ``dropped_ticks`` (the stale ticks the caller
        skipped to get here) goes into the record."""
        self._now = t
        decision = decide(
            self.predictor,
            self.safety,
            self.inputs.window(t),
            running_task=self._running,
            start_lead_s=self.start_lead_s,
        )
        self.last_decision = decision
        p = decision.prediction
        self.consecutive_errors = self.consecutive_errors + 1 if p.error else 0
        index = decision.chosen if decision.dispatch else p.task_index
        ok = 0 <= index < len(self.catalog)
        action = self.catalog[index].action if ok else ""
        dispatched, veto, error = False, decision.veto, p.error
        if decision.dispatch and self.executor is not None:
            if self._backoff > 0:
                self._backoff -= 1
                veto = "the executor was unreachable; backing off"
            else:
                dispatched, error = self._dispatch(index, action, p.reasoning, error)
        record = DecisionRecord(
            t=t,
            task_index=index if ok else NO_ACT,
            action=action,
            observation=p.observation,
            reasoning=p.reasoning,
            error=error,
            fsm_state=decision.fsm_state,
            dispatched=dispatched,
            veto=veto,
            dropped_ticks=dropped_ticks,
        )
        if self.on_decision:
            self.on_decision(record)
        return record

    def _dispatch(
        self, index: int, action: str, reason: str, error: str | None
    ) -> tuple[bool, str | None]:
        request_id = uuid.uuid4().hex[:12]
        try:
            status = self.executor.dispatch(action, index, request_id, reason)
        except Exception as exc:  # any transport failure: visible, and no pile-up
            self.dispatch_failures += 1
            self._backoff = self.backoff_ticks
            return False, f"dispatch_failed: {exc}"
        phase = str(getattr(status, "phase", ""))
        if phase in ("accepted", "running"):
            self._running, self._running_id = index, status.task_id
            self.inputs.add_outcome(RobotOutcome(self._now, index, action, "accepted"))
            return True, error
        reason = str(getattr(status, "reason", phase))
        self.inputs.add_outcome(RobotOutcome(self._now, index, action, "refused", reason))
        return False, f"refused: {reason}" if error is None else error
