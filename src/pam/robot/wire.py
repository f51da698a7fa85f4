"""Conversions between the arm's objects and the ``pam.v1`` wire messages (robot.proto).

The robot_sim service uses these to publish :class:`~pam.v1.robot_pb2.RobotState` and to
apply :class:`~pam.v1.robot_pb2.ArmCommand` and :class:`~pam.v1.robot_pb2.EStop`.
"""

from __future__ import annotations

import numpy as np

from pam.robot.controller import ArmController, ArmState, CommandResult
from pam.robot.pose import Pose
from pam.v1 import common_pb2, robot_pb2


def pose_to_proto(pose: Pose) -> common_pb2.Pose:
    """A world-frame pose as ``pam.v1.Pose`` (metres, unit quaternion w, x, y, z)."""
    p, q = pose.position, pose.quat
    return common_pb2.Pose(
        position=common_pb2.Vec3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
        orientation=common_pb2.Quat(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3])),
    )


def pose_from_proto(msg: common_pb2.Pose) -> Pose:
    """The inverse of :func:`pose_to_proto`."""
    p, q = msg.position, msg.orientation
    return Pose(np.array([p.x, p.y, p.z]), np.array([q.w, q.x, q.y, q.z]))


def state_to_proto(state: ArmState, day: int = 0) -> robot_pb2.RobotState:
    """An :class:`ArmState` as ``RobotState``; ``day`` is the simulated day (1-based)."""
    return robot_pb2.RobotState(
        time=common_pb2.SimTime(day=day, t_s=state.time),
        q=state.q.tolist(),
        dq=state.dq.tolist(),
        tau=state.tau.tolist(),
        ee_pose=pose_to_proto(state.ee_pose),
        gripper_width=state.gripper_width,
        estop=state.estop,
        fault=state.fault,
    )


def apply_command(controller: ArmController, msg: robot_pb2.ArmCommand) -> CommandResult:
    """Send an ``ArmCommand`` (pose or joint target) to ``controller``."""
    which = msg.WhichOneof("target")
    if which == "ee_target":
        return controller.set_target(pose_from_proto(msg.ee_target), msg.gripper_width)
    if which == "joints":
        return controller.set_joint_target(np.array(msg.joints.q), msg.gripper_width)
    return CommandResult(False, "ArmCommand has no target")


def apply_estop(controller: ArmController, msg: robot_pb2.EStop) -> None:
    """Engage or release the e-stop as ``msg`` says."""
    controller.estop(msg.engaged)
