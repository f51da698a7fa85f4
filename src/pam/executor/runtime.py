"""How the executor drives an arm: the :class:`ArmRuntime` interface and the in-process loop.

The executor calls :meth:`ArmRuntime.start` once per task, then :meth:`ArmRuntime.tick`
once per 20 Hz control period until the policy reports an outcome, and :meth:`hold` to
stop the arm where it is (on cancel). :class:`SceneLoop` implements it over
:class:`pam.robot.rollout.ArmLoop` (the OSC and MuJoCo in this process) and adds the
camera views to the observation for policies that look.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from pam.executor.camera import CameraRig
from pam.robot.policy import Action, Observation, Outcome, Policy
from pam.robot.rollout import ArmLoop

StepHook = Callable[[Observation, Action], None]


class ArmRuntime(Protocol):
    """An arm the executor can run a policy on, one control tick at a time."""

    @property
    def time(self) -> float:
        """The runtime's clock (s; simulated time in simulation)."""
        ...

    def start(self, policy: Policy) -> None:
        """Reset ``policy`` before its episode."""
        ...

    def tick(self, policy: Policy, task: str) -> Outcome | None:
        """Observe, act, command the arm, advance one control period. Returns the outcome
        when the episode ended in this tick (policy done, command refused, reflex), else None."""
        ...

    def hold(self) -> None:
        """Stop the arm at its current pose (gripper unchanged)."""
        ...


def wanted_views(policy: Policy) -> tuple[str, ...]:
    """The camera views a policy reads: its ``views`` attribute, else none (the skill)."""
    return tuple(getattr(policy, "views", ()) or ())


@dataclass
class _Tap:
    """A policy wrapper that reports each (observation, action) pair to ``hook``."""

    policy: Policy
    hook: StepHook

    @property
    def outcome(self) -> Outcome | None:
        return self.policy.outcome

    def reset(self) -> None:
        self.policy.reset()

    def act(self, observation: Observation) -> Action:
        action = self.policy.act(observation)
        self.hook(observation, action)
        return action


@dataclass
class SceneLoop(ArmLoop):
    """:class:`ArmLoop` with camera views in the observation and an optional step hook.

    ``views`` (set by :meth:`start` from the policy) are rendered by ``cameras`` every tick;
    ``on_step`` (the demonstration recorder) sees every observation and the action taken.
    """

    cameras: CameraRig | None = None
    views: tuple[str, ...] = ()
    on_step: StepHook | None = None

    @property
    def time(self) -> float:
        return float(self.data.time)

    def start(self, policy: Policy) -> None:
        super().start(policy)
        self.views = wanted_views(policy)
        if self.views and self.cameras is None:
            raise ValueError(
                f"the policy reads views {list(self.views)} but the scene has no cameras"
            )

    def observe(self, task: str) -> Observation:
        obs = super().observe(task)
        if self.views and self.cameras is not None:
            obs["images"] = self.cameras.render(self.views)
        return obs

    def tick(self, policy: Policy, task: str) -> Outcome | None:
        if self.on_step is None:
            return super().tick(policy, task)
        return super().tick(_Tap(policy, self.on_step), task)

    def hold(self) -> None:
        self.controller.hold()
