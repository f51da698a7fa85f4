"""The lexical guard of cue matching, without the embedding model."""

from __future__ import annotations

import pytest

from pam.memory import builtin_catalog
from pam.perception import SceneEvent
from pam.predictor.cues import Vocabulary, conflict, kind_words, profile_event, profile_text

VOCAB = Vocabulary(builtin_catalog("scenario_a"), ["laptop", "wet_wipe", "spoon", "coke", "mug"])


def profile(text: str):
    return profile_text(text, VOCAB)


@pytest.mark.parametrize(
    ("cue", "caption", "why"),
    [
        ("Person opens laptop", "Person shuts the laptop", "polarity"),
        ("Person starts typing", "Person stops typing", "polarity"),
        ("Person sits down at the desk", "Person gets up from the chair", "polarity"),
        ("Person sits down at the desk", "Person walks away from the desk", "polarity"),
        ("Person sits down at the desk", "Person walks up to the desk", "polarity"),
        ("Person picks up a spoon", "Person puts down the spoon", "polarity"),
        ("Person places the used wet wipe on the desk", "Person discards the wet wipe", "polarity"),
        (
            "Person places the cereal bag on the desk",
            "Person puts the cereal back in storage",
            "polarity",
        ),
        ("Person finishes pouring cereal", "Person grabs the cereal from the shelf", "polarity"),
        ("Person finishes pouring cereal", "Person puts the cereal back in storage", "polarity"),
        ("Person lowers the mug", "Person grabs the mug", "polarity"),
        ("Person brings the spoon back down", "Person picks up a spoon", "polarity"),
        ("Person pours cereal into the bowl", "Person pours milk into the bowl", "object"),
        ("Person finishes pouring milk", "Robot puts the milk down in the storage area", "actor"),
    ],
)
def test_conflicts(cue, caption, why):
    assert conflict(profile(cue), profile(caption)) == why


@pytest.mark.parametrize(
    ("cue", "caption"),
    [
        ("Person sits down at the desk", "Person takes a seat at the desk"),
        ("Person sits down at the desk", "Person comes over and sits down"),
        ("Person finishes pouring cereal", "Person stops pouring and puts the cereal down"),
        (
            "Person places the cereal bag on the desk",
            "Person sets the cereal down in front of them",
        ),
        ("Person reaches for wet wipes", "Person takes the wet wipe"),
        ("Person opens laptop", "Person lifts the lid of the laptop"),
        ("Person throws the can in the trash", "Person drops the coke can into the trash can"),
        ("Person takes a pill", "Person swallows a pill from the medicine bottle"),
        ("Person finishes eating", "Person is done with the bowl"),
        ("Person stops drinking", "Person puts the mug down after drinking"),
        ("Person lowers the mug", "Person sets the mug down"),
        ("Person leaves the used wet wipe on the desk", "Person places the wet wipe on the desk"),
    ],
)
def test_paraphrases_pass(cue, caption):
    assert conflict(profile(cue), profile(caption)) is None


def test_profile_reads_groups_object_and_actor():
    p = profile("The robot picks up the cereal bag")
    assert p.groups == {"take"} and p.first_object == "cereal" and p.by_robot
    assert profile("Person takes a seat").groups == {"sit"}
    assert profile("Person leaves the desk").groups == {"leave"}
    assert profile("Person takes their hands off the laptop").groups == frozenset()


def test_vocabulary_maps_aliases_plurals_and_reported_names():
    v = Vocabulary(builtin_catalog("scenario_a"))
    assert v.objects_in("Person puts the milk carton next to the cereal boxes") == (
        "milk",
        "cereal",
    )
    assert v.key("wet_wipe") == "used wet wipe"  # a catalogue alias of T6's object
    assert v.objects_in("Person opens the stapler") == ()
    before = v.version
    v.add(["stapler", "paper_cup"])
    assert v.version > before
    assert v.objects_in("Person drinks from the paper cups near the stapler") == (
        "paper cup",
        "stapler",
    )


def test_structured_fields_win_over_words():
    caption = "Someone is handling something over there"  # a caption that says little
    event = SceneEvent(5.0, caption, kind="pour_end", actor="person", objects=("milk", "bowl"))
    p = profile_event(event, VOCAB)
    assert p.groups == {"stop"} and p.objects == ("milk", "bowl") and not p.by_robot
    assert kind_words("fetch_from_storage") == "fetch from storage"
    assert profile_event(SceneEvent(5.0, "The arm lifts it", actor="robot"), VOCAB).by_robot
    # A captioner's event (no structured fields) is read from its words.
    plain = profile_event(SceneEvent(5.0, "Person is done pouring the milk"), VOCAB)
    assert plain.groups == {"stop"} and plain.objects == ("milk",)
