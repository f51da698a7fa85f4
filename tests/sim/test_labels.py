"""Labels agree with the logs (expectations derived from the logs), and Table 2's shape."""

from __future__ import annotations

import pytest

from pam.sim.annotation import NO_ACT, label_counts
from pam.sim.desk import DayResult, DeskSim
from pam.sim.routine import PERSON_KIND_FOR_PLACE, Routine, RoutineError, load_routine


def _day(routine: Routine, variant: str, seed: int = 0) -> tuple[DeskSim, DayResult]:
    sim = DeskSim(routine, variant, seed)
    return sim, sim.run()


@pytest.mark.parametrize(
    ("name", "variant"),
    [(n, v) for n in ("routine_a", "routine_b", "routine_c") for v in ("day1", "day3", "day5")]
    + [("routine_a", "pill_before_eating"), ("routine_b", "water_first")]
    + [("routine_c", "juice_first")],
)
def test_labels_agree_with_action_log_and_states(name: str, variant: str, request) -> None:
    routine: Routine = request.getfixturevalue(name)
    sim, res = _day(routine, variant, seed=11)
    rules = {r.task_id: r for r in res.plan.rules}
    places = sim.place_timeline()
    person = [a for a in res.actions if a.actor == "person" and a.kind not in ("skip", "wait")]
    for occ in res.occurrences:
        rule = rules[occ.task_id]
        # It opened at an action of the log that the rule names ...
        opened = [
            a
            for a in person
            if a.kind == rule.start.kind
            and (rule.start.object is None or rule.start.object in a.objects)
        ]
        starts = {a.t_start if rule.start.at == "start" else a.t_end for a in opened}
        assert occ.appropriate_from in starts
        # ... and the person completed it with their own action (or left without doing it).
        if occ.done_by == "person":
            own = [
                a
                for a in person
                if a.kind == PERSON_KIND_FOR_PLACE[rule.destination] and rule.object in a.objects
            ]
            assert any(
                a.t_start == occ.appropriate_until and a.t_end == occ.person_done for a in own
            )
        else:
            leave = [a.t_start for a in person if a.kind == "leave"]
            assert occ.done_by is None and occ.appropriate_until in leave + [res.end_time + 1]
        # The object was not at the task's destination while the task was appropriate.
        assert places.at(rule.object, occ.appropriate_from) != rule.destination
    assert {o.task_id for o in res.occurrences} == {t.id for t in routine.catalog}, (
        "every task occurs"
    )
    # Every frame's label is a window open at that time, and NO_ACT frames are outside all windows.
    for i, label in enumerate(res.labels):
        t = i / res.fps
        open_ids = {
            o.task_id for o in res.occurrences if o.appropriate_from <= t < o.appropriate_until
        }
        if label == NO_ACT:
            assert not open_ids
        else:
            assert label in open_ids
    # A task frame shows a scene consistent with the task: e.g. 'cereal -> person' while it is stored.
    for i, label in enumerate(res.labels):
        if label != NO_ACT:
            state = sim.states[round(i * routine.tick_hz / res.fps)]
            where = {o["name"]: o["place"] for o in state["objects"]}
            assert where[rules[label].object] != rules[label].destination


def test_scenario_a_has_the_shape_of_table_2(routine_a: Routine) -> None:
    totals = dict.fromkeys(routine_a.catalog.labels, 0)
    for d in range(1, 6):
        _, res = _day(routine_a, routine_a.day_variant(d), seed=d)
        counts = label_counts(res.labels, routine_a.catalog)
        assert 200 <= res.n_frames <= 290
        assert 0.4 <= counts[NO_ACT] / res.n_frames <= 0.72
        assert all(counts[t.id] > 0 for t in routine_a.catalog), counts
        for k, v in counts.items():
            totals[k] += v
    # Proportions as in Table 2 (totals 47/113/26/89/110/88 of 1,200): T2, T5 large; T3 the smallest.
    tasks = {k: v for k, v in totals.items() if k != NO_ACT}
    assert min(tasks, key=tasks.get) == "T3"
    assert tasks["T2"] > tasks["T1"] and tasks["T5"] > tasks["T1"]


def test_scenario_b_has_every_task_every_day(routine_b: Routine) -> None:
    for d in range(1, 6):
        _, res = _day(routine_b, routine_b.day_variant(d), seed=d)
        counts = label_counts(res.labels, routine_b.catalog)
        assert all(counts[t.id] > 0 for t in routine_b.catalog), counts
        assert 0.4 <= counts[NO_ACT] / res.n_frames <= 0.8


def test_scenario_c_asks_for_other_help_the_second_time(routine_c: Routine) -> None:
    """The same action, twice a day, opens a different task each time (``occurrence``)."""
    for d in range(1, 6):
        _, res = _day(routine_c, routine_c.day_variant(d), seed=d)
        counts = label_counts(res.labels, routine_c.catalog)
        assert all(counts[t.id] > 0 for t in routine_c.catalog), counts
        opens = [a.t_end for a in res.actions if a.kind == "open" and "notebook" in a.objects]
        closes = [a.t_end for a in res.actions if a.kind == "close" and "notebook" in a.objects]
        assert len(opens) == len(closes) == 2
        start = {o.task_id: o.appropriate_from for o in res.occurrences}
        assert (start["T1"], start["T4"]) == (opens[0], opens[1])
        assert (start["T2"], start["T6"]) == (closes[0], closes[1])


def test_occurrence_and_once_together_are_refused(tmp_path, raw_a, write_routine) -> None:
    raw_a["annotations"]["T1"]["once"] = True
    raw_a["annotations"]["T1"]["occurrence"] = 2
    with pytest.raises(RoutineError, match=r"annotations\.T1\.occurrence"):
        load_routine(write_routine(tmp_path, raw_a))


def test_routine_change_moves_the_cereal_window_after_the_pill(routine_a: Routine) -> None:
    _, res = _day(routine_a, "pill_before_eating")
    t1 = next(o for o in res.occurrences if o.task_id == "T1")
    put_back_pill = next(a for a in res.actions if a.kind == "put_back" and "medicine" in a.objects)
    assert t1.appropriate_from == put_back_pill.t_end


def test_a_task_can_occur_twice(tmp_path, tiny_doc, write_routine) -> None:
    """The cup is used, put back, fetched and used again: 'cup -> storage' is appropriate twice."""
    steps = tiny_doc["phases"][0]["steps"]
    again = [
        dict(s, id=s["id"] + "_again")
        for s in steps
        if s["id"] in ("fetch", "drink", "rest", "back")
    ]
    steps[-1:-1] = again
    routine = load_routine(write_routine(tmp_path, tiny_doc))
    sim, res = _day(routine, "base")
    t2 = [o for o in res.occurrences if o.task_id == "T2"]
    drinks = [a for a in res.actions if a.kind == "drink"]
    backs = [a for a in res.actions if a.kind == "put_back"]
    assert [o.appropriate_from for o in t2] == [a.t_end for a in drinks]
    assert [o.person_done for o in t2] == [a.t_end for a in backs]
    assert all(o.done_by == "person" for o in t2)
