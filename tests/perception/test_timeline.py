"""The tracker's reports, settled: segments, moves, activities and the signature of a moment."""

from __future__ import annotations

from pam.perception import ObjectSeen, SceneState
from pam.perception.timeline import Timeline


def at(t, place, touched=False, posture="seated", look=""):
    return SceneState(t=t, posture=posture, objects=(ObjectSeen("jug", place, touched, look),))


def test_settles_glitches_and_refuses_jumps_nothing_carried():
    states = [at(0, "desk"), at(0.5, "near_person"), at(0.7, "desk")]  # a 0.2 s glitch
    states += [at(t / 10, "storage") for t in range(8, 30)]  # desk -> storage, no hand: 2.2 s
    states += [at(t / 10, "desk") for t in range(30, 40)]
    tl = Timeline(states)
    assert [s.place for s in tl.segments["jug"]] == ["desk"]


def test_signature_names_what_changed_and_what_was_held():
    states = [at(t / 10, "near_person") for t in range(0, 50)]
    states += [at(t / 10, "hand", True, look="full") for t in range(50, 90)]
    states += [at(t / 10, "near_person", look="empty") for t in range(90, 140)]
    states += [at(t / 10, "near_person", posture="standing", look="empty") for t in range(140, 200)]
    tl = Timeline(states)
    assert tl.signature(5.0) == {"jug:near_person>hand", "jug:state>full", "hold:jug"}
    assert tl.signature(9.0) == {"jug:hand>near_person", "jug:state>empty", "hold:jug"}
    assert tl.signature(14.0) == {"posture>standing"}
    assert tl.signature(18.0) == frozenset()  # nothing changed, nothing held
