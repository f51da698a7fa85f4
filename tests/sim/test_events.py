"""Scene events: paraphrased captions and seeded perception noise."""

from __future__ import annotations

import pytest

from pam.sim.desk import DeskSim
from pam.sim.events import PARAPHRASES, PerceptionNoise
from pam.sim.routine import Routine


def _events(routine: Routine, seed: int, noise: PerceptionNoise | None = None):
    sim = DeskSim(routine, "day1", seed, noise=noise)
    perceived = []
    while not sim.done:
        perceived.extend(sim.step())
    res = sim.result()
    return res.true_events, perceived + res.events[len(perceived) :]


def test_every_kind_has_several_paraphrases() -> None:
    assert all(len(set(v)) >= 3 for v in PARAPHRASES.values())


def test_captions_vary_across_seeds_but_kinds_do_not(routine_a: Routine) -> None:
    (a, _), (b, _) = _events(routine_a, 1), _events(routine_a, 2)
    assert [e.kind for e in a] == [e.kind for e in b]
    assert [e.caption for e in a] != [e.caption for e in b]
    kinds = {e.kind for e in a}
    assert {"enter", "place", "sit_down", "pour_start", "pour_end", "type_start", "leave"} <= kinds
    pour = next(e for e in a if e.kind == "pour_start")
    assert pour.objects == ("cereal", "bowl") and "cereal" in pour.caption


def test_no_noise_means_perceived_equals_true(routine_a: Routine) -> None:
    true, perceived = _events(routine_a, 3)
    assert perceived == true


def test_noise_is_seeded_and_does_what_it_says(routine_a: Routine) -> None:
    true, _ = _events(routine_a, 4)
    _, none = _events(routine_a, 4, PerceptionNoise(miss=1.0))
    assert none == []
    _, late = _events(routine_a, 4, PerceptionNoise(late=1.0, late_max_s=2.0))
    assert len(late) == len(true)
    for p in late:  # each one is a true event, reported 0..2 s after it happened
        assert any(
            t.kind == p.kind and t.caption == p.caption and 0 < p.time - t.time <= 2.0 + 1e-9
            for t in true
        )
    noisy = PerceptionNoise(miss=0.2, late=0.3, spurious_per_min=6.0)
    _, n1 = _events(routine_a, 4, noisy)
    _, n2 = _events(routine_a, 4, noisy)
    assert n1 == n2
    kept = [e for e in n1 if (e.kind, e.objects) in {(t.kind, t.objects) for t in true}]
    assert len(n1) > len(kept), "spurious events are reported"
    assert len(kept) < len(true) + 5


def test_noise_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="miss must be a probability"):
        PerceptionNoise(miss=1.5)
    with pytest.raises(ValueError, match="spurious_per_min must be >= 0"):
        PerceptionNoise(spurious_per_min=-1)
