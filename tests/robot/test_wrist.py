"""Joint 7 stays inside its range whatever the arm did before: the grasp yaw is chosen
among the equivalent ones (pam.robot.wrist), checked by prediction and in physics."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pam.robot import description as desc
from pam.robot.dynamics import Fr3Dynamics
from pam.robot.route import BaseFrame, via_points
from pam.robot.scene import BOX_HALF
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, SkillConfig
from pam.robot.wrist import Q7_UPPER, choose_yaw, hand_yaw, predicted_q7, wrap

from .conftest import Rig, make_rig

TASK = "Pick up the box and place it in the green square."


def _tcp(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pose = Fr3Dynamics().tcp_pose(q)  # the base at the world origin
    return pose.translation.copy(), pose.rotation.copy()


def test_the_base_frame_comes_back_from_the_observation() -> None:
    q = desc.Q_HOME.copy()
    position, rotation = _tcp(q)
    shift = np.array([0.3, -0.2, 0.75])
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # base facing +y
    base = BaseFrame.from_observation(q, shift + turn @ position, turn @ rotation)
    assert np.allclose(base.position, shift, atol=1e-9)
    assert np.allclose(base.rotation, turn, atol=1e-9)
    assert base.azimuth(shift + [0.0, 0.5, 0.0]) == pytest.approx(0.0)  # straight ahead


def test_lines_past_the_base_go_round_its_front() -> None:
    base = BaseFrame(np.zeros(3), np.eye(3))  # facing +x
    left, right = np.array([-0.1, 0.5, 0.3]), np.array([-0.1, -0.5, 0.3])
    via = via_points(base, left, right)  # the straight line passes 0.1 m behind the axis
    assert len(via) >= 2
    assert all(p[0] > 0.0 and np.hypot(p[0], p[1]) == pytest.approx(0.45) for p in via)
    assert via_points(base, np.array([0.5, 0.3, 0.3]), np.array([0.5, -0.3, 0.3])) == []


def test_prediction_matches_kinematics_for_a_pure_wrist_turn() -> None:
    q = desc.Q_HOME.copy()
    position, rotation = _tcp(q)
    q2 = q.copy()
    q2[6] += 0.5
    _, rotation2 = _tcp(q2)
    az = math.atan2(position[1], position[0])
    yaw2 = hand_yaw(rotation2)
    assert predicted_q7(q[6], hand_yaw(rotation), az, yaw2, az) == pytest.approx(q2[6], abs=1e-6)


def test_the_nearest_grasp_is_kept_when_joint_7_has_room() -> None:
    q = desc.Q_HOME.copy()
    position, rotation = _tcp(q)
    now = hand_yaw(rotation)
    yaw, margin = choose_yaw([now + 0.3, now + 0.3 + math.pi], q, position, rotation, [position])
    assert yaw == pytest.approx(now + 0.3) and margin > 1.0


def test_the_other_grasp_is_taken_near_the_limit() -> None:
    q = desc.Q_HOME.copy()
    q[6] = 2.8  # 0.22 rad from the upper limit
    position, rotation = _tcp(q)
    now = hand_yaw(rotation)
    # The nearest grasp turns the hand by -0.3 rad: joint 7 would pass its limit.
    yaw, margin = choose_yaw([now - 0.3, now - 0.3 + math.pi], q, position, rotation, [position])
    assert wrap(yaw - (now - 0.3 + math.pi)) == pytest.approx(0.0, abs=1e-9)
    assert margin > 0.5


def _wound_up_rig(q7: float, turn: float) -> Rig:
    """The test scene with joint 7 at ``q7`` and the box turned so that its nearest grasp
    turns the hand by ``turn`` rad from where it is."""
    q = desc.Q_HOME.copy()
    q[6] = q7
    _, rotation = _tcp(q)
    # BOX_HALF is narrower along x: the grasp yaw is the box's yaw - pi/2.
    box_yaw = hand_yaw(rotation) + turn + math.pi / 2
    rig = make_rig(box_yaw=box_yaw)
    joint = rig.scene.model.joint(rig.scene.arm.arm_joints[6])
    rig.scene.data.qpos[joint.qposadr[0]] = q7
    mujoco.mj_forward(rig.scene.model, rig.scene.data)
    rig.controller.reset_fault()  # hold here
    rig.loop.physics(100)
    return rig


@pytest.mark.slow
@pytest.mark.parametrize("margin, succeeds", [(-math.inf, False), (None, True)])
def test_a_wound_up_wrist_still_completes_the_task(margin: float | None, succeeds: bool) -> None:
    # Joint 7 wound up by an earlier task; the nearest grasp and the carry to the region
    # (its azimuth is larger) both turn it further up. Nearest-yaw (margin -inf) trips the
    # joint-7 reflex; the margin rule grasps the other way round and succeeds.
    rig = _wound_up_rig(2.3, -0.4)
    config = SkillConfig(workspace=rig.scene.workspace)
    if margin is not None:
        config = SkillConfig(workspace=rig.scene.workspace, wrist_margin=margin)
    skill = PickPlaceSkill(PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK), config)
    rig.loop.start(skill)
    highest, outcome = -math.inf, None
    for _ in range(800):
        outcome = rig.loop.tick(skill, TASK)
        highest = max(highest, float(rig.loop.observe(TASK)["q"][6]))
        if outcome is not None:
            break
    assert outcome is not None
    if succeeds:
        assert outcome.success, outcome.reason
        assert highest < Q7_UPPER - 0.2
    else:
        assert not outcome.success and "joint 7" in outcome.reason, outcome.reason
