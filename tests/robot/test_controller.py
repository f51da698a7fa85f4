"""The OSC tracks targets; limits, the workspace box and the e-stop behave like reflexes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from pam.robot.controller import ControllerConfig
from pam.robot.osc import OscGains
from pam.robot.pose import Pose, top_down
from pam.robot.safety import Workspace

from .conftest import Rig, make_rig


def _run(rig: Rig, seconds: float) -> None:
    rig.loop.physics(round(seconds / rig.scene.model.opt.timestep))


def test_osc_reaches_pose_target(rig: Rig):
    start = rig.controller.state().ee_pose
    goal = top_down(start.position + np.array([0.10, 0.12, -0.15]), 0.5)
    # Targets at 20 Hz along a straight line, as a policy would send them.
    for k in range(1, 41):
        s = k / 40
        assert rig.controller.set_target(start.interpolate(goal, s), 0.04).accepted
        _run(rig, 0.05)
    _run(rig, 1.0)
    state = rig.controller.state()
    assert np.linalg.norm(state.ee_pose.position - goal.position) < 0.002  # m
    assert np.linalg.norm(pin.log3(goal.rotation.T @ state.ee_pose.rotation)) < 0.01  # rad
    assert state.gripper_width == pytest.approx(0.04, abs=1e-3)
    assert state.fault == "" and not state.estop


def test_osc_step_target_settles_without_fault(rig: Rig):
    goal = top_down(rig.controller.state().ee_pose.position + [0.0, -0.2, 0.05], 0.0)
    assert rig.controller.set_target(goal, 0.08).accepted
    peak = 0.0
    for _ in range(60):
        _run(rig, 0.05)
        peak = max(peak, float(np.abs(rig.controller.state().tau[:4]).max()))
    state = rig.controller.state()
    assert np.linalg.norm(state.ee_pose.position - goal.position) < 0.002
    assert state.fault == "" and peak < 87.0


def test_target_outside_workspace_is_refused(rig: Rig):
    before = rig.controller.state().ee_pose.position
    upper = rig.scene.workspace.upper
    result = rig.controller.set_target(top_down(np.array([upper[0] + 0.1, 0.0, 1.0]), 0.0), 0.08)
    assert not result.accepted
    assert "workspace" in result.reason and "x=" in result.reason
    assert "refused" in rig.controller.state().fault  # reported, not latched
    _run(rig, 0.5)
    assert np.linalg.norm(rig.controller.state().ee_pose.position - before) < 1e-3
    # The next valid command clears the report.
    assert rig.controller.set_target(
        Pose.from_vector(rig.loop.observe("")["ee_pose"]), 0.08
    ).accepted
    assert rig.controller.state().fault == ""


def test_joint_target_outside_limits_is_refused(rig: Rig):
    q = rig.controller.state().q
    bad = q.copy()
    bad[3] = 0.0  # FR3 joint 4 must stay below -0.1518 rad
    result = rig.controller.set_joint_target(bad, 0.08)
    assert not result.accepted and "joint 4" in result.reason
    good = q + np.array([0.2, 0.1, 0.0, -0.1, 0.0, 0.1, 0.3])
    assert rig.controller.set_joint_target(good, 0.08).accepted
    _run(rig, 1.5)
    assert np.abs(rig.controller.state().q - good).max() < 2e-3


def test_velocity_reflex_latches_and_brakes(rig: Rig):
    dof = rig.scene.model.joint(rig.scene.arm.arm_joints[0]).dofadr[0]
    rig.scene.data.qvel[dof] = 3.0  # a knock faster than joint 1's 2.62 rad/s
    rig.controller.step()
    assert "joint 1 velocity" in rig.controller.fault
    _run(rig, 0.5)
    state = rig.controller.state()
    assert np.linalg.norm(state.ee_velocity) < 0.01 and "reflex" in state.fault
    refused = rig.controller.set_target(state.ee_pose, 0.08)
    assert not refused.accepted and "fault latched" in refused.reason
    _run(rig, 0.5)
    assert "reflex" in rig.controller.fault  # latched until reset
    rig.controller.reset_fault()
    assert rig.controller.set_target(rig.controller.state().ee_pose, 0.08).accepted
    _run(rig, 0.2)
    assert rig.controller.fault == ""


def test_torque_reflex_clips_and_latches():
    base = make_rig()
    gains = OscGains(kp_pos=20000.0, max_pos_error=0.2)  # asks far more than 87 N m
    rig = make_rig(dataclasses.replace(base.controller.config, gains=gains))
    goal = top_down(rig.controller.state().ee_pose.position + [0.0, 0.15, 0.0], 0.0)
    assert rig.controller.set_target(goal, 0.08).accepted
    _run(rig, 0.2)
    assert "torque" in rig.controller.fault and "exceeds" in rig.controller.fault
    state = rig.controller.state()
    assert np.all(np.abs(state.tau) <= rig.controller.config.limits.tau_max + 1e-9)
    _run(rig, 0.5)
    assert np.linalg.norm(rig.controller.state().ee_velocity) < 0.01


def test_position_reflex_at_joint_limit():
    rig = make_rig()
    q = rig.controller.state().q
    # Drive joint 7 to its upper limit (3.0159 rad) with a joint target just inside it.
    target = q.copy()
    target[6] = 3.0159
    assert rig.controller.set_joint_target(target, 0.08).accepted
    _run(rig, 3.0)
    assert "joint 7 position" in rig.controller.fault
    assert rig.controller.state().q[6] <= 3.0159


def test_estop_halts_motion_and_holds(rig: Rig):
    goal = top_down(rig.controller.state().ee_pose.position + [0.0, -0.3, 0.0], 0.0)
    rig.controller.set_target(goal, 0.08)
    _run(rig, 0.35)
    assert np.linalg.norm(rig.controller.state().ee_velocity[:3]) > 0.1  # moving
    rig.controller.estop(True)
    _run(rig, 0.3)
    held = rig.controller.state()
    assert held.estop and np.linalg.norm(held.ee_velocity[:3]) < 0.01
    refused = rig.controller.set_target(goal, 0.08)
    assert not refused.accepted and refused.reason == "e-stop engaged"
    for _ in range(20):  # stays put for a second
        _run(rig, 0.05)
        assert np.linalg.norm(rig.controller.state().ee_velocity[:3]) < 0.01
    assert np.linalg.norm(rig.controller.state().ee_pose.position - held.ee_pose.position) < 0.003
    rig.controller.estop(False)
    assert rig.controller.set_target(goal, 0.08).accepted
    _run(rig, 2.5)
    assert np.linalg.norm(rig.controller.state().ee_pose.position - goal.position) < 0.002


def test_workspace_validates_its_corners():
    with pytest.raises(ValueError, match="must be below"):
        Workspace(lower=(0.0, 0.0, 1.0), upper=(1.0, 1.0, 0.5))


def test_config_rejects_bad_period(rig: Rig):
    with pytest.raises(ValueError, match="control_period must be positive, got 0"):
        ControllerConfig(workspace=rig.scene.workspace, control_period=0)


def test_tcp_pushed_out_of_workspace_latches_a_reflex():
    base = make_rig()
    here = base.controller.state().ee_pose.position
    # A box whose top is level with the TCP: holding still is fine, being lifted out past
    # the margin is not.
    box = Workspace(lower=(here[0] - 0.3, -0.5, here[2] - 0.2), upper=(here[0] + 0.3, 0.5, here[2]))
    rig = make_rig(
        dataclasses.replace(base.controller.config, workspace=box, workspace_margin=0.02)
    )
    _run(rig, 0.2)
    assert rig.controller.fault == ""
    arm = rig.scene.arm
    hand = rig.scene.model.body(arm.hand_body).id
    rig.scene.data.xfrc_applied[hand, 2] = 60.0  # a person lifting the hand by 60 N
    _run(rig, 1.0)
    assert "TCP left the workspace" in rig.controller.fault


@pytest.mark.parametrize(("feedforward", "bound"), [(False, 0.05), (True, 0.006)])
def test_streamed_targets_are_tracked(feedforward: bool, bound: float):
    # 20 Hz targets along a line at 0.2 m/s: Deoxys' OSC lags by Kd/Kp * v (~3 cm); with
    # the velocity feedforward the TCP stays within millimetres of the interpolated goal.
    base = make_rig()
    gains = OscGains(velocity_feedforward=feedforward)
    rig = make_rig(dataclasses.replace(base.controller.config, gains=gains))
    start = rig.controller.state().ee_pose
    worst = 0.0
    for k in range(1, 31):  # 0.3 m in 1.5 s
        target = Pose(start.position + [0.0, 0.01 * k, 0.0], start.quat)
        assert rig.controller.set_target(target, 0.08).accepted
        _run(rig, 0.05)
        lag = np.linalg.norm(rig.controller.state().ee_pose.position - target.position)
        worst = max(worst, float(lag))
    assert worst < bound
    if not feedforward:
        assert worst > 0.02  # the lag is real, not a broken test
