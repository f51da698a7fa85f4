"""The embedded skill carries out every catalogue task through the executor."""

from __future__ import annotations

import pytest

from pam.executor.status import Phase, Refusal

from .conftest import T1, T6, make_local


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["scenario_a", "scenario_b"])
def test_each_task_of_the_catalogue_succeeds(scenario):
    failures = []
    for i in range(6):
        rig = make_local(scenario, seed=i)
        action = rig.catalog[i].action
        status = rig.local.dispatch(action, task_index=i)
        assert status.phase is Phase.ACCEPTED, status
        final = rig.local.wait(status.task_id, timeout=60)
        if final.phase is not Phase.SUCCEEDED:
            failures.append((rig.catalog[i].id, final.reason))
        rig.local.close()
        rig.scene.close()
    assert not failures


def test_a_finished_task_is_then_satisfied_and_others_stay_put():
    rig = make_local()
    done = rig.local.wait(rig.local.dispatch(T6).task_id, timeout=60)
    assert done.phase is Phase.SUCCEEDED, done
    assert rig.local.dispatch(T6).refusal is Refusal.SATISFIED
    assert rig.scene.world.place_of("cereal") == "desk"
    rig.local.close()


def test_the_person_taking_the_object_fails_the_task():
    rig = make_local()
    status = rig.local.dispatch(T1)
    rig.scene.world.hold("cereal")  # the person grabs it before the arm gets there
    final = rig.local.wait(status.task_id, timeout=60)
    assert final.phase is Phase.FAILED and "person" in final.reason
    rig.local.close()


def test_a_timeout_fails_the_task_and_holds_the_arm():
    from pam.executor.executor import Executor, ExecutorConfig
    from pam.executor.interface import skill_factory

    rig = make_local()
    rig.local.close()
    scene = rig.scene
    ex = Executor(
        rig.catalog,
        scene.world,
        scene.loop,
        skill_factory(scene.skill_config()),
        ExecutorConfig(max_task_time=1.0),
    )
    final = ex.wait(ex.dispatch(T1).task_id, timeout=60)
    assert final.phase is Phase.FAILED and final.reason == "timeout after 1 s"
    ex.close()


class _Unaware:
    """A policy that never reports an outcome, like a learned one: the executor judges."""

    stops_itself = False
    outcome = None

    def __init__(self, inner) -> None:
        self.inner = inner

    def reset(self) -> None:
        self.inner.reset()

    def act(self, observation):
        return self.inner.act(observation)


def test_a_policy_that_cannot_tell_it_is_done_succeeds_once_the_object_rests_released():
    from pam.executor.executor import Executor
    from pam.robot.skill import PickPlaceSkill

    rig = make_local()
    rig.local.close()
    scene = rig.scene
    config = scene.skill_config()
    factory = lambda task: _Unaware(PickPlaceSkill(task, config))  # noqa: E731
    with Executor(rig.catalog, scene.world, scene.loop, factory) as ex:
        final = ex.wait(ex.dispatch(T6).task_id, timeout=60)
    assert final.phase is Phase.SUCCEEDED, final
    assert scene.world.place_of("wet_wipe") == "trash"
    assert scene.controller.state().gripper_width > 0.05  # judged after the release, not before
