"""Task status records: what the executor says about a dispatched task, and when.

A task moves ``accepted -> running -> succeeded | failed | cancelled``; a dispatch that is
never started is ``refused``. Each change is one :class:`TaskStatus`, the domain twin of
``pam.v1.TaskStatus`` (``pam.executor.wire`` converts between them).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace


class Phase(enum.StrEnum):
    """Where a task is in its life; the names match ``pam.v1.TaskPhase``."""

    ACCEPTED = "accepted"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"
    REFUSED = "refused"

    @property
    def terminal(self) -> bool:
        """Whether no further change follows this phase."""
        return self in _TERMINAL


_TERMINAL = frozenset({Phase.SUCCEEDED, Phase.FAILED, Phase.CANCELLED, Phase.REFUSED})


class Refusal(enum.StrEnum):
    """Why a dispatch was refused: the first word of the status ``reason``.

    Callers may branch on ``status.refusal``; the rest of the reason is for people.
    """

    UNKNOWN_ACTION = "unknown action"  # not in the catalogue
    INDEX_MISMATCH = "index mismatch"  # task_index names another task than the action
    UNKNOWN_OBJECT = "unknown object"  # the world has no such object
    UNKNOWN_DESTINATION = "unknown destination"  # the world has no such region
    OBJECT_UNAVAILABLE = "object unavailable"  # gone, or already in the gripper
    PERSON_HOLDS = "person holds the object"  # held or touched by the person
    SATISFIED = "already satisfied"  # the object is already at its destination
    BUSY = "busy"  # another task is running
    POLICY = "policy error"  # the policy could not be built for this task
    CLOSED = "closed"  # the executor is shutting down


@dataclass(frozen=True)
class TaskStatus:
    """One status of one task.

    ``task_id`` is the executor's id (``request_id`` when the caller gave one);
    ``task_index`` is the catalogue index (-1 when the action is unknown); ``time`` is the
    executor's clock in seconds (simulated time in simulation); ``progress`` is 0..1, the
    policy's own estimate; ``reason`` says why it was refused or failed, else it is empty.
    """

    task_id: str
    action: str
    phase: Phase
    task_index: int = -1
    reason: str = ""
    time: float = 0.0
    progress: float = 0.0

    @property
    def refusal(self) -> Refusal | None:
        """The refusal kind when ``phase`` is REFUSED, else ``None``."""
        if self.phase is not Phase.REFUSED:
            return None
        for kind in Refusal:
            if self.reason.startswith(kind.value):
                return kind
        return None

    def advance(
        self, phase: Phase, *, time: float, reason: str = "", progress: float | None = None
    ) -> TaskStatus:
        """The next status of the same task."""
        return replace(
            self,
            phase=phase,
            time=time,
            reason=reason,
            progress=self.progress if progress is None else progress,
        )


def refused(
    task_id: str,
    action: str,
    kind: Refusal,
    detail: str = "",
    *,
    task_index: int = -1,
    time: float = 0.0,
) -> TaskStatus:
    """A REFUSED status whose reason starts with ``kind`` ("busy: T1 is running")."""
    reason = f"{kind.value}: {detail}" if detail else kind.value
    return TaskStatus(task_id, action, Phase.REFUSED, task_index, reason, time)
