"""After a task it gave up with an empty gripper, the arm goes back to its home pose."""

from __future__ import annotations

import numpy as np
import pytest

from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.interface import skill_factory
from pam.executor.status import Phase
from pam.executor.tabletop import build_tabletop
from pam.memory.catalog import builtin_catalog
from pam.robot import description as desc

from .conftest import T1


def _interrupted(withdraw: bool) -> tuple[str, np.ndarray, np.ndarray]:
    """T1 run until the hand descends to the cereal, then the person touches the cereal:
    the task's reason, and the arm's joints and TCP position once the executor is idle."""
    scene = build_tabletop(seed=0)
    policies = skill_factory(scene.skill_config())
    config = ExecutorConfig(withdraw=withdraw)
    ex = Executor(builtin_catalog("scenario_a"), scene.world, scene.loop, policies, config)
    home_tcp = scene.controller.state().ee_pose.position.copy()
    stream = ex.watch()
    try:
        task = ex.dispatch(T1)
        for status in stream:
            if status.phase is Phase.RUNNING and status.progress >= 0.15:  # descending
                scene.world.touch("cereal")
                break
        final = ex.wait(task.task_id, timeout=120)
        state = scene.controller.state()
        return final.reason, state.q, state.ee_pose.position - home_tcp
    finally:
        stream.close()
        ex.close()
        scene.close()


@pytest.mark.parametrize("withdraw", [True, False])
def test_a_task_the_person_interrupts_leaves_the_arm_home_not_at_the_object(withdraw) -> None:
    reason, q, from_home = _interrupted(withdraw)
    assert reason.startswith("the person took or touched the cereal (")
    if withdraw:
        assert np.linalg.norm(from_home) < 0.01
        assert np.abs(q - desc.Q_HOME).max() < 0.1  # the home posture, elbow included
    else:  # held where it gave up: low, at the cereal
        assert np.linalg.norm(from_home) > 0.2


def test_an_object_the_person_takes_once_the_hand_let_go_of_it_was_handed_over() -> None:
    """Taken as the gripper opens at its destination (its place is then 'hand', not the
    destination), the object was delivered: the task succeeds; it is not one the person
    took from the robot."""
    scene = build_tabletop(seed=0)
    policies = skill_factory(scene.skill_config())
    ex = Executor(builtin_catalog("scenario_a"), scene.world, scene.loop, policies)
    stream = ex.watch()
    try:
        task = ex.dispatch(T1)
        for status in stream:
            if status.phase is Phase.RUNNING and status.progress >= 0.85:  # letting go
                scene.world.hold("cereal")
                break
        final = ex.wait(task.task_id, timeout=120)
        assert final.phase is Phase.SUCCEEDED, final.reason
    finally:
        stream.close()
        ex.close()
        scene.close()
