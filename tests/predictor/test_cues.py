"""The lexical guard of cue matching, without the embedding model."""

from __future__ import annotations

import pytest

from pam.predictor.cues import conflict, profile


@pytest.mark.parametrize(
    ("cue", "caption", "why"),
    [
        ("Person opens laptop", "Person shuts the laptop", "polarity"),
        ("Person starts typing", "Person stops typing", "polarity"),
        ("Person sits down at the desk", "Person gets up from the chair", "polarity"),
        ("Person sits down at the desk", "Person walks away from the desk", "polarity"),
        ("Person picks up a spoon", "Person puts down the spoon", "polarity"),
        ("Person places the used wet wipe on the desk", "Person discards the wet wipe", "polarity"),
        (
            "Person places the cereal bag on the desk",
            "Person puts the cereal back in storage",
            "polarity",
        ),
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
    ],
)
def test_paraphrases_pass(cue, caption):
    assert conflict(profile(cue), profile(caption)) is None


def test_profile_reads_groups_object_and_actor():
    p = profile("The robot picks up the cereal bag")
    assert p.groups == {"take"} and p.first_object == "cereal" and p.by_robot
    assert profile("Person takes a seat").groups == {"sit"}
