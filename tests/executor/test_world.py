"""Catalogue names resolve to tabletop objects; places and contacts come from the physics."""

from __future__ import annotations

import pytest

from pam.executor.tabletop import SCENARIOS, build_tabletop
from pam.executor.world import DESTINATION_PLACE, resolve_object
from pam.memory.catalog import builtin_catalog


@pytest.mark.parametrize(
    ("scenario", "expected"),
    [
        ("scenario_a", ["cereal", "milk", "cereal", "milk", "bowl", "wet_wipe"]),
        ("scenario_b", ["medicine", "water", "medicine", "water", "coke", "coke"]),
    ],
)
def test_every_catalogue_task_names_a_tabletop_object(scenario, expected):
    names = [o.name for o in SCENARIOS[scenario]]
    assert [resolve_object(t, names) for t in builtin_catalog(scenario)] == expected


def test_an_object_the_world_lacks_resolves_to_none():
    task = builtin_catalog("scenario_b")[0]  # the medicine bottle
    assert resolve_object(task, ["cereal", "milk"]) is None


def test_places_contacts_and_destinations_come_from_the_scene():
    scene = build_tabletop()
    world = scene.world
    assert {n: world.place_of(n) for n in world.object_names()} == dict.fromkeys(
        ("cereal", "milk", "bowl", "wet_wipe"), "desk"
    )
    world.touch("bowl")
    assert world.person_contacts() == {"bowl"}
    world.touch(None)
    assert world.person_contacts() == frozenset()
    world.put("cereal", (0.30, 0.42))
    assert world.place_of("cereal") == "trash"
    world.hold("cereal")
    assert world.place_of("cereal") == "hand" and "cereal" in world.person_contacts()
    for location, place in DESTINATION_PLACE.items():
        region = world.destination(location, "milk")
        assert region is not None
        world.hold("cereal", held=False)
        world.put("milk", region.centre[:2])
        assert world.place_of("milk") == place
    assert world.destination("under the desk", "milk") is None
    # A free spot: two objects sent next to the person do not land on each other.
    world.put("milk", world.destination("next to the person", "milk").centre[:2])
    spot = world.destination("next to the person", "cereal")
    assert spot.centre[:2] != world.pose_of("milk")[:2].round(2).tolist()
    scene.close()
