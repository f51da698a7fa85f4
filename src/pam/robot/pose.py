"""A rigid pose in the world frame: position (m) and unit quaternion (w, x, y, z)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Pose:
    """Position (m) and orientation quaternion (w, x, y, z, MuJoCo's order), world frame."""

    position: np.ndarray
    quat: np.ndarray

    @classmethod
    def from_matrix(cls, position: np.ndarray, rotation: np.ndarray) -> Pose:
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).reshape(-1))
        return cls(np.array(position, dtype=float), quat)

    @classmethod
    def from_se3(cls, pose: pin.SE3) -> Pose:
        return cls.from_matrix(pose.translation, pose.rotation)

    @classmethod
    def from_vector(cls, vec: np.ndarray) -> Pose:
        """From a 7-vector (x, y, z, qw, qx, qy, qz)."""
        v = np.asarray(vec, dtype=float)
        return cls(v[:3].copy(), v[3:7].copy())

    @functools.cached_property
    def rotation(self) -> np.ndarray:
        """The 3x3 rotation matrix (computed once: treat a Pose's arrays as read-only)."""
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, self.quat / np.linalg.norm(self.quat))
        return mat.reshape(3, 3)

    def to_se3(self) -> pin.SE3:
        return pin.SE3(self.rotation, np.asarray(self.position, dtype=float))

    def to_vector(self) -> np.ndarray:
        """As a 7-vector (x, y, z, qw, qx, qy, qz)."""
        return np.concatenate([self.position, self.quat])

    def interpolate(self, other: Pose, s: float) -> Pose:
        """Linear in position, spherical-linear in orientation; s in [0, 1]."""
        q0, q1 = self.quat, other.quat
        if float(np.dot(q0, q1)) < 0.0:
            q1 = -q1
        rel = pin.log3(self.rotation.T @ other.rotation)
        rot = self.rotation @ pin.exp3(s * rel)
        return Pose.from_matrix((1.0 - s) * self.position + s * other.position, rot)


def top_down(position: np.ndarray, yaw: float) -> Pose:
    """A hand pose pointing straight down (hand z = world -z), fingers along ``yaw`` (rad).

    ``yaw`` is the angle of the hand's x axis about world z; the fingers close along the
    hand's y axis, i.e. along the direction ``yaw + pi/2``.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    return Pose.from_matrix(position, rot)
