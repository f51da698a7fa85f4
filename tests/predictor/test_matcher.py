"""The trigger matcher with the real sentence-embedding model (loaded once per session).

The labelled pairs below set ``DEFAULT_THRESHOLD``; ``scores`` prints their distributions:
    HF_HUB_OFFLINE=1 .venv/bin/python tests/predictor/test_matcher.py
"""

from __future__ import annotations

import numpy as np
import pytest

from pam.memory import FsmMemory, ListMemory, Rule, State, Transition, builtin_catalog
from pam.perception import SceneEvent
from pam.predictor.cues import Vocabulary, conflict, profile_text
from pam.predictor.matcher import DEFAULT_THRESHOLD, VETOED, Embedder, TriggerMatcher, shared_model

VOCAB = Vocabulary(builtin_catalog("scenario_a"), ["spoon", "laptop", "coke", "water", "pill"])


def profile(text: str):
    return profile_text(text, VOCAB)


def events(captions: list[str]) -> list[SceneEvent]:
    """Captions as a plain captioner reports them (no kind, actor or objects)."""
    return [SceneEvent(float(i), c) for i, c in enumerate(captions)]


# (memory-style cue, caption) pairs that must match: paraphrases.
PARAPHRASES = [
    ("Person sits down at the desk", "The person takes a seat at the desk"),
    ("Person finishes pouring cereal", "The person is done pouring the cereal"),
    ("Person places a bowl on the desk", "The person puts the bowl down on the desk"),
    ("Person pours cereal into the bowl", "The person is pouring cereal into a bowl"),
    ("Person picks up a spoon", "The person grabs the spoon"),
    ("Person opens laptop", "The person opens the laptop computer"),
    ("Person starts typing", "The person begins typing on the keyboard"),
    ("Person closes laptop", "The person shuts the laptop"),
    ("Person puts down the spoon", "The person sets the spoon down"),
    ("Person finishes pouring milk", "The person has finished pouring the milk"),
    (
        "Person places the milk bottle on the desk",
        "The person sets the milk bottle down on the desk",
    ),
    ("Person places the cereal bag on the desk", "The person puts the bag of cereal on the desk"),
    ("Person finishes wiping", "The person is done wiping their hands"),
    ("Person places the used wet wipe on the desk", "The person drops the used wipe onto the desk"),
    ("Person reaches for wet wipes", "The person reaches toward the wet wipes"),
    ("Person finishes eating", "The person has finished their meal"),
    ("Person throws the can in the trash", "The person tosses the can into the trash bin"),
    ("Person drinks from the water bottle", "The person takes a sip of water from the bottle"),
    ("Person takes a pill", "The person swallows a pill"),
    ("Person leaves the desk", "The person walks away from the desk"),
    ("Person enters the room", "The person walks into the room"),
    ("Person places the empty bowl on the desk", "The person sets the empty bowl down"),
]
# Unrelated cues: must not match on the score alone.
UNRELATED = [
    ("Person sits down at the desk", "Person throws the can in the trash"),
    ("Person sits down at the desk", "The person pours milk into the bowl"),
    ("Person finishes pouring cereal", "The person starts typing on the laptop"),
    ("Person finishes pouring cereal", "The person closes the laptop"),
    ("Person places a bowl on the desk", "The person wipes their hands with a wet wipe"),
    ("Person picks up a spoon", "The person throws the wet wipe in the trash"),
    ("Person opens laptop", "The person pours cereal into the bowl"),
    ("Person starts typing", "The person takes a pill"),
    ("Person closes laptop", "The person drinks water"),
    ("Person finishes wiping", "The person sits down at the desk"),
    ("Person reaches for wet wipes", "The person opens the laptop"),
    ("Person places the milk bottle on the desk", "The person leaves the room"),
    ("Person takes a pill", "The person pours cereal into the bowl"),
    ("Person drinks from the water bottle", "The person types on the laptop"),
    ("Person throws the can in the trash", "The person sits down at the desk"),
    ("Person enters the room", "The person eats cereal with a spoon"),
    ("Person puts down the spoon", "The person opens a can of Coke"),
    ("Person finishes eating", "The person throws the wet wipe away"),
    ("Person leaves the desk", "The person pours milk"),
    ("Person opens a can of Coke", "The person puts the bowl down"),
    ("Person places the used wet wipe on the desk", "The person starts typing"),
    ("Person finishes pouring milk", "The person closes the laptop"),
    # the highest-scoring unrelated pairs found by scoring fsm_day5's cues against the bank
    ("Person opens the laptop", "Person takes a seat at the desk"),
    ("Person starts typing", "Person places the bowl on the desk"),
    ("Person places the milk bottle on the desk", "Person throws the wet wipe in the trash"),
]
# Same scene, opposite or different event: the embedding confuses them; the guard must not.
OPPOSITE = [
    ("Person sits down at the desk", "Person stands up from the desk"),
    ("Person opens laptop", "Person closes laptop"),
    ("Person finishes pouring cereal", "Person finishes pouring milk"),
    ("Person places the cereal bag on the desk", "Person places the milk bottle on the desk"),
    ("Person pours cereal into the bowl", "Person pours milk into the bowl"),
    ("Person picks up a spoon", "Person puts down the spoon"),
]
# Memory cues against wordings of the simulator's caption bank (src/pam/data/captions/).
SIM_PARAPHRASES = [
    ("Person sits down at the desk", "Person settles into the chair"),
    ("Person sits down at the desk", "Person takes a seat at the desk"),
    ("Person finishes pouring cereal", "Person stops pouring and puts the cereal down"),
    ("Person finishes pouring cereal", "Person is done pouring the cereal"),
    ("Person places the cereal bag on the desk", "Person sets the cereal down in front of them"),
    ("Person places a bowl on the desk", "Person puts the bowl down on the desk"),
    ("Person finishes pouring milk", "Person is done pouring the milk"),
    ("Person opens laptop", "Person flips the laptop open"),
    ("Person opens laptop", "Person lifts the lid of the laptop"),
    ("Person starts typing", "Person begins working on the laptop"),
    ("Person starts typing", "Person types on the laptop"),
    ("Person closes laptop", "Person folds the laptop closed"),
    ("Person finishes wiping", "Person is done wiping their mouth"),
    ("Person finishes eating", "Person is done with the bowl"),
    ("Person finishes eating", "Person stops eating"),
    ("Person leaves the desk", "The person exits the scene"),
    ("Person throws the can in the trash", "Person drops the coke can into the trash can"),
    ("Person picks up a spoon", "Person grabs the spoon"),
    ("Person reaches for wet wipes", "Person takes the wet wipe"),
    ("Person pours cereal into the bowl", "Person tilts the cereal over the bowl"),
]
# Opposite events worded as the simulator words them.
SIM_OPPOSITE = [
    ("Person sits down at the desk", "Person stands up"),
    ("Person sits down at the desk", "Person gets up from the chair"),
    ("Person opens laptop", "Person shuts the laptop"),
    ("Person finishes pouring cereal", "Person begins to pour the milk into the bowl"),
    ("Person starts typing", "Person stops typing"),
    ("Person places the cereal bag on the desk", "Person puts the cereal back in storage"),
    ("Person finishes eating", "Person starts eating from the bowl"),
    ("Person finishes pouring milk", "Robot puts the milk down in the storage area"),
    ("Person places the used wet wipe on the desk", "Person discards the wet wipe"),
    ("Person sits down at the desk", "Person leaves the desk"),
    ("Person sits down at the desk", "Person walks away from the desk"),
]


