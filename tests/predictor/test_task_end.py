"""The predictor service learns that its task ended at a decision, never in between.

The executor's status stream fills a mailbox that the next decision empties; in lockstep a
decision whose task has no end in the mailbox asks the executor (``GetTask``), whose answer
is complete at a lockstep tick. Either way the robot's outcome is stamped when it happened,
so a stream that arrives late or early changes nothing the next window holds.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace

from pam_predictor_service.config import PredictorServiceConfig
from pam_predictor_service.service import PredictorService

from pam.executor.status import Phase, TaskStatus
from pam.perception import SceneEvent
from tests.predictor.test_loop import MILK, FakeExecutor, make_loop, state


@dataclass
class Asked:
    """The executor's GetTask: the latest status of each task, and the calls made."""

    table: dict[str, TaskStatus]
    calls: int = 0

    def status(self, task_id: str) -> TaskStatus:
        self.calls += 1
        return self.table[task_id]


def _running_loop():
    ex = FakeExecutor()
    loop, inputs, _ = make_loop(ex)
    inputs.set_state(state())
    inputs.add_event(
        SceneEvent(t=10.0, caption="Person starts pouring cereal into the bowl", actor="person")
    )
    assert loop.tick(10.0).dispatched
    return loop, inputs, loop.running_id


def _service(asked: Asked) -> PredictorService:
    svc = PredictorService(PredictorServiceConfig(), threading.Event())
    svc._executor_api = asked
    return svc


def test_lockstep_asks_the_executor_when_the_stream_has_not_brought_the_end():
    loop, inputs, task = _running_loop()
    running = TaskStatus(task, MILK, Phase.RUNNING, task_index=1, time=12.0)
    asked = Asked({task: running})
    svc = _service(asked)
    svc._apply_task_end(loop, 13.0, lockstep=True)
    assert loop.running_id == task and asked.calls == 1  # still running: nothing changes
    asked.table[task] = replace(running, phase=Phase.SUCCEEDED, time=13.45)
    svc._apply_task_end(loop, 14.0, lockstep=True)
    assert loop.running_id is None and asked.calls == 2
    outcomes = [(r.t, r.outcome) for r in inputs.window(14.0).robot]
    assert outcomes == [(10.0, "accepted"), (13.45, "succeeded")]


def test_the_streams_end_is_applied_at_the_next_decision_with_its_own_time():
    loop, inputs, task = _running_loop()
    asked = Asked({})
    svc = _service(asked)
    svc._apply_task_end(loop, 11.0, lockstep=False)  # free running: no question asked
    assert loop.running_id == task and asked.calls == 0
    failed = TaskStatus(task, MILK, Phase.FAILED, task_index=1, reason="dropped", time=11.3)
    svc._ended[task] = failed  # what the stream thread does
    assert loop.running_id == task  # nothing changes between decisions
    svc._apply_task_end(loop, 12.0, lockstep=True)  # in the mailbox: not asked either
    assert loop.running_id is None and asked.calls == 0 and svc._ended == {}
    outcomes = [(r.t, r.outcome, r.reason) for r in inputs.window(12.0).robot]
    assert outcomes == [(10.0, "accepted", ""), (11.3, "failed", "dropped")]


def test_an_end_stamped_after_the_decision_counts_at_the_decision():
    loop, inputs, task = _running_loop()
    svc = _service(Asked({}))
    # Free running, the executor's clock can be ahead of the decision being made.
    svc._ended[task] = TaskStatus(task, MILK, Phase.SUCCEEDED, task_index=1, time=12.7)
    svc._apply_task_end(loop, 12.0, lockstep=False)
    assert [(r.t, r.outcome) for r in inputs.window(12.0).robot][-1] == (12.0, "succeeded")


def test_a_task_the_executor_no_longer_knows_ended_in_failure():
    """A restarted executor has no record of the task: asking says so (NOT_FOUND), and the
    task counts as failed rather than running forever."""
    loop, inputs, task = _running_loop()
    svc = _service(Asked({}))
    svc._apply_task_end(loop, 15.0, lockstep=True)
    assert loop.running_id is None
    last = inputs.window(15.0).robot[-1]
    assert (last.t, last.outcome, last.reason) == (
        15.0,
        "failed",
        "the executor no longer knows it",
    )
