"""Which of a grasp's equivalent hand yaws keeps the FR3's joint 7 inside its range.

A parallel gripper closes the same way at a hand yaw and at that yaw plus a half turn (and
a square footprint at every quarter turn), but joint 7 spans only +-3.016 rad: the yaw
nearest the hand's current one can drive it into its limit once the arm has turned on an
earlier task, or when the carry swings the arm around its base.

With the hand pointing down, the hand's yaw is the arm's azimuth (joint 1 and the wrist's
direction seen from the base) minus joint 7, up to a constant, so from the current
configuration (``q``, the TCP pose):

    q7(p, yaw) ~= q7_now + (azimuth(p) - azimuth_now) - (yaw - yaw_now)

for the hand at position ``p`` with yaw ``yaw``: the yaw difference wrapped to a half turn,
as the skill's slerp takes it, the azimuth's not, as the hand always passes in front of the
base (``pam.robot.route``). The base's pose comes from the observation itself
(:class:`pam.robot.route.BaseFrame`), so the rule needs no knowledge of the scene.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pam.robot import description as desc
from pam.robot.route import BaseFrame

Q7_LOWER, Q7_UPPER = float(desc.Q_LOWER[6]), float(desc.Q_UPPER[6])
WRIST_MARGIN = 0.6  # rad from either limit: the OSC's wrist lags the plan by up to ~0.3 rad


def wrap(angle: float) -> float:
    """``angle`` wrapped to [-pi, pi)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def hand_yaw(tcp_rotation: np.ndarray) -> float:
    """The angle (rad) of the hand's x axis about world z."""
    return float(np.arctan2(tcp_rotation[1, 0], tcp_rotation[0, 0]))


def predicted_q7(
    q7: float, yaw_now: float, azimuth_now: float, yaw: float, azimuth: float
) -> float:
    """Joint 7 (rad) with the hand at ``yaw`` over a point at ``azimuth`` around the base."""
    return q7 + (azimuth - azimuth_now) - wrap(yaw - yaw_now)


def margin(q7: float) -> float:
    """How far (rad) ``q7`` is from the nearer limit of joint 7 (negative: beyond it)."""
    return min(q7 - Q7_LOWER, Q7_UPPER - q7)


def choose_yaw(
    candidates: Sequence[float],
    q: np.ndarray,
    tcp_position: np.ndarray,
    tcp_rotation: np.ndarray,
    points: Sequence[np.ndarray],
    min_margin: float = WRIST_MARGIN,
) -> tuple[float, float]:
    """Of equivalent hand yaws, the one to grasp with, and joint 7's predicted margin (rad).

    Each candidate is kept for the whole motion; ``points`` are the positions (world, m) the
    hand visits with it (the grasp and the place). Among the candidates whose predicted
    joint 7 stays ``min_margin`` from both limits at every point, the one the hand reaches
    with the smallest turn; if none does, the one with the largest margin.
    """
    base = BaseFrame.from_observation(q, tcp_position, tcp_rotation)
    yaw_now = hand_yaw(tcp_rotation)
    azimuth = base.azimuth
    az_now = azimuth(tcp_position)
    scored = []
    for yaw in candidates:
        # The hand turns the short way to the candidate: express it as yaw_now + turn.
        target = yaw_now + wrap(yaw - yaw_now)
        worst = min(
            margin(predicted_q7(float(q[6]), yaw_now, az_now, target, azimuth(p))) for p in points
        )
        scored.append((target, worst))
    safe = [s for s in scored if s[1] >= min_margin]
    if safe:
        return min(safe, key=lambda s: abs(s[0] - yaw_now))
    return max(scored, key=lambda s: s[1])
