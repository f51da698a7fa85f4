"""Renders of the physical arm: a DeskScene posed from a LiveArm's MuJoCo state
(pam.sim.scene_mirror), against the kinematic arm the world alone gives."""

from __future__ import annotations

import numpy as np
import pytest

from pam.robot import description as desc
from pam.sim.desk import DeskSim
from pam.sim.layout import HIDDEN
from pam.sim.live_arm import LiveArm
from pam.sim.routine import Routine
from pam.sim.scene import BACK_VIEWS, DeskScene
from pam.sim.scene_mirror import SceneMirror

W, H = 96, 72
# Joints away from home (the TCP stays inside the workspace box), the hand half closed.
Q_AWAY = desc.Q_HOME + np.array([0.6, 0.25, 0.0, 0.2, 0.0, 0.0, 0.5])
WIDTH = 0.02


@pytest.fixture(scope="module")
def moved(routine_a: Routine) -> tuple[DeskSim, LiveArm]:
    """A day whose physical arm went to Q_AWAY and closed its hand to WIDTH."""
    sim = DeskSim(routine_a, seed=0, day=1)
    sim.step()
    arm = LiveArm(sim, lambda: arm.mark_active())  # physics every period
    assert arm.controller.set_joint_target(Q_AWAY, WIDTH).accepted
    while sim.time < 4.0:
        sim.step()
    assert np.abs(arm.controller.state().q - Q_AWAY).max() < 1e-3
    return sim, arm


def _arm_q(scene: DeskScene) -> np.ndarray:
    return np.array([scene.data.joint(j).qpos[0] for j in scene.arm_names.arm_joints])


def _differs(a: np.ndarray, b: np.ndarray) -> int:
    """Pixels that differ visibly between two renders."""
    return int((np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 30).sum())


def test_the_mirror_poses_the_arm_fingers_and_objects_as_the_physics_has_them(moved) -> None:
    sim, arm = moved
    scene = DeskScene(sim.routine.objects, W, H)
    SceneMirror(scene, arm.model).apply(sim.world, arm.data)
    np.testing.assert_array_equal(_arm_q(scene), arm.controller.state().q)
    fingers = [scene.data.joint(j).qpos[0] for j in scene.arm_names.finger_joints]
    assert sum(fingers) == pytest.approx(arm.controller.state().gripper_width, abs=1e-6)
    assert sum(fingers) == pytest.approx(WIDTH, abs=2e-3)
    tcp = arm.desk.arm.tcp_site
    np.testing.assert_allclose(
        scene.data.site(tcp).xpos, arm.data.site(tcp).xpos, atol=1e-9
    )  # same mount, same chain: the copied joints put the hand where the physics has it
    for name in sim.world.objects:
        if sim.world.place_of(name) == "gone":  # parked out of the live desk; hidden here
            np.testing.assert_allclose(scene.data.body(name).xpos, HIDDEN)
        else:  # centre and orientation (the live desk turns objects for the grasp)
            np.testing.assert_allclose(
                scene.data.body(name).xpos, arm.data.body(name).xpos, atol=1e-4
            )
            np.testing.assert_allclose(
                scene.data.body(name).xquat, arm.data.body(name).xquat, atol=1e-4
            )


def test_renders_show_the_physical_arm_not_the_kinematic_one(moved) -> None:
    sim, arm = moved
    physical, kinematic = DeskScene(sim.routine.objects, W, H), DeskScene(sim.routine.objects, W, H)
    SceneMirror(physical, arm.model).apply(sim.world, arm.data)
    kinematic.update(sim.world)  # the arm solved for the same TCP point, hand down, open
    assert np.abs(_arm_q(kinematic) - _arm_q(physical)).max() > 0.2
    for view in BACK_VIEWS:
        assert _differs(physical.render(view), kinematic.render(view)) > 100
    assert _differs(physical.render_wrist(), kinematic.render_wrist()) > 1000
    physical.close()
    kinematic.close()


def test_an_object_the_physics_moved_is_rendered_where_it_is(moved) -> None:
    sim, arm = moved
    scene = DeskScene(sim.routine.objects, W, H)
    mirror = SceneMirror(scene, arm.model)
    mirror.apply(sim.world, arm.data)
    before = scene.render("left_back")
    name = "cereal"
    assert sim.world.place_of(name) == "storage"
    j = arm.model.joint(name)
    saved = arm.data.qpos.copy()
    try:  # as if the gripper had carried it 25 cm: the world model has not moved it
        arm.data.qpos[j.qposadr[0] : j.qposadr[0] + 2] += (0.2, 0.15)
        mirror.apply(sim.world, arm.data)
        moved_to = scene.data.body(name).xpos.copy()
        after = scene.render("left_back")
    finally:
        arm.data.qpos[:] = saved
    np.testing.assert_allclose(moved_to[:2] - sim.world.position(name)[:2], (0.2, 0.15), atol=0.02)
    assert _differs(before, after) > 50
    scene.close()
