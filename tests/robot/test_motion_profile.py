"""The skill's motions: cruise-speed timing, rounded corners and the speed override."""

from __future__ import annotations

import numpy as np
import pytest

from pam.robot import description as desc
from pam.robot.pose import Pose, top_down
from pam.robot.scene import BOX_HALF
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, SkillConfig, _Path, _progress

from .conftest import make_rig

TASK = "Pick up the box and place it in the green square."


@pytest.mark.parametrize(("cruise", "ramp"), [(3.0, 0.6), (0.6, 0.6), (0.2, 0.15)])
def test_progress_goes_from_rest_to_rest_never_faster_than_cruise(cruise, ramp):
    t = np.linspace(-0.1, cruise + ramp + 0.1, 20001)
    s = np.array([_progress(x, cruise, ramp) for x in t])
    assert s[0] == 0.0 and s[-1] == 1.0
    speed = np.diff(s) / np.diff(t)
    assert speed.min() >= -1e-9  # never backwards
    assert speed.max() <= 1.0 / cruise * (1 + 1e-3)  # the cruise rate is the top
    assert speed[:5].max() < 1e-3 and speed[-5:].max() < 1e-3  # starts and ends at rest
    assert np.abs(np.diff(speed)).max() < 1e-2  # no jump in speed anywhere


def test_a_corner_is_rounded_within_the_blend_distance():
    a, corner, b = np.array([0.3, 0.0, 0.5]), np.array([0.5, 0.0, 0.5]), np.array([0.5, 0.3, 0.5])
    poses = [top_down(p, 0.0) for p in (a, corner, b)]
    path = _Path.through(poses, [0.0, 0.5, 1.0], blend=0.05)
    assert np.allclose(path.pose(0.0).position, a) and np.allclose(path.pose(1.0).position, b)
    assert path.length < 0.5 - 0.01  # shorter than the polyline: it cuts the corner
    nearest = min(np.linalg.norm(path.pose(x).position - corner) for x in np.linspace(0, 1, 501))
    assert 0.005 < nearest < 0.05  # it leaves the corner, but not by more than the blend


def test_the_hand_turns_only_where_the_turn_fractions_say():
    low, high = np.array([0.4, 0.0, 0.3]), np.array([0.4, 0.0, 0.5])
    far = np.array([0.4, 0.3, 0.5])
    poses = [top_down(low, 0.0), top_down(high, 0.0), top_down(far, 1.0)]
    path = _Path.through(poses, [0.0, 0.0, 1.0], blend=0.0)
    rising = path.pose(0.2 / path.length * 0.9)  # still on the vertical part
    assert np.allclose(rising.rotation, poses[0].rotation, atol=1e-9)
    assert np.allclose(path.pose(1.0).rotation, poses[2].rotation, atol=1e-9)


def _first_second(dq_fraction: float) -> float:
    """How far (m) the skill's target moves in its first second when every observation
    reports the joints at ``dq_fraction`` of their velocity limits."""
    rig = make_rig()
    task = PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK)
    skill = PickPlaceSkill(task, SkillConfig(workspace=rig.scene.workspace, speed=0.2))
    obs = rig.loop.observe(TASK)
    start = Pose.from_vector(obs["ee_pose"]).position
    target = start
    for k in range(21):
        tick = dict(obs, time=obs["time"] + 0.05 * k, dq=desc.DQ_LIMIT * dq_fraction)
        target = skill.act(tick).ee_pose.position  # type: ignore[arg-type]
    return float(np.linalg.norm(target - start))


def test_the_motion_slows_down_when_a_joint_nears_its_velocity_limit():
    free = _first_second(0.0)
    assert free > 0.03
    assert _first_second(0.4) == pytest.approx(free)  # below the override band: full speed
    assert _first_second(0.95) < 0.4 * free  # beyond it: the slowest speed


def test_the_override_band_is_checked():
    with pytest.raises(ValueError, match="speed override"):
        SkillConfig(slow_from=0.8, slow_at=0.5)


class _Hands:
    """The skill, with the person's hands reported where the test puts them."""

    def __init__(self, skill: PickPlaceSkill) -> None:
        self.skill, self.hands = skill, []

    @property
    def outcome(self):
        return self.skill.outcome

    def reset(self) -> None:
        self.skill.reset()

    def act(self, obs):
        return self.skill.act(dict(obs, person_hands=list(self.hands)))  # type: ignore[arg-type]


def test_the_hand_waits_above_the_region_while_a_person_hand_is_there():
    rig = make_rig()
    task = PickPlaceTask("box", BOX_HALF, rig.scene.region, TASK)
    skill = _Hands(PickPlaceSkill(task, SkillConfig(workspace=rig.scene.workspace)))
    rig.loop.start(skill)  # type: ignore[arg-type]
    for _ in range(600):
        assert rig.loop.tick(skill, TASK) is None  # type: ignore[arg-type]
        if skill.skill.phase == "lower":
            break
    centre = np.array(rig.scene.region.centre)
    skill.hands = [centre + [0.05, 0.05, 0.1]]  # a hand beside the spot
    z0 = Pose.from_vector(rig.loop.observe(TASK)["ee_pose"]).position[2]
    for _ in range(60):  # 3 s
        assert rig.loop.tick(skill, TASK) is None  # type: ignore[arg-type]
    z = Pose.from_vector(rig.loop.observe(TASK)["ee_pose"]).position[2]
    assert skill.skill.phase == "lower" and z > z0 - 0.02  # it stopped, within the OSC's lag
    skill.hands = [centre + [0.3, 0.0, 0.1]]  # the hand has gone
    outcome = None
    for _ in range(400):
        if (outcome := rig.loop.tick(skill, TASK)) is not None:  # type: ignore[arg-type]
            break
    assert outcome is not None and outcome.success, outcome
    assert rig.scene.region.contains(rig.scene.object_poses()["box"][:3])
