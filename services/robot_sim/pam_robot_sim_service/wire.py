"""Simulator values -> pam.v1 messages (RobotState, Frame); perception's are in
``pam.perception.wire``."""

from __future__ import annotations

import cv2
import numpy as np

from pam.sim.world import World
from pam.v1 import common_pb2, perception_pb2, robot_pb2


def sim_time(day: int, t_s: float) -> common_pb2.SimTime:
    return common_pb2.SimTime(day=day, t_s=t_s)


def arm_state_to_pb(world: World, day: int, holding: str | None) -> robot_pb2.RobotState:
    """The scripted arm as a RobotState: only the gripper point is simulated (no joints)."""
    x, y, z = world.gripper
    return robot_pb2.RobotState(
        time=sim_time(day, world.time),
        ee_pose=common_pb2.Pose(
            position=common_pb2.Vec3(x=x, y=y, z=z), orientation=common_pb2.Quat(w=1.0)
        ),
        gripper_width=0.0 if holding else 0.08,
    )


def jpeg_frame(
    rgb: np.ndarray, view: str, day: int, t_s: float, seq: int, quality: int
) -> perception_pb2.Frame:
    """Encode an RGB (H x W x 3 uint8) image as a JPEG Frame."""
    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise RuntimeError(f"JPEG encoding failed for view {view!r}")
    h, w = rgb.shape[:2]
    return perception_pb2.Frame(
        time=sim_time(day, t_s),
        view=view,
        width=w,
        height=h,
        encoding=perception_pb2.IMAGE_ENCODING_JPEG,
        data=buf.tobytes(),
        seq=seq,
    )
