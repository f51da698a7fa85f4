"""The arm's state and commands round-trip through the robot.proto messages."""

from __future__ import annotations

import numpy as np
import pytest

from pam.robot.pose import top_down
from pam.robot.wire import (
    apply_command,
    apply_estop,
    pose_from_proto,
    pose_to_proto,
    state_to_proto,
)
from pam.v1 import robot_pb2

from .conftest import Rig


def test_state_to_proto_mirrors_the_state(rig: Rig):
    state = rig.controller.state()
    msg = state_to_proto(state, day=2)
    assert msg.time.day == 2 and msg.time.t_s == pytest.approx(state.time)
    np.testing.assert_allclose(msg.q, state.q)
    assert len(msg.dq) == 7 and len(msg.tau) == 7
    assert msg.gripper_width == pytest.approx(state.gripper_width)
    back = pose_from_proto(msg.ee_pose)
    np.testing.assert_allclose(back.position, state.ee_pose.position)
    assert not msg.estop and msg.fault == ""


def test_commands_from_proto(rig: Rig):
    goal = top_down(rig.controller.state().ee_pose.position + [0.0, 0.05, 0.0], 0.0)
    cmd = robot_pb2.ArmCommand(ee_target=pose_to_proto(goal), gripper_width=0.05, seq=1)
    assert apply_command(rig.controller, cmd).accepted
    bad = robot_pb2.ArmCommand(joints=robot_pb2.JointTarget(q=[0.0] * 7), gripper_width=0.05)
    result = apply_command(rig.controller, bad)
    assert not result.accepted and "joint 4" in result.reason
    assert not apply_command(rig.controller, robot_pb2.ArmCommand()).accepted
    apply_estop(rig.controller, robot_pb2.EStop(engaged=True, reason="test"))
    assert state_to_proto(rig.controller.state()).estop
