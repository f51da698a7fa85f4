"""The embedded skill carries out every catalogue task through the executor."""

from __future__ import annotations

import time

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


class _NoisyLabel:
    """The tabletop's world, except that the tracker reports ``name`` at ``place`` once
    the task runs (and, with ``shift``, that far away): a label flip or a real knock."""

    def __init__(self, world, name: str, place: str, shift: float = 0.0) -> None:
        self._world, self.name, self.place, self.shift = world, name, place, shift
        self.flipped = False

    def __getattr__(self, attr):
        return getattr(self._world, attr)

    def place_of(self, name: str) -> str:
        if name == self.name and self.flipped:
            return self.place
        return self._world.place_of(name)

    def pose_of(self, name: str):
        pose = self._world.pose_of(name).copy()
        if name == self.name and self.flipped:
            pose[0] += self.shift
        return pose


@pytest.mark.parametrize(("shift", "succeeds"), [(0.0, True), (0.1, False)])
def test_another_object_counts_as_disturbed_only_if_it_moved(shift, succeeds):
    """Measured live: the notebook, lying still, was reported in storage for 1.1 s during a
    cereal task, which then failed as 'disturbed other objects'."""
    from pam.executor.executor import Executor
    from pam.executor.interface import skill_factory

    rig = make_local()
    world = _NoisyLabel(rig.scene.world, "milk", "storage", shift)
    local = Executor(rig.catalog, world, rig.scene.loop, skill_factory(rig.scene.skill_config()))
    status = local.dispatch(T6)
    deadline = time.monotonic() + 30
    while local.status(status.task_id).progress < 0.1:  # running, past its first look
        assert time.monotonic() < deadline
        time.sleep(0.01)
    world.flipped = True
    final = local.wait(status.task_id, timeout=60)
    if succeeds:
        assert final.phase is Phase.SUCCEEDED, final
    else:
        assert final.phase is Phase.FAILED and "disturbed other objects: milk" in final.reason
    local.close()
    rig.scene.close()
