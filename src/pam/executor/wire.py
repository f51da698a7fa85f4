"""Conversions between the executor's domain records and ``pam.v1`` executor messages."""

from __future__ import annotations

from pam.executor.status import Phase, TaskStatus
from pam.v1 import common_pb2, executor_pb2

_TO_PB = {
    Phase.ACCEPTED: executor_pb2.TASK_PHASE_ACCEPTED,
    Phase.RUNNING: executor_pb2.TASK_PHASE_RUNNING,
    Phase.SUCCEEDED: executor_pb2.TASK_PHASE_SUCCEEDED,
    Phase.FAILED: executor_pb2.TASK_PHASE_FAILED,
    Phase.CANCELLED: executor_pb2.TASK_PHASE_CANCELLED,
    Phase.REFUSED: executor_pb2.TASK_PHASE_REFUSED,
}
_FROM_PB = {v: k for k, v in _TO_PB.items()}


def status_to_pb(status: TaskStatus, day: int = 0) -> executor_pb2.TaskStatus:
    """A domain status as a ``pam.v1.TaskStatus`` (``day`` fills ``time.day``; 0 = none).

    The catalogue index travels nowhere in ``TaskStatus``; the client recovers it from the
    action string with its own catalogue if it needs it.
    """
    return executor_pb2.TaskStatus(
        task_id=status.task_id,
        action=status.action,
        phase=_TO_PB[status.phase],
        reason=status.reason,
        time=common_pb2.SimTime(day=day, t_s=status.time),
        progress=status.progress,
    )


def status_from_pb(msg: executor_pb2.TaskStatus, task_index: int = -1) -> TaskStatus:
    """A ``pam.v1.TaskStatus`` as a domain status; ValueError for an unspecified phase."""
    if msg.phase not in _FROM_PB:
        raise ValueError(f"task {msg.task_id!r}: phase {msg.phase} is not a known TaskPhase")
    return TaskStatus(
        task_id=msg.task_id,
        action=msg.action,
        phase=_FROM_PB[msg.phase],
        task_index=task_index,
        reason=msg.reason,
        time=msg.time.t_s,
        progress=msg.progress,
    )