ROBOT_CUES = [("Person sits down at the desk", "The robot places the cereal next to the person")]


def _scores(pairs, guard: bool) -> np.ndarray:
    emb = Embedder()
    cues = emb.embed([c for c, _ in pairs])
    captions = emb.embed([c for _, c in pairs])
    scores = (cues * captions).sum(axis=1)
    if guard:
        vetoed = [conflict(profile(c), profile(k)) is not None for c, k in pairs]
        scores[np.array(vetoed)] = VETOED
    return scores


@pytest.fixture(scope="module")
def embedder() -> Embedder:
    shared_model()
    return Embedder()


def test_the_two_pairs_of_the_brief(embedder):
    sit = embedder.similarity("Person sits down at the desk", "The person takes a seat at the desk")
    pour = embedder.similarity(
        "Person finishes pouring cereal", "The person is done pouring the cereal"
    )
    trash = embedder.similarity(
        "Person sits down at the desk", "Person throws the can in the trash"
    )
    assert sit > DEFAULT_THRESHOLD and pour > DEFAULT_THRESHOLD
    assert trash < DEFAULT_THRESHOLD


@pytest.mark.parametrize("guard", [False, True])
def test_paraphrases_match_and_unrelated_cues_do_not(guard):
    pos = _scores(PARAPHRASES + SIM_PARAPHRASES, guard)
    neg = _scores(UNRELATED, guard)
    # One loose paraphrase ('Person finishes eating' / 'Person is done with the bowl', 0.48)
    # falls below: the threshold sits in the gap above the worst unrelated pair (0.47).
    assert (pos > DEFAULT_THRESHOLD).mean() >= 0.97, pos
    assert neg.max() < DEFAULT_THRESHOLD, neg


