"""The System 1 policy interface: what the executor calls at the 20 Hz control rate.

Both the embedded skill controller (:class:`pam.robot.skill.PickPlaceSkill`) and a learned
policy (a LeRobot checkpoint, added by the executor) implement :class:`Policy`, so the loop
that drives the arm (:func:`pam.robot.rollout.run_episode`) does not know which one runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NotRequired, Protocol, TypedDict

import numpy as np

from pam.robot.pose import Pose


class Observation(TypedDict):
    """One 20 Hz observation. Poses are 7-vectors (x, y, z, qw, qx, qy, qz), world frame."""

    time: float  # s, simulation time
    q: np.ndarray  # (7,) arm joints, rad
    dq: np.ndarray  # (7,) arm joint velocities, rad/s
    ee_pose: np.ndarray  # (7,) TCP pose
    gripper_width: float  # m between the finger pads
    objects: dict[str, np.ndarray]  # object name -> (7,) pose
    task: str  # the task string, e.g. "Pick up the cereal and place it next to the person."
    # Camera name -> (H, W, 3) uint8 RGB, for policies that look (a LeRobot policy reads the
    # two back views and the wrist view); the skill controller does not need it.
    images: NotRequired[dict[str, np.ndarray]]
    # Where perception sees the person's hands (world positions, m). The skill does not move
    # down next to one (it waits above); without it the skill assumes nobody is near.
    person_hands: NotRequired[list[np.ndarray]]


@dataclass(frozen=True)
class Action:
    """One 20 Hz action: the OSC target (TCP pose, world frame) and the gripper opening (m)."""

    ee_pose: Pose
    gripper_width: float


@dataclass(frozen=True)
class Outcome:
    """How an episode ended: ``reason`` is empty on success (e.g. "grasp slipped")."""

    success: bool
    reason: str
    duration: float  # s of simulated time from the first action


class Policy(Protocol):
    """A policy driven at the control rate.

    The runtime calls :meth:`reset` before each episode, then :meth:`act` once per control
    tick (every 50 ms of simulated time) with the latest observation, and sends the returned
    action to the arm. ``outcome`` is ``None`` while the policy runs; a policy that can tell
    when it has finished (the skill controller) sets it, one that cannot (a learned policy)
    leaves it ``None`` and the runtime stops it on its own criterion.
    """

    outcome: Outcome | None

    def reset(self) -> None: ...

    def act(self, observation: Observation) -> Action: ...


def observation(
    time: float,
    q: np.ndarray,
    dq: np.ndarray,
    ee_pose: Pose,
    gripper_width: float,
    objects: dict[str, np.ndarray],
    task: str,
) -> Observation:
    """Assemble an :class:`Observation` (copies the arrays)."""
    return Observation(
        time=float(time),
        q=np.array(q, dtype=float),
        dq=np.array(dq, dtype=float),
        ee_pose=ee_pose.to_vector(),
        gripper_width=float(gripper_width),
        objects={k: np.array(v, dtype=float) for k, v in objects.items()},
        task=task,
    )
