"""The executor's programming contract and the policy factory type.

:class:`TaskExecutor` is implemented by the local :class:`pam.executor.executor.Executor`
and by the gRPC client :class:`pam.executor.client.RemoteExecutor`, so callers (the
predictor, the trials runner, tests) never know which one they hold. A
:data:`PolicyFactory` makes the policy for one accepted task.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from pam.executor.status import TaskStatus
from pam.executor.watch import StatusStream
from pam.robot.policy import Policy
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, SkillConfig

# Called once per accepted task with the object, its size, the free spot of the destination
# and the canonical task string; returns the policy that runs it (reset by the runtime).
PolicyFactory = Callable[[PickPlaceTask], Policy]


class TaskExecutor(Protocol):
    """Carries out catalogue tasks one at a time (local object or gRPC client)."""

    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ) -> TaskStatus:
        """Start ``action`` (a catalogue task string). Answers at once: ACCEPTED, or REFUSED
        with the reason. Repeating the ``request_id`` of an accepted task returns that task's
        latest status; a refused one is checked afresh."""
        ...

    def cancel(self, task_id: str) -> TaskStatus:
        """Stop a task: the arm holds where it is. Returns the task's status afterwards
        (CANCELLED, or the terminal status it already had). KeyError for an unknown id."""
        ...

    def watch(self) -> StatusStream:
        """Every status change of every task from now on, until closed."""
        ...

    def status(self, task_id: str) -> TaskStatus:
        """The latest status of ``task_id`` (KeyError when unknown): what the watch stream
        last carried, without waiting for it to arrive."""
        ...


def skill_factory(config: SkillConfig | None = None) -> PolicyFactory:
    """The embedded policy: a :class:`PickPlaceSkill` per task."""
    return lambda task: PickPlaceSkill(task, config or SkillConfig())