def test_the_guard_rules_out_opposite_events():
    assert (_scores(OPPOSITE + SIM_OPPOSITE + ROBOT_CUES, guard=True) == VETOED).all()
    # ... which the embedding alone does not: most score above the threshold.
    raw = _scores(OPPOSITE + SIM_OPPOSITE, guard=False)
    assert (raw > DEFAULT_THRESHOLD).mean() > 0.5


def test_rule_matches_over_a_memory(embedder):
    memory = FsmMemory(
        initial_state="prep",
        states=(
            State(
                "prep",
                rules=(
                    Rule(
                        "Person sits down at the desk or Person places a bowl on the desk",
                        "Pick up the cereal and place it next to the person.",
                    ),
                    Rule(
                        "Person finishes pouring cereal",
                        "Pick up the milk and place it next to the person.",
                    ),
                ),
                next=(Transition("work", "Person opens the laptop"),),
            ),
            State("work"),
        ),
    )
    matcher = TriggerMatcher(memory, embedder=embedder, vocab=VOCAB)
    captions = events(
        [
            "Person walks up to the desk",
            "Person takes a seat at the desk",
            "Person closes the laptop",
        ]
    )
    first, second = matcher.match_rules(captions)
    assert (first.state, first.index, first.cue, first.caption_index) == (
        "prep",
        0,
        "Person sits down at the desk",
        1,
    )
    assert first.score > DEFAULT_THRESHOLD and second.score < DEFAULT_THRESHOLD
    (opens,) = matcher.match_transitions(captions)
    assert opens.score < DEFAULT_THRESHOLD  # 'closes' is vetoed, the rest is unrelated
    assert matcher.match_rules([])[0].caption_index == -1


def test_list_memory_and_the_cache(embedder):
    memory = ListMemory(
        rules=(
            Rule(
                "Person finishes pouring cereal",
                "Pick up the milk and place it next to the person.",
            ),
        )
    )
    matcher = TriggerMatcher(memory, embedder=embedder, vocab=VOCAB)
    before = embedder.misses
    for _ in range(5):
        (m,) = matcher.match_rules(events(["Person is done pouring the cereal"]))
    assert m.state is None and m.score > DEFAULT_THRESHOLD
    assert embedder.misses - before == 1  # the caption was embedded once, the cue when set
    assert matcher.match_transitions(events(["x"])) == []


def test_lru_cache_is_bounded(embedder):
    small = Embedder(cache_size=2)
    small.embed(["a", "b", "c"])
    assert len(small._cache) == 2 and "a" not in small._cache


