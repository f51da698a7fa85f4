"""The TaskExecutor contract, run against the local Executor and the gRPC client alike."""

from __future__ import annotations

import pytest

from pam.executor.status import Phase, Refusal
from pam.executor.tabletop_world import TabletopWorld

from .conftest import T1, T2, T4, Rig, phases, until_terminal


def test_a_task_runs_to_success_and_streams_each_phase(rig: Rig):
    stream = rig.api.watch()
    accepted = rig.api.dispatch(T2, task_index=1, request_id="milk-1", reason="cereal poured")
    assert (accepted.phase, accepted.task_id, accepted.task_index) == (Phase.ACCEPTED, "milk-1", 1)
    seen = until_terminal(stream, "milk-1")
    stream.close()
    assert phases(seen) == [Phase.ACCEPTED, Phase.RUNNING, Phase.SUCCEEDED], seen
    assert seen[-1].progress == 1.0 and seen[-1].reason == ""
    assert [s.progress for s in seen] == sorted(s.progress for s in seen)
    assert 5.0 < seen[-1].time - seen[0].time < 20.0  # simulated seconds
    assert rig.scene.world.place_of("milk") == "near_person"
    assert rig.api.status("milk-1") == seen[-1]  # asked: what the stream last carried
    with pytest.raises(KeyError):
        rig.api.status("no-such-task")
    # The same request id again is idempotent: the task's latest status, nothing new runs.
    again = rig.api.dispatch(T2, task_index=1, request_id="milk-1")
    assert (again.phase, again.task_id) == (Phase.SUCCEEDED, "milk-1")


def test_unknown_action_is_refused_with_a_suggestion(rig: Rig):
    status = rig.api.dispatch("Pick up the cereal and place it next to the persn.")
    assert status.phase is Phase.REFUSED and status.refusal is Refusal.UNKNOWN_ACTION
    assert f"did you mean {T1!r}" in status.reason
    other = rig.api.dispatch("Pick up the laptop and place it in the trash can.")
    assert other.refusal is Refusal.UNKNOWN_ACTION


def test_an_index_that_names_another_task_is_refused(rig: Rig):
    status = rig.api.dispatch(T1, task_index=3)
    assert status.refusal is Refusal.INDEX_MISMATCH
    assert "T4" in status.reason


def test_an_object_the_person_touches_or_holds_is_refused(rig: Rig):
    world = rig.scene.world
    assert isinstance(world, TabletopWorld)
    world.touch("cereal")
    status = rig.api.dispatch(T1)
    assert status.refusal is Refusal.PERSON_HOLDS and "cereal" in status.reason
    world.touch(None)
    world.hold("milk")
    assert rig.api.dispatch(T2).refusal is Refusal.PERSON_HOLDS
    world.hold("milk", held=False)


def test_a_task_already_satisfied_is_refused(rig: Rig):
    world = rig.scene.world
    assert isinstance(world, TabletopWorld)
    world.put("milk", (0.36, -0.40))  # into the storage corner
    status = rig.api.dispatch(T4)
    assert status.refusal is Refusal.SATISFIED
    assert status.reason == "already satisfied: the milk is already in the designated storage area"


def test_a_second_task_while_one_runs_is_refused_and_cancel_stops_the_first(rig: Rig):
    stream = rig.api.watch()
    first = rig.api.dispatch(T1)
    assert first.phase is Phase.ACCEPTED
    second = rig.api.dispatch(T2)
    assert second.refusal is Refusal.BUSY and first.task_id in second.reason
    cancelled = rig.api.cancel(first.task_id)
    assert cancelled.phase is Phase.CANCELLED
    assert phases(until_terminal(stream, first.task_id))[-1] is Phase.CANCELLED
    stream.close()
    # Cancelling a finished task returns its terminal status; an unknown id is a KeyError.
    assert rig.api.cancel(first.task_id).phase is Phase.CANCELLED
    with pytest.raises(KeyError):
        rig.api.cancel("no-such-task")
    # The executor is free again.
    third = rig.api.dispatch(T2)
    assert third.phase is Phase.ACCEPTED
    assert rig.api.cancel(third.task_id).phase is Phase.CANCELLED


def test_a_refused_request_id_is_checked_afresh_and_watch_after_close_ends(rig: Rig):
    world = rig.scene.world
    assert isinstance(world, TabletopWorld)
    world.hold("milk")
    assert rig.api.dispatch(T2, request_id="r1").refusal is Refusal.PERSON_HOLDS
    world.hold("milk", held=False)
    accepted = rig.api.dispatch(T2, request_id="r1")
    assert accepted.phase is Phase.ACCEPTED
    assert rig.api.cancel("r1").phase is Phase.CANCELLED
    rig.local.close()
    stream = rig.local.watch()
    assert stream.get(timeout=1) is None
    assert rig.local.dispatch(T1).refusal is Refusal.CLOSED
