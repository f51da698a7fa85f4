"""Motions that keep the hand in front of the FR3's base, whatever pose the arm starts from.

The skill moves the TCP in straight lines. From home (in front of the base) to any place of
the desk that is fine; between two places on either side of the base (the storage shelf at
the arm's left, the trash bin at its right, a task after another), the straight line passes
over or behind the base and the elbow folds into joint 4's limit. :func:`via_points` routes
such a line around the front of the base instead: on an arc at :data:`VIA_RADIUS` from its
axis, through the arm's front (joint 1 spans +-157 degrees, so nothing is reached the other
way round).

:class:`BaseFrame` is the base's pose in the world, recovered from an observation (the joints
and the TCP's world pose, by forward kinematics), so a policy needs no knowledge of the scene.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

CLOSE = 0.20  # m from the base's axis: a straight line that comes closer is routed around
VIA_RADIUS = 0.45  # m from the axis, where the routed hand passes
MAX_ARC = math.pi / 4  # rad of azimuth between two via points


@functools.cache
def _kinematics():  # noqa: ANN202 - pam.robot.dynamics.Fr3Dynamics, imported lazily
    from pam.robot.dynamics import Fr3Dynamics

    return Fr3Dynamics()


@dataclass(frozen=True)
class BaseFrame:
    """The arm base's position (world, m) and rotation; its x axis is the arm's front."""

    position: np.ndarray
    rotation: np.ndarray

    @classmethod
    def from_observation(
        cls, q: np.ndarray, tcp_position: np.ndarray, tcp_rotation: np.ndarray
    ) -> BaseFrame:
        """From the joints (rad) and the TCP's world pose: forward kinematics gives the TCP
        in the base frame, and the difference is the base's pose."""
        local = _kinematics().tcp_pose(np.asarray(q, dtype=float))  # in the base frame
        rotation = np.asarray(tcp_rotation) @ local.rotation.T
        return cls(np.asarray(tcp_position) - rotation @ local.translation, rotation)

    def tcp_at(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The TCP's world position (m) and rotation with the arm at joints ``q`` (rad)."""
        local = _kinematics().tcp_pose(np.asarray(q, dtype=float))
        return self.position + self.rotation @ local.translation, self.rotation @ local.rotation

    def local(self, point: np.ndarray) -> np.ndarray:
        """``point`` (world) in the base frame."""
        return self.rotation.T @ (np.asarray(point, dtype=float) - self.position)

    def azimuth(self, point: np.ndarray) -> float:
        """The angle (rad, (-pi, pi]) of ``point`` around the base's z axis, 0 at the front."""
        x, y, _ = self.local(point)
        return float(math.atan2(y, x))

    def world(self, azimuth: float, radius: float, z: float) -> np.ndarray:
        """The world point at ``azimuth`` and ``radius`` m from the axis, at world height ``z``."""
        local = np.array([radius * math.cos(azimuth), radius * math.sin(azimuth), 0.0])
        point = self.position + self.rotation @ local
        point[2] = z
        return point


def _closest_distance(base: BaseFrame, start: np.ndarray, end: np.ndarray) -> float:
    """How close (m) the straight line ``start`` -> ``end`` comes to the base's axis."""
    a, b = base.local(start)[:2], base.local(end)[:2]
    d = b - a
    t = 0.0 if float(d @ d) < 1e-12 else float(np.clip(-(a @ d) / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(a + t * d))


def via_points(base: BaseFrame, start: np.ndarray, end: np.ndarray) -> list[np.ndarray]:
    """Points (world) to pass between ``start`` and ``end``: none when the straight line stays
    :data:`CLOSE` from the base's axis, else points on the arc at :data:`VIA_RADIUS` through
    the front, at most :data:`MAX_ARC` apart, at the higher of the two heights."""
    if _closest_distance(base, start, end) >= CLOSE:
        return []
    a0, a1 = base.azimuth(start), base.azimuth(end)  # not wrapped: the way through the front
    n = max(1, math.ceil(abs(a1 - a0) / MAX_ARC))
    z = max(float(start[2]), float(end[2]))
    points = [base.world(a0 + (a1 - a0) * k / n, VIA_RADIUS, z) for k in range(1, n)]
    # A line that passes the axis with little azimuth change still needs one point.
    return points or [base.world((a0 + a1) / 2, VIA_RADIUS, z)]