def _report() -> None:
    groups = {
        "paraphrases": PARAPHRASES + SIM_PARAPHRASES,
        "unrelated": UNRELATED,
        "opposite": OPPOSITE + SIM_OPPOSITE,
    }
    for name, pairs in groups.items():
        for guard in (False, True):
            s = _scores(pairs, guard)
            kept = s[s > VETOED]
            stats = (
                f"min {kept.min():.3f} median {np.median(kept):.3f} max {kept.max():.3f}"
                if kept.size
                else "-"
            )
            print(
                f"{name:12s} guard={guard!s:5s} n={len(s):2d} vetoed={int((s == VETOED).sum()):2d} {stats}"
            )


if __name__ == "__main__":
    _report()


def test_a_recorded_signature_recognises_other_words_and_tells_objects_apart(embedder):
    from pam.memory import Provenance, RuleMeta
    from pam.predictor.matcher import SIGNATURE_GAIN, with_signature

    seen = ("bowl:touch+", "hold:jug")
    meta = RuleMeta(provenance=(Provenance(1, 10.0, 20.0, cue="Pouring", signature=seen),))
    memory = ListMemory(
        rules=(Rule("Pouring", "Pick up the milk and place it next to the person.", meta=meta),)
    )
    matcher = TriggerMatcher(memory, embedder=embedder, vocab=VOCAB)
    assert matcher.has_signatures
    caption = [SceneEvent(3.0, "The occupant tips the jug so that it flows into the bowl")]
    plain = matcher.match_rules(caption)[0].score
    same = matcher.match_rules(caption, [frozenset(seen)])[0].score
    assert plain < same <= DEFAULT_THRESHOLD + SIGNATURE_GAIN
    assert same >= DEFAULT_THRESHOLD  # an ordinary match, whatever the words
    # The same words while another object is in hand: not the moment the cue was about.
    other = frozenset({"bowl:touch+", "hold:kettle"})
    assert matcher.match_rules([SceneEvent(3.0, "Pouring")], [other])[0].score == VETOED
    # Unrelated words get no help from a signature.
    assert with_signature(0.1, frozenset(seen), frozenset(seen)) == 0.1


def test_the_same_words_after_an_object_turned_into_another_state_do_not_match():
    from pam.predictor.matcher import with_signature

    emptied = frozenset({"flask:hand>near_person", "flask:state>empty"})
    opened = frozenset({"flask:hand>near_person", "flask:state>opened"})
    assert with_signature(0.9, emptied, opened) == VETOED
    assert with_signature(0.9, emptied, emptied) == 0.9
    # No change of state seen (or another object's): nothing says it was not the moment.
    assert with_signature(0.9, emptied, frozenset({"flask:hand>near_person"})) == 0.9
    assert with_signature(0.9, emptied, frozenset({"lamp:state>on"})) == 0.9


def test_a_rule_asked_for_again_by_a_later_alternative_is_as_fresh_as_that(embedder):
    """'sits down or opens the laptop', both in the window, the first worded as the cue is:
    the best match is the earlier event; with ``fresh`` the later alternative that still
    matches is the rule's event (its cue came last)."""
    rule = Rule(
        "Person sits down at the desk or Person opens the laptop",
        "Pick up the cereal and place it next to the person.",
    )
    matcher = TriggerMatcher(ListMemory(rules=(rule,)), embedder=embedder, vocab=VOCAB)
    window = events(
        [
            "Person sits down at the desk",
            "Person looks around",
            "The person opens the laptop computer",
        ]
    )
    (best,) = matcher.match_rules(window)
    (fresh,) = matcher.match_rules(window, fresh=DEFAULT_THRESHOLD)
    assert best.caption_index == 0 and best.cue == "Person sits down at the desk"
    assert fresh.caption_index == 2 and fresh.cue == "Person opens the laptop"
    assert DEFAULT_THRESHOLD <= fresh.score < best.score
    (unmatched,) = matcher.match_rules(window[:2], fresh=DEFAULT_THRESHOLD)
    assert unmatched.caption_index == 0  # the later event matches nothing: the best it is
