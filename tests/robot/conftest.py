"""Fixtures for the arm tests: the standalone scene with a controller and a loop."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from pam.robot.controller import ArmController, ControllerConfig
from pam.robot.rollout import ArmLoop
from pam.robot.scene import ArmScene, build_seeded_scene, build_test_scene


@dataclass
class Rig:
    scene: ArmScene
    controller: ArmController
    loop: ArmLoop


def make_rig(
    config: ControllerConfig | None = None, seed: int | None = None, **scene_kwargs
) -> Rig:
    """The test scene (seeded box start when ``seed`` is given) with a controller."""
    scene = build_test_scene(**scene_kwargs) if seed is None else build_seeded_scene(seed)
    config = config or ControllerConfig(workspace=scene.workspace)
    controller = ArmController(scene.model, scene.data, scene.arm, config)
    loop = ArmLoop(scene.model, scene.data, controller, scene.object_poses)
    loop.physics(50)  # let the fingers and the box settle
    return Rig(scene, controller, loop)


@pytest.fixture
def rig() -> Rig:
    return make_rig()
