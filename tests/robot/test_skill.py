"""The embedded pick-and-place skill succeeds over seeds and names its failures."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pam.robot.policy import Policy
from pam.robot.scene import BOX_HALF, TABLE_TOP
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, PlaceRegion, SkillConfig

from .conftest import Rig, make_rig

TASK = "Pick up the box and place it in the green square."


def _skill(rig: Rig, **config) -> PickPlaceSkill:
    task = PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK)
    return PickPlaceSkill(task, SkillConfig(workspace=rig.scene.workspace, **config))


def _box_qpos(rig: Rig) -> np.ndarray:
    adr = rig.scene.model.joint("box_free").qposadr[0]
    return rig.scene.data.qpos[adr : adr + 7]


def test_skill_is_a_policy():
    rig = make_rig()
    skill: Policy = _skill(rig)
    assert skill.outcome is None


@pytest.mark.slow
def test_pick_and_place_succeeds_in_nine_of_ten_seeds():
    failures = []
    for seed in range(10):  # box start jittered by +-4 cm and any yaw per seed
        rig = make_rig(seed=seed)
        outcome = rig.loop.run(_skill(rig), TASK, max_time=40.0)
        if outcome.success:
            assert rig.scene.region.contains(rig.scene.object_poses()["box"][:3])
            assert 5.0 < outcome.duration < 20.0
        else:
            failures.append((seed, outcome.reason))
    assert len(failures) <= 1, failures


def _run_until_phase(rig: Rig, skill: PickPlaceSkill, phase: str) -> None:
    rig.loop.start(skill)
    for _ in range(600):
        assert rig.loop.tick(skill, TASK) is None
        if skill.phase == phase:
            return
    raise AssertionError(f"never reached {phase}")


def test_a_task_stopped_mid_carry_resumes_from_the_grasp():
    """The executor killed mid-carry left the box in the hand: a skill for the held box
    (``PickPlaceTask.held``) carries it on from where the arm holds it, without opening."""
    rig = make_rig()
    _run_until_phase(rig, _skill(rig), "carry")
    task = PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK, held=True)
    resumed = PickPlaceSkill(task, SkillConfig(workspace=rig.scene.workspace))
    rig.loop.start(resumed)
    assert rig.loop.tick(resumed, TASK) is None
    assert resumed.phase == "lift"  # no approach, no descent, no closing
    outcome = rig.loop.run(resumed, TASK, max_time=40.0)
    assert outcome.success, outcome.reason
    assert rig.scene.region.contains(rig.scene.object_poses()["box"][:3])


def test_a_held_task_with_nothing_in_the_hand_fails_at_once():
    rig = make_rig()
    task = PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK, held=True)
    outcome = rig.loop.run(PickPlaceSkill(task, SkillConfig()), TASK, max_time=5.0)
    assert not outcome.success and outcome.reason.startswith("the box is not in the hand")


def test_object_gone_before_closing_is_a_missed_grasp():
    rig = make_rig()
    skill = _skill(rig)
    _run_until_phase(rig, skill, "close")
    _box_qpos(rig)[:3] = [0.7, -0.4, TABLE_TOP + BOX_HALF[2]]  # someone took it
    outcome = None
    for _ in range(40):
        if (outcome := rig.loop.tick(skill, TASK)) is not None:
            break
    assert outcome is not None and not outcome.success
    assert outcome.reason.startswith("grasp missed")


def test_object_lost_while_carrying_is_a_slip():
    rig = make_rig()
    skill = _skill(rig)
    _run_until_phase(rig, skill, "carry")
    _box_qpos(rig)[:3] = [0.7, -0.4, TABLE_TOP + BOX_HALF[2]]  # knocked out of the hand
    outcome = None
    for _ in range(20):
        if (outcome := rig.loop.tick(skill, TASK)) is not None:
            break
    assert outcome is not None and outcome.reason.startswith("grasp slipped")


def test_region_out_of_reach_is_a_workspace_failure():
    rig = make_rig()
    far = PlaceRegion(centre=(0.45, 1.2, TABLE_TOP), half_size=(0.05, 0.05))
    skill = PickPlaceSkill(
        PickPlaceTask("box", BOX_HALF, far, TASK), SkillConfig(workspace=rig.scene.workspace)
    )
    outcome = rig.loop.run(skill, TASK, max_time=5.0)
    assert not outcome.success and outcome.reason.startswith("workspace")


def test_too_slow_is_a_timeout():
    rig = make_rig()
    outcome = rig.loop.run(_skill(rig, timeout=2.0), TASK, max_time=5.0)
    assert not outcome.success and outcome.reason.startswith("timeout")


def test_unknown_object_is_reported():
    rig = make_rig()
    task = PickPlaceTask("cereal", BOX_HALF, rig.scene.region, TASK)
    outcome = rig.loop.run(PickPlaceSkill(task), TASK, max_time=1.0)
    assert not outcome.success and "unknown object 'cereal'" in outcome.reason


def test_skill_under_euler_at_1khz():
    # The desk scene owns the physics options; the arm must not depend on implicitfast.
    rig = make_rig(seed=3)
    rig.scene.model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    rig.scene.model.opt.timestep = 0.001
    outcome = rig.loop.run(_skill(rig), TASK, max_time=40.0)
    assert outcome.success, outcome.reason
