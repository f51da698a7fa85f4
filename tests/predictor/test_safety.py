"""The hard safety rules, whatever the backend predicted."""

from __future__ import annotations

import pytest

from pam.memory import builtin_catalog
from pam.predictor import Prediction, SafetyFilter, SceneFacts

CAT = builtin_catalog("scenario_a")  # 0 cereal->person, 1 milk->person, 2 cereal->storage,
# 3 milk->storage, 4 bowl->storage, 5 wet wipe->trash
SAFETY = SafetyFilter(CAT)


def _p(index: int) -> Prediction:
    return Prediction("obs", "why", index)


def test_no_act_is_never_dispatched_and_never_vetoed():
    d = SAFETY.check(Prediction.no_act(), SceneFacts())
    assert (d.dispatch, d.veto) == (False, None)


def test_a_clear_task_is_dispatched():
    d = SAFETY.check(_p(1), SceneFacts(places={"milk": "storage"}))
    assert (d.dispatch, d.veto, d.prediction.task_index) == (True, None, 1)


def test_never_act_on_a_held_object():
    d = SAFETY.check(_p(2), SceneFacts(held=frozenset({"cereal"}), places={"cereal": "desk"}))
    assert not d.dispatch
    assert d.veto == "the person is holding or touching the cereal"
    assert d.prediction.task_index == 2  # the model's choice stays in the log


def test_held_by_alias_or_by_place_hand():
    assert SAFETY.check(_p(0), SceneFacts(held=frozenset({"Cereal Bag"}))).veto is not None
    assert SAFETY.check(_p(1), SceneFacts(places={"milk": "hand"})).veto is not None
    # holding the milk does not block the cereal
    assert SAFETY.check(_p(0), SceneFacts(held=frozenset({"milk"}))).dispatch


@pytest.mark.parametrize(
    ("index", "obj", "place"),
    [(0, "cereal", "near_person"), (3, "milk", "storage"), (5, "used wet wipe", "trash")],
)
def test_object_already_at_its_destination(index, obj, place):
    d = SAFETY.check(_p(index), SceneFacts(places={obj: place}))
    assert not d.dispatch
    assert d.veto == f"the {obj} is already {CAT[index].location}"


def test_same_task_while_running_but_another_task_is_fine():
    assert SAFETY.check(_p(1), SceneFacts(running_task=1)).veto == "T2 is already running"
    assert SAFETY.check(_p(3), SceneFacts(running_task=1)).dispatch


def test_object_not_in_the_scene():
    assert (
        SAFETY.check(_p(4), SceneFacts(places={"bowl": "gone"})).veto
        == "the bowl is not in the scene"
    )


def test_unknown_objects_block_nothing_and_bad_places_are_rejected():
    assert SAFETY.check(_p(4), SceneFacts(places={"spoon": "hand"})).dispatch
    with pytest.raises(ValueError, match="unknown places"):
        SceneFacts(places={"milk": "fridge"})
