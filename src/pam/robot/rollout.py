"""The loop that drives the arm: a policy at the 20 Hz control rate, the OSC and MuJoCo at the
physics rate. Used by the tests, the benchmark and (through the same objects) the executor.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pam.robot.controller import ArmController
from pam.robot.policy import Observation, Outcome, Policy, observation


@dataclass
class TickTiming:
    """Per control tick: simulated time (s) and the wall time (s) spent computing it."""

    sim_time: list[float] = field(default_factory=list)
    wall_start: list[float] = field(default_factory=list)
    policy_s: list[float] = field(default_factory=list)
    tick_s: list[float] = field(default_factory=list)  # policy + all physics steps


@dataclass
class ArmLoop:
    """Steps ``model``/``data`` with ``controller`` and feeds ``policy`` every control tick.

    ``objects`` returns the world poses of the objects the policy may see (7-vectors).
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    controller: ArmController
    objects: Callable[[], dict[str, np.ndarray]]
    timing: TickTiming = field(default_factory=TickTiming)
    # Wall clock (s) for the timing figures only; the control logic runs on simulated time.
    wall_clock: Callable[[], float] = time.perf_counter
    _t0: float = 0.0

    @property
    def substeps(self) -> int:
        """Physics steps per control tick (25 for 20 Hz at a 2 ms step)."""
        period = self.controller.config.control_period
        return max(1, round(period / self.model.opt.timestep))

    def observe(self, task: str) -> Observation:
        """The policy's observation of the current state."""
        s = self.controller.state()
        return observation(s.time, s.q, s.dq, s.ee_pose, s.gripper_width, self.objects(), task)

    def physics(self, steps: int) -> None:
        """Run ``steps`` physics steps, the torque law before each."""
        for _ in range(steps):
            self.controller.step()
            mujoco.mj_step(self.model, self.data)

    def tick(self, policy: Policy, task: str) -> Outcome | None:
        """One control tick: observe, act, command the arm, run the physics for one period.

        Returns the outcome when the episode ended in this tick (the policy finished, its
        command was refused, or a reflex latched), else ``None``.
        """
        wall = self.wall_clock()
        obs = self.observe(task)
        action = policy.act(obs)
        policy_s = self.wall_clock() - wall
        if policy.outcome is not None:
            return policy.outcome
        elapsed = self.data.time - self._t0
        result = self.controller.set_target(action.ee_pose, action.gripper_width)
        if not result.accepted:
            kind = "workspace" if "workspace" in result.reason else "refused"
            return Outcome(False, f"{kind}: {result.reason}", elapsed)
        self.physics(self.substeps)
        self.timing.sim_time.append(float(obs["time"]))
        self.timing.wall_start.append(wall)
        self.timing.policy_s.append(policy_s)
        self.timing.tick_s.append(self.wall_clock() - wall)
        if self.controller.fault:
            return Outcome(False, self.controller.fault, self.data.time - self._t0)
        return None

    def start(self, policy: Policy) -> None:
        """Reset ``policy`` and start timing an episode."""
        policy.reset()
        self._t0 = float(self.data.time)

    def run(self, policy: Policy, task: str, max_time: float) -> Outcome:
        """Reset ``policy`` and run it until it reports an outcome, a command is refused, a
        reflex latches, or ``max_time`` s of simulated time pass ("timeout")."""
        self.start(policy)
        while self.data.time - self._t0 < max_time:
            if (outcome := self.tick(policy, task)) is not None:
                return outcome
        return Outcome(False, "timeout", self.data.time - self._t0)
