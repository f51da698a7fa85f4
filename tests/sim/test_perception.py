"""The simulated perception module: caption banks as data, event noise, the tracker's noise."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from pam.sim.captions import (
    KINDS,
    CaptionBankError,
    Captioner,
    load_caption_bank,
    parse_caption_bank,
)
from pam.sim.desk import DeskSim
from pam.sim.perception import Perception, PerceptionNoise, StateTracker
from pam.sim.routine import Routine

HELDOUT = Path(__file__).resolve().parents[1] / "data" / "heldout"


def _events(routine: Routine, seed: int, perception: Perception | None = None):
    sim = DeskSim(routine, "day1", seed, perception=perception)
    perceived = []
    while not sim.done:
        perceived.extend(sim.step())
    res = sim.result()
    return res.true_events, perceived + res.events[len(perceived) :], sim


def test_the_shipped_bank_has_several_phrasings_per_kind() -> None:
    bank = load_caption_bank("default")
    assert set(bank.templates) == set(KINDS)
    assert all(len(set(v)) >= 3 for v in bank.templates.values())


def test_captions_vary_across_seeds_but_kinds_do_not(routine_a: Routine) -> None:
    (a, _, _), (b, _, _) = _events(routine_a, 1), _events(routine_a, 2)
    assert [e.kind for e in a] == [e.kind for e in b]
    assert [e.caption for e in a] != [e.caption for e in b]
    kinds = {e.kind for e in a}
    assert {"enter", "place", "sit_down", "pour_start", "pour_end", "type_start", "leave"} <= kinds
    pour = next(e for e in a if e.kind == "pour_start")
    assert pour.objects == ("cereal", "bowl") and "cereal" in pour.caption


def test_no_noise_means_perceived_equals_true(routine_a: Routine) -> None:
    true, perceived, sim = _events(routine_a, 3)
    assert perceived == true
    # ... and the tracker reports the true places, contacts and posture.
    for truth, seen in zip(sim.states, sim.perceived_states, strict=True):
        assert {o["name"]: o["place"] for o in truth["objects"]} == seen.places
        assert truth["person"]["posture"] == seen.posture
        assert not seen.activity  # the tracker does not know what the person means to do


def test_event_noise_is_seeded_and_does_what_it_says(routine_a: Routine) -> None:
    true, _, _ = _events(routine_a, 4)
    _, none, _ = _events(routine_a, 4, Perception(PerceptionNoise(miss=1.0)))
    assert none == []
    _, late, _ = _events(routine_a, 4, Perception(PerceptionNoise(late=1.0, late_max_s=2.0)))
    assert len(late) == len(true)
    for p in late:  # each one is a true event, reported 0..2 s after it happened
        assert any(
            t.kind == p.kind and t.caption == p.caption and 0 < p.t - t.t <= 2.0 + 1e-9
            for t in true
        )
    noisy = Perception(PerceptionNoise(miss=0.2, late=0.3, spurious_per_min=6.0))
    _, n1, _ = _events(routine_a, 4, noisy)
    _, n2, _ = _events(routine_a, 4, noisy)
    assert n1 == n2
    kept = [e for e in n1 if (e.kind, e.objects) in {(t.kind, t.objects) for t in true}]
    assert len(n1) > len(kept), "spurious events are reported"
    assert len(kept) < len(true) + 5


def test_tracker_noise_sees_changes_late_and_glitches(routine_a: Routine) -> None:
    noise = PerceptionNoise(state_late=1.0, state_late_max_s=1.5, glitch_per_min=30.0)
    _, _, sim = _events(routine_a, 5, Perception(noise))
    late = wrong = 0
    for truth, seen in zip(sim.states, sim.perceived_states, strict=True):
        for o in truth["objects"]:
            got = seen.object(o["name"])
            if got is None or got.place != o["place"]:
                wrong += 1
            elif got.touched != o["touched_by_person"]:
                late += 1
    n = len(sim.states) * len(sim.states[0]["objects"])
    assert 0 < wrong / n < 0.2 and late > 0  # mostly right, sometimes wrong or late
    # Every change is seen at most state_late_max_s late (glitches aside, which are short).
    again = [s.places for s in _events(routine_a, 5, Perception(noise))[2].perceived_states]
    assert again == [s.places for s in sim.perceived_states]  # seeded


def test_caption_only_perception_reports_text_alone(routine_a: Routine) -> None:
    true, perceived, _ = _events(routine_a, 6, Perception(structured=False))
    assert [e.caption for e in perceived] == [e.caption for e in true]
    assert all(e.kind == "" and e.actor == "" and e.objects == () for e in perceived)


def test_a_bank_file_swaps_the_wording(routine_a: Routine, tmp_path: Path) -> None:
    data = yaml.safe_load(Path(load_caption_bank("default").source).read_text())
    data["name"] = "shouty"

    def shout(t: str) -> str:  # upper case outside the placeholders
        return "".join(p if p.startswith("{") else p.upper() for p in re.split(r"(\{\w+\})", t))

    data["kinds"] = {k: [shout(t) for t in v] for k, v in data["kinds"].items()}
    path = tmp_path / "shouty.yaml"
    path.write_text(yaml.safe_dump(data))
    true, _, _ = _events(routine_a, 1, Perception(captions=str(path)))
    assert all(e.caption.startswith(("PERSON", "SOMEONE", "THE", "ROBOT")) for e in true)
    assert Perception(captions=str(path)).to_json()["captions"] == "shouty"


def test_the_heldout_bank_is_a_valid_bank() -> None:
    banks = list(HELDOUT.glob("captions_*.yaml"))
    assert banks, "tests/data/heldout holds a second caption bank"
    for path in banks:
        assert set(load_caption_bank(str(path)).templates) == set(KINDS)


def test_bad_banks_name_every_problem(tmp_path: Path) -> None:
    good = yaml.safe_load(Path(load_caption_bank("default").source).read_text())
    bad = {**good, "kinds": {**good["kinds"], "sit_down": [], "teleport": ["x"]}}
    bad["kinds"]["leave"] = ["Person leaves {where}"]
    del bad["kinds"]["stand_up"]
    with pytest.raises(CaptionBankError) as err:
        parse_caption_bank(bad, source="b.yaml")
    text = str(err.value)
    for field in ("kinds.sit_down", "kinds.teleport", "kinds.leave[0]", "kinds.stand_up"):
        assert field in text
    garbled = tmp_path / "g.yaml"
    garbled.write_bytes(b"kinds: [unclosed\n\x00")
    with pytest.raises(CaptionBankError, match="g.yaml"):
        load_caption_bank(str(garbled))
    with pytest.raises(CaptionBankError, match="shipped: default"):
        load_caption_bank("no_such_bank")


def test_aliases_name_objects_when_the_bank_says_so() -> None:
    bank = load_caption_bank("default")
    aliased = type(bank)(**{**bank.__dict__, "alias_rate": 1.0})
    c = Captioner("s", aliased, {"milk": ("milk carton",)})
    assert "milk carton" in c.caption("put_back", ("milk",))


def test_tracker_reports_every_change_of_a_quiet_scene() -> None:
    tracker = StateTracker(PerceptionNoise(), "seed")
    obj = {"name": "jug", "place": "desk", "touched_by_person": False, "state": ""}
    state = {"time": {"day": 1, "t_s": 0.0}, "person": {"posture": "seated"}, "objects": [obj]}
    assert tracker.observe(state, 0.1).places == {"jug": "desk"}
    moved = {**state, "objects": [{**obj, "place": "hand", "touched_by_person": True}]}
    seen = tracker.observe({**moved, "time": {"day": 1, "t_s": 0.1}}, 0.1)
    assert seen.holding == ("jug",) and seen.held == {"jug"}


def test_noise_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="miss must be a probability"):
        PerceptionNoise(miss=1.5)
    with pytest.raises(ValueError, match="spurious_per_min must be in"):
        PerceptionNoise(spurious_per_min=-1)
    with pytest.raises(ValueError, match="state_late_max_s"):
        PerceptionNoise(state_late_max_s=0)
