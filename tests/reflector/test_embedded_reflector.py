"""The embedded reflector applies appendix F's rules to what was perceived on generated days.

The tests read each day's truth (the action log) to check the memory against what really
happened; the reflector itself is only ever given ``Day.observation()``.
"""

import re
from dataclasses import replace

import pytest

from pam.day import load_day
from pam.memory import (
    FsmMemory,
    ListMemory,
    Rule,
    State,
    Transition,
    builtin_catalog,
    to_dict,
    validate,
)
from pam.perception import DayObservation, RobotOutcome, SceneEvent
from pam.perception.timeline import Timeline
from pam.reflector.embedded import EmbeddedReflector
from pam.sim.desk import DeskSim
from pam.sim.generate import generate_day, write_logs
from pam.sim.perception import REALISTIC_NOISE, Perception
from pam.sim.routine import load_routine

# The person's own actions that a catalogue task could take over, and where they end.
TAKEOVER = {
    "fetch_from_storage": "next to the person",
    "put_back": "in the designated storage area",
    "throw_away": "in the trash can",
}
PREEMPTABLE_KINDS = {"take", "fetch_from_storage", "put_back", "throw_away"}


@pytest.fixture(scope="module")
def routine():
    return load_routine("scenario_a")


@pytest.fixture(scope="module")
def day1(routine, tmp_path_factory):
    out = tmp_path_factory.mktemp("days")
    generate_day(routine, 1, 7, out)
    return load_day(out / "day_01", check_frames=False)


@pytest.fixture(scope="module")
def fsm_reflector(routine):
    return EmbeddedReflector("fsm", routine.catalog)


def performed_tasks(day) -> set[int]:
    """Catalogue tasks the person performed, straight from the (true) action log."""
    out = set()
    for a in day.truth.actions:
        if a.actor == "person" and a.kind in TAKEOVER and a.objects:
            idx = day.catalog.index_of(
                f"Pick up the {a.objects[0].replace('_', ' ')} and place it {TAKEOVER[a.kind]}."
            )
            if idx is not None:
                out.add(idx)
    return out


def test_build_mirrors_only_what_the_person_did(day1, fsm_reflector):
    r = fsm_reflector.reflect(day1.observation(), None)
    assert r.ok, r.error
    m = r.memory
    assert isinstance(m, FsmMemory)
    assert validate(to_dict(m)).ok
    tasks = {day1.catalog.index_of(rule.action) for _, rule in m.iter_rules()}
    assert None not in tasks
    performed = performed_tasks(day1)
    leftovers = tasks - performed
    # Besides what the person did, only a used-up object left on the desk (the wet wipe).
    assert all(day1.catalog[i].location == "in the trash can" for i in leftovers)
    assert performed <= tasks


def test_cues_are_valid_triggers(day1, fsm_reflector):
    m = fsm_reflector.reflect(day1.observation(), None).memory
    by_caption = {e.caption: e for e in day1.events}
    true = {(round(e.t, 1), e.kind): e for e in day1.truth.events()}
    for _, rule in m.iter_rules():
        obj = day1.catalog[day1.catalog.index_of(rule.action)].object
        for clause in rule.clauses:
            e = by_caption[clause]  # every cue is something perception reported
            assert e.actor == "person"
            assert e.kind not in PREEMPTABLE_KINDS  # the robot could not pre-empt it
            assert (round(e.t, 1), e.kind) in true  # perfect perception: a real event
            names = {o.replace("_", " ") for o in e.objects}
            in_motion = e.kind.endswith("_start") or e.kind == "take_pill"
            assert not (obj in names and in_motion), (clause, rule.action)


def test_phases_follow_the_activities(day1, fsm_reflector):
    m = fsm_reflector.reflect(day1.observation(), None).memory
    ids = m.state_ids
    assert ids[0] == m.initial_state == "arriving" and "leaving" in ids
    # One phase per object the person was busy with on the desk: the meal, the work.
    assert {"with_cereal", "with_milk", "with_bowl", "with_laptop", "with_wet_wipe"} <= set(ids)
    # The phases chain in the order they happened, each transition on a perceived event.
    captions = {e.caption for e in day1.events}
    for s in m.states:
        for t in s.next:
            assert t.to in ids and t.on in captions
    assert "with_cereal" in {t.to for t in m.state("arriving").next}
    assert not m.state("leaving").next


def test_update_broadens_and_keeps_old_cues(routine, day1, fsm_reflector, tmp_path):
    generate_day(routine, 2, 8, tmp_path)
    day2 = load_day(tmp_path / "day_02", check_frames=False)
    prior = fsm_reflector.reflect(day1.observation(), None).memory
    new = fsm_reflector.reflect(day2.observation(), prior).memory
    old_rules = {(s, r.action): r for s, r in prior.iter_rules()}
    for (s, action), r in old_rules.items():
        after = next(x for st, x in new.iter_rules() if st == s and x.action == action)
        assert set(r.clauses) <= set(after.clauses)  # nothing dropped
    assert new.n_rules >= prior.n_rules
    # A rule that fired in time on every occurrence is left alone.
    fired = tuple(
        RobotOutcome(float(t), k, day2.catalog[k].action, "dispatched")
        for k in range(6)
        for t in range(0, 400)
    )
    same = fsm_reflector.reflect(day2.observation(robot=fired, replayed=True), prior).memory
    assert sum(len(r.clauses) for _, r in same.iter_rules()) <= sum(
        len(r.clauses) for _, r in new.iter_rules()
    )


def test_feedback_is_authoritative(day1, routine):
    lst = EmbeddedReflector("list", routine.catalog)
    m = lst.reflect(day1.observation(feedback="Please don't bring me the milk."), None).memory
    assert isinstance(m, ListMemory)
    assert all("milk" not in r.action for r in m.rules)


def test_a_rule_the_person_undid_is_removed(routine, tmp_path):
    """Closed loop: the robot brings the cereal while the person works; they put it back."""
    sim = DeskSim(routine, "day1", 3, day=1)
    t_done = None
    while not sim.done:
        sim.step()
        if (
            t_done is None
            and sim.world.person.activity == "typing"
            and sim.world.place_of("cereal") == "storage"
            and sim.perform("T1").accepted
        ):
            t_done = sim.time
    assert t_done is not None
    folder = tmp_path / "day_01"
    folder.mkdir()
    write_logs(folder, routine, sim, sim.result(), 3)
    day = load_day(folder, check_frames=False)
    undo = [
        a for a in day.truth.actions if a.actor == "person" and a.reaction and a.kind == "put_back"
    ]
    assert undo and undo[0].objects == ("cereal",)  # visible in the true log
    t1 = "Pick up the cereal and place it next to the person."
    prior = FsmMemory(
        initial_state="arriving",
        states=(
            State(
                id="arriving",
                rules=(Rule("Person sits down at the desk", t1),),
                next=(Transition("with_laptop", "x"),),
            ),
            State(id="with_laptop", rules=(Rule("Person starts typing on the laptop", t1),)),
        ),
    )
    # What the robot knows: it carried T1 out then; the tracker saw the person undo it.
    robot = (RobotOutcome(t_done, 0, t1, "succeeded"),)
    new = EmbeddedReflector("fsm", routine.catalog).reflect(day.observation(robot=robot), prior)
    assert all(r.action != t1 for r in new.memory.state("with_laptop").rules)  # undone there
    assert any(r.action == t1 for r in new.memory.state("arriving").rules)  # the good one stays


def test_help_the_person_used_is_not_undone(routine, tmp_path):
    """Closed loop: the robot brings the cereal as the person sits down; they pour from it,
    then put it back as every day. That is the routine, not a refusal: the rule stays."""
    sim = DeskSim(routine, "day1", 3, day=1)
    t_done = None
    while not sim.done:
        sim.step()
        if t_done is None and sim.world.person.posture == "seated" and sim.perform("T1").accepted:
            t_done = sim.time
    assert t_done is not None
    folder = tmp_path / "day_01"
    folder.mkdir()
    write_logs(folder, routine, sim, sim.result(), 3)
    day = load_day(folder, check_frames=False)
    person = [a for a in day.truth.actions if a.actor == "person" and "cereal" in a.objects]
    kinds = [a.kind for a in person]
    assert "pour" in kinds and kinds.index("pour") < kinds.index("put_back")  # used, then away
    t1 = "Pick up the cereal and place it next to the person."
    prior = FsmMemory(
        initial_state="arriving",
        states=(State(id="arriving", rules=(Rule("Person sits down at the desk", t1),)),),
    )
    robot = (RobotOutcome(t_done, 0, t1, "succeeded"),)
    new = EmbeddedReflector("fsm", routine.catalog).reflect(day.observation(robot=robot), prior)
    assert any(r.action == t1 for r in new.memory.state("arriving").rules)


def test_another_catalogue_keeps_the_prior(day1):
    prior = ListMemory()
    r = EmbeddedReflector("list", builtin_catalog("scenario_b")).reflect(day1.observation(), prior)
    assert r.memory is prior and r.error.startswith("bad_input")


def test_noisy_captions_only_perception_still_gives_a_memory(routine, tmp_path):
    """A plain captioner (no kind, actor or objects) and a noisy tracker: the reflector
    works from the words and the tracker alone."""
    perception = Perception(REALISTIC_NOISE, structured=False)
    generate_day(routine, 1, 11, tmp_path, perception=perception)
    day = load_day(tmp_path / "day_01", check_frames=False)
    assert all(not e.kind and not e.objects for e in day.events)
    m = EmbeddedReflector("fsm", routine.catalog).reflect(day.observation(), None).memory
    tasks = {day.catalog.index_of(r.action) for _, r in m.iter_rules()}
    assert len(tasks) >= 4 and None not in tasks
    assert validate(to_dict(m)).ok


def test_timeline_settles_glitches_and_splits_holds():
    from pam.perception import ObjectSeen, SceneState

    def at(t, place, touched=False):
        return SceneState(t=t, objects=(ObjectSeen("jug", place, touched),))

    states = [at(0, "storage"), at(0.5, "desk"), at(0.7, "storage")]  # a 0.2 s glitch
    states += [at(t / 10, "hand", True) for t in range(10, 120)]  # fetched, then used
    states += [at(t / 10, "near_person") for t in range(120, 150)]
    tl = Timeline(states, {"jug": [6.0]})  # an event about the jug at 6 s ends the fetch
    assert [s.place for s in tl.segments["jug"]] == ["storage", "hand", "near_person"]
    (move,) = tl.moves("jug")
    assert (move.source, move.to) == ("storage", "near_person")
    transport, use = tl.split(move)
    assert transport == (1.0, 6.0) and use == (6.0, 12.0)
    assert [(a.name, a.start) for a in tl.activities()] == [("jug", 6.0)]


def test_every_cue_records_its_words_and_what_changed(day1, fsm_reflector):
    m = fsm_reflector.reflect(day1.observation(), None).memory
    for _, rule in m.iter_rules():
        recorded = {p.cue for p in rule.meta.provenance}
        assert set(rule.clauses) <= recorded
        assert any(p.signature for p in rule.meta.provenance)
    for s in m.states:
        for t in s.next:
            (p,) = t.meta.provenance
            assert p.cue == t.on and p.signature  # the moment the next phase began


def _all_tasks_prior(catalog) -> ListMemory:
    """One rule per catalogue task, each on a cue of its own."""
    rules = (Rule(f"Person waves {i} times", t.action) for i, t in enumerate(catalog))
    return ListMemory(rules=tuple(rules))


def _quiet_day(catalog, feedback: str) -> DayObservation:
    """A day on which nothing was perceived: only the feedback can change the memory."""
    return DayObservation(day=2, catalog=catalog, feedback=feedback)


@pytest.mark.parametrize(
    ("sentence", "removed"),
    [
        ("Please don't bring me the milk.", {"T2", "T4"}),  # every task on the object
        ("Don’t bring me the milk", {"T2", "T4"}),  # a phone's apostrophe, no full stop
        ("dont touch the cereal box!", {"T1", "T3"}),  # an alias of the cereal
        ("Never put the bowl away", {"T5"}),
        ("Stop throwing my wipe out", {"T6"}),
        ("You no longer need to clear the bowl", {"T5"}),
        ("Leave the milk alone", {"T2", "T4"}),
        ("There is no need to bring the cereal", {"T1", "T3"}),
        ("Do not bring the milk or the cereal", {"T1", "T2", "T3", "T4"}),
    ],
)
def test_feedback_sentence_forms_that_remove_rules(routine, sentence, removed):
    catalog = routine.catalog
    result = EmbeddedReflector("list", catalog).reflect(
        _quiet_day(catalog, sentence), _all_tasks_prior(catalog)
    )
    left = {catalog[catalog.index_of(r.action)].id for r in result.memory.rules}
    assert left == {t.id for t in catalog} - removed
    assert result.unused_feedback == ()
    assert all(f"feedback: remove {t} from None" in result.reasoning for t in removed)


def test_feedback_that_changes_nothing_is_reported_unused(routine):
    catalog = routine.catalog
    prior = ListMemory(rules=_all_tasks_prior(catalog).rules[:5])  # no rule for T6
    feedback = (
        "Thanks for the help today! Please bring the milk sooner.\n"
        "I'm not sure about the radio; stop throwing the wipe away. Never clear the bowl."
    )
    result = EmbeddedReflector("list", catalog).reflect(_quiet_day(catalog, feedback), prior)
    assert result.ok
    assert result.unused_feedback == (
        "Thanks for the help today",  # asks the robot to stop nothing
        "Please bring the milk sooner",  # a wish, not a request to stop
        "I'm not sure about the radio",  # names no catalogue object
        "stop throwing the wipe away",  # no rule of the memory moves the wipe
    )
    assert (
        "feedback unused (it names no object of the task catalogue): I'm not sure about the radio"
        in result.reasoning.splitlines()
    )
    tasks = {catalog[catalog.index_of(r.action)].id for r in result.memory.rules}
    assert tasks == {"T1", "T2", "T3", "T4"}  # only the bowl sentence was used


def test_no_feedback_reports_nothing(day1, routine):
    result = EmbeddedReflector("list", routine.catalog).reflect(day1.observation(), None)
    assert result.unused_feedback == () and "feedback" not in result.reasoning


def test_each_cue_records_how_long_help_stayed_useful(day1, fsm_reflector):
    """The provenance spans from the cue to the person's own move (the predictor holds a
    task that long at most); a leftover's, until the person left the desk."""
    m = fsm_reflector.reflect(day1.observation(), None).memory
    own = {
        day1.catalog.index_of(
            f"Pick up the {a.objects[0].replace('_', ' ')} and place it {TAKEOVER[a.kind]}."
        ): a.t_start
        for a in day1.truth.actions
        if a.actor == "person" and a.kind in TAKEOVER and a.objects
    }
    left = max(a.t_start for a in day1.truth.actions if a.kind in ("stand_up", "leave"))
    spans = {}
    for _, rule in m.iter_rules():
        task = day1.catalog.index_of(rule.action)
        for p in rule.meta.provenance:
            assert p.t_start_s <= p.t_end_s
            spans[task] = max(spans.get(task, 0.0), p.t_end_s)
    for task, end in spans.items():
        # Read from the tracker, which may see a move up to a few seconds off the truth.
        limit = own.get(task, left)
        assert abs(end - limit) < 8.0, (day1.catalog[task].id, end, limit)
    leftovers = [k for k in spans if k not in own]
    assert leftovers and all(spans[k] > left - 8.0 for k in leftovers)


# A sewing session written for this test: the needle is used before and after a tea break
# (another context, so another state), the biscuits before and after a sip of tea.
SEWING = """
format: pam.routine/v1
name: sewing_test
description: Sewing with a tea break.
catalog:
  name: sewing_test
  tasks:
    - {id: S1, action: Pick up the needle and place it next to the person.}
    - {id: S2, action: Pick up the biscuits and place it next to the person.}
    - {id: S3, action: Pick up the teacup and place it next to the person.}
    - {id: S4, action: Pick up the biscuits and place it in the designated storage area.}
    - {id: S5, action: Pick up the needle and place it in the designated storage area.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: needle, start: storage, shape: box, size: [0.08, 0.03, 0.02], color: [0.7, 0.7, 0.7], at: [-0.3, 0.2]}
  - {name: biscuits, start: storage, shape: box, size: [0.07, 0.1, 0.03], color: [0.8, 0.6, 0.3], at: [0.3, 0.2]}
  - {name: teacup, start: storage, shape: cylinder, size: [0.03, 0.06], color: [0.9, 0.9, 0.9], at: [0.45, 0.22]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
      - {id: fetch_needle, do: fetch_from_storage, object: needle, duration: 6}
      - {id: sew_first, do: use, object: needle, duration: 25}
  - name: tea
    steps:
      - {id: rest, do: idle, duration: 6, activity: resting}
      - {id: fetch_biscuits, do: fetch_from_storage, object: biscuits, duration: 6}
      - {id: eat_first, do: eat, object: biscuits, duration: 10}
      - {id: fetch_teacup, do: fetch_from_storage, object: teacup, duration: 6}
      - {id: sip, do: drink, object: teacup, duration: 6}
      - {id: eat_more, do: eat, object: biscuits, duration: 10}
      - {id: put_back_biscuits, do: put_back, object: biscuits, duration: 5}
  - name: sewing_again
    steps:
      - {id: sew_second, do: use, object: needle, duration: 25}
      - {id: put_back_needle, do: put_back, object: needle, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  S1: {from: {kind: sit_down}}
  S2: {from: {kind: use, object: needle, at: end}, occurrence: 1}
  S3: {from: {kind: eat, object: biscuits, at: start}, once: true}
  S4: {from: {kind: eat, object: biscuits, at: end}, occurrence: 2}
  S5: {from: {kind: use, object: needle, at: end}, occurrence: 2}
variants:
  day1: {description: The first day.}
  day2: {description: No biscuits before the tea., remove: [eat_first]}
days: [day1, day2]
"""


def test_a_phase_that_recurs_in_another_context_is_another_state(tmp_path):
    path = tmp_path / "sewing_test.yaml"
    path.write_text(SEWING)
    sewing = load_routine(path)
    generate_day(sewing, 1, 3, tmp_path)
    day = load_day(tmp_path / "day_01", check_frames=False)
    fsm = EmbeddedReflector("fsm", sewing.catalog).reflect(day.observation(), None).memory
    ids = fsm.state_ids
    # The needle before the break and after the biscuits; the biscuits before the tea and
    # after it: four states, each entered from what came before it.
    assert {"with_needle", "with_needle_after_biscuits"} <= set(ids), ids
    assert {"with_biscuits", "with_biscuits_after_teacup"} <= set(ids), ids
    assert "again, after the biscuits" in fsm.state("with_needle_after_biscuits").description
    # The phases chain in the order they happened, none entered from two contexts.
    order = ["arriving", "with_needle", "with_biscuits", "with_teacup"]
    order += ["with_biscuits_after_teacup", "with_needle_after_biscuits", "leaving"]
    for a, b in zip(order, order[1:], strict=False):
        assert [t.to for t in fsm.state(a).next] == [b], (a, fsm.state(a).next)
    # The list memory has no phases of its own: one flat list of the same tasks.
    lst = EmbeddedReflector("list", sewing.catalog).reflect(day.observation(), None).memory
    assert isinstance(lst, ListMemory)
    fsm_tasks = sorted(r.action for _, r in fsm.iter_rules())
    assert sorted(r.action for r in lst.rules) == fsm_tasks


# A thermos drunk from twice while knitting, written for this test: the same words after each
# drink ("puts the thermos down"), but only the second leaves it empty; then it is thrown out.
KNITTING = """
format: pam.routine/v1
name: knitting_test
description: Knitting with a thermos of tea.
catalog:
  name: knitting_test
  tasks:
    - {id: K1, action: Pick up the thermos and place it next to the person.}
    - {id: K2, action: Pick up the thermos and place it in the trash can.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: thermos, start: storage, shape: cylinder, size: [0.03, 0.08], color: [0.2, 0.5, 0.3], at: [0.3, 0.2]}
  - {name: yarn, start: near_person, shape: box, size: [0.06, 0.06, 0.05], color: [0.9, 0.3, 0.5], at: [0.1, 0.05]}
  - {name: phone, start: near_person, shape: box, size: [0.035, 0.07, 0.005], color: [0.1, 0.1, 0.1], at: [-0.2, 0.05]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
      - {id: open_yarn, do: open, object: yarn, duration: 2}
  - name: knitting
    steps:
      - {id: fetch_thermos, do: fetch_from_storage, object: thermos, duration: 6}
      - {id: sip_first, do: drink, object: thermos, duration: 5, sets: {thermos: opened}}
      - {id: knit_first, do: use, object: yarn, duration: 25}
      - {id: sip_last, do: drink, object: thermos, duration: 5, sets: {thermos: empty}}
      - {id: knit_more, do: use, object: yarn, duration: 20}
      - {id: throw_thermos, do: throw_away, object: thermos, duration: 5}
      - {id: knit_last, do: use, object: yarn, duration: 15}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  K1: {from: {kind: sit_down}}
  K2: {from: {kind: drink, object: thermos, state: empty}}
variants:
  day1: {description: The only day.}
  call_first:
    description: A phone call between sitting down and the thermos.
    insert:
      - {after: open_yarn, step: {id: call, do: use, object: phone, duration: 20}}
days: [day1]
"""


def written_days(tmp_path, text, seed, days=("day1",)):
    """The days ``days`` (variant names) of a routine written for a test (its ``text``, whose
    last line is 'days: [day1]'), generated with ``seed``: (the routine, its loaded days)."""
    name = re.search(r"^name: (\S+)", text, re.MULTILINE).group(1)
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace("days: [day1]", f"days: [{', '.join(days)}]"))
    routine = load_routine(path)
    for d in range(1, len(days) + 1):
        generate_day(routine, d, seed, tmp_path)
    loaded = [
        load_day(tmp_path / f"day_{d:02d}", check_frames=False) for d in range(1, len(days) + 1)
    ]
    return routine, loaded


def knitting_days(tmp_path, seed, days=("day1",)):
    """The knitting routine's days, generated with ``seed``: (the routine, its loaded days)."""
    return written_days(tmp_path, KNITTING, seed, days)


@pytest.mark.parametrize("kind", ["fsm", "list"])
def test_throwing_out_is_cued_as_soon_as_the_object_is_done_with(tmp_path, kind):
    """The rule that throws the thermos out fires on the person putting it down after the
    drink that emptied it: the earliest cue about it once they were done with it, with the
    change of state that tells it from the same words after the first drink."""
    knitting, (day,) = knitting_days(tmp_path, 5)
    memory = EmbeddedReflector(kind, knitting.catalog).reflect(day.observation(), None).memory
    acts = day.truth.actions
    last_sip = max(a.t_end for a in acts if a.kind == "drink")
    thrown = next(a.t_start for a in acts if a.kind == "throw_away")
    (rule,) = [r for _, r in memory.iter_rules() if r.action.endswith("in the trash can.")]
    (prov,) = rule.meta.provenance
    assert abs(prov.t_start_s - last_sip) < 3.0, (prov, last_sip)
    assert "thermos:state>empty" in prov.signature
    assert abs(prov.t_end_s - thrown) < 3.0  # held until the person threw it out


def test_the_next_day_the_first_drink_does_not_throw_the_thermos_out(tmp_path):
    """Day 2 with day 1's memory: the rule fires after the drink that empties the thermos and
    stays due until the person throws it out, not after the first drink, worded the same."""
    from pam.predictor.embedded import EmbeddedPredictor
    from pam.predictor.replay import replay

    knitting, (day1, day2) = knitting_days(tmp_path, 11, ("day1", "day1"))
    memory = EmbeddedReflector("fsm", knitting.catalog).reflect(day1.observation(), None).memory
    decisions = replay(EmbeddedPredictor(knitting.catalog, memory), day2)
    acts = day2.truth.actions
    sips = sorted(a.t_end for a in acts if a.kind == "drink")
    thrown = next(a.t_start for a in acts if a.kind == "throw_away")
    discard = knitting.catalog.index_of("Pick up the thermos and place it in the trash can.")
    fired = [d.t for d in decisions if d.prediction.task_index == discard]
    assert fired, "the thermos was never thrown out"
    # After the first drink, at most the one tick before the tracker has settled what the
    # thermos turned into (opened, not empty); then it is withdrawn, not held.
    early = [t for t in fired if t < sips[-1] - 1.0]
    assert len(early) <= 1, (early, sips)
    late = [t for t in fired if t >= sips[-1] - 1.0]
    assert late and late[0] < sips[-1] + 4.0, (late[:3], sips)
    assert max(late) > thrown - 4.0, (late[-3:], thrown)


def test_a_state_keeps_its_name_on_a_day_that_misses_the_first_context(tmp_path):
    """On a day without biscuits before the tea, the biscuits after it are still the state
    the memory already has for them after the tea, not the name of the ones before it."""
    path = tmp_path / "sewing_test.yaml"
    path.write_text(SEWING)
    sewing = load_routine(path)
    reflector = EmbeddedReflector("fsm", sewing.catalog)
    memory = None
    for d in (1, 2):
        generate_day(sewing, d, 3, tmp_path)
        obs = load_day(tmp_path / f"day_{d:02d}", check_frames=False).observation()
        memory = reflector.reflect(obs, memory).memory
        after_tea = [t.to for t in memory.state("with_teacup").next]
        assert after_tea == ["with_biscuits_after_teacup"], (d, after_tea)


def test_a_cue_leaves_the_robot_time_to_help(tmp_path):
    """The person opens the yarn bag two seconds before fetching the thermos themselves: too
    late for the robot to bring it first, so the rule is cued on sitting down, before it."""
    from pam.reflector.embedded import ROBOT_LEAD_S

    knitting, (day,) = knitting_days(tmp_path, 5)
    memory = EmbeddedReflector("fsm", knitting.catalog).reflect(day.observation(), None).memory
    (rule,) = [r for _, r in memory.iter_rules() if r.action.endswith("next to the person.")]
    (prov,) = rule.meta.provenance
    fetched = next(a.t_start for a in day.truth.actions if a.kind == "fetch_from_storage")
    opened = next(a.t_start for a in day.truth.actions if a.kind == "open")
    assert fetched - opened < ROBOT_LEAD_S  # the later cue was there, and too late
    assert fetched - prov.t_start_s >= ROBOT_LEAD_S, (prov, fetched)


def test_a_rule_moves_when_a_new_phase_comes_before_the_help(tmp_path):
    """The thermos was asked for on sitting down; one day a phone call comes between sitting
    down and the person fetching it: the rule moves into the call's phase, on today's cue."""
    from pam.eval.runner import replay_day
    from pam.predictor.embedded import EmbeddedPredictor

    knitting, (day1, day2) = knitting_days(tmp_path, 5, ("day1", "call_first"))
    reflector = EmbeddedReflector("fsm", knitting.catalog)
    memory = reflector.reflect(day1.observation(), None).memory
    action = "Pick up the thermos and place it next to the person."

    def bring_rules(m):
        return [(ph, r) for ph, r in m.iter_rules() if r.action == action]

    [(before, _)] = bring_rules(memory)
    run = replay_day(EmbeddedPredictor(knitting.catalog, memory), day2)
    bring = knitting.catalog.index_of(action)
    assert bring in run.pred  # asked for in time, on the old cue
    seen = day2.observation(robot=run.dispatches(day2), replayed=True)
    moved = bring_rules(reflector.reflect(seen, memory).memory)
    call = next(a.t_start for a in day2.truth.actions if a.objects == ("phone",))
    assert [ph for ph, _ in moved] != [before], (before, moved)
    assert all(p.t_start_s >= call - 3.0 for _, r in moved for p in r.meta.provenance), moved


def test_a_posture_the_tracker_did_not_see_change_is_no_cue(tmp_path):
    """A 'stands up' reported while the tracker sees the person seated is a misreport: never
    a cue; the real sitting down is one."""
    from pam.reflector.embedded import _Day

    knitting, (day,) = knitting_days(tmp_path, 5)
    obs = day.observation()
    sat = next(e for e in obs.events if e.kind == "sit_down")
    bogus = SceneEvent(t=sat.t + 30.0, caption="Person stands up", kind="stand_up", actor="person")
    obs = replace(obs, events=tuple(sorted((*obs.events, bogus), key=lambda e: e.t)))
    work = _Day(EmbeddedReflector("fsm", knitting.catalog), obs)
    assert work._posture_unseen(bogus)
    assert not work._posture_unseen(sat)


def test_an_event_about_an_object_the_tracker_saw_untouched_is_no_cue(tmp_path):
    """'Person unscrews the thermos' reported while the tracker sees the thermos resting on
    the desk, untouched for seconds around it, has nothing behind it (an invented report):
    never a cue. The real reports about it (the drinks, the put-down) and a report about
    nothing the tracker follows are cues as before."""
    from pam.reflector.embedded import _Day

    knitting, (day,) = knitting_days(tmp_path, 5)
    obs = day.observation()
    last_sip = max(a.t_end for a in day.truth.actions if a.kind == "drink")
    bogus = SceneEvent(
        t=last_sip + 10.0,
        caption="Person unscrews the thermos",
        kind="open",
        actor="person",
        objects=("thermos",),
    )
    obs = replace(obs, events=tuple(sorted((*obs.events, bogus), key=lambda e: e.t)))
    work = _Day(EmbeddedReflector("fsm", knitting.catalog), obs)
    (opp,) = [o for o in work.opportunities() if o.task == 1]
    assert bogus not in work.cues(opp)
    assert work.cues(opp)  # the real ones are still there
    assert work._objects_unseen(bogus)
    drinks = [e for e in obs.events if e.kind in ("drink_start", "drink_end")]
    assert drinks and not any(work._objects_unseen(e) for e in drinks)
    sat = next(e for e in obs.events if e.kind == "sit_down")
    assert not work._objects_unseen(sat)


# Jam on toast, written for this test: the jar is fetched, then, after a pause in which
# nothing is perceived, the knife.
TOAST = """
format: pam.routine/v1
name: toast_test
description: Jam on toast.
catalog:
  name: toast_test
  tasks:
    - {id: J1, action: Pick up the jar and place it next to the person.}
    - {id: J2, action: Pick up the knife and place it next to the person.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: jar, start: storage, shape: cylinder, size: [0.04, 0.06], color: [0.7, 0.1, 0.2], at: [-0.2, 0.2]}
  - {name: knife, start: storage, shape: box, size: [0.01, 0.09, 0.005], color: [0.8, 0.8, 0.8], at: [0.2, 0.2]}
phases:
  - name: breakfast
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 8, activity: sitting still}
      - {id: fetch_jar, do: fetch_from_storage, object: jar, duration: 5}
      - {id: pause, do: idle, duration: 10, activity: looking at the toast}
      - {id: fetch_knife, do: fetch_from_storage, object: knife, duration: 5}
      - {id: spread, do: use, object: knife, duration: 15}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  J1: {from: {kind: sit_down}}
  J2: {from: {kind: fetch_from_storage, object: jar}}
variants:
  day1: {description: The only day.}
days: [day1]
"""


@pytest.mark.parametrize("kind", ["fsm", "list"])
def test_a_bring_with_nothing_perceived_since_the_last_fetch_is_cued_on_that_fetch(tmp_path, kind):
    """Between the jar's fetch and the knife's only a pause: no event the robot could not
    pre-empt. The knife is cued on the jar's fetch (the predictor reads the robot bringing
    the jar as that moment), not left without a rule."""
    toast, (day,) = written_days(tmp_path, TOAST, 5)
    # The fetch reported in words that say so (the predictor reads a cue's words only).
    obs = day.observation()
    obs = replace(
        obs,
        events=tuple(
            replace(e, caption="Person grabs the jar from the shelf")
            if e.kind == "fetch_from_storage" and e.objects == ("jar",)
            else e
            for e in obs.events
        ),
    )
    memory = EmbeddedReflector(kind, toast.catalog).reflect(obs, None).memory
    knife = [r for _, r in memory.iter_rules() if r.action == toast.catalog[1].action]
    assert knife, memory
    (rule,) = knife
    fetch = next(a for a in day.truth.actions if a.objects == ("jar",))
    assert all(fetch.t_start <= p.t_start_s <= fetch.t_end + 3.0 for p in rule.meta.provenance), (
        rule
    )
    assert "jar" in rule.trigger.lower()


# A painting session written for this test: the palette is worked on after the brushes; on
# some days the person also busies themselves with it as they arrive, before sitting down.
PAINTING = """
format: pam.routine/v1
name: painting_test
description: Painting at the desk.
catalog:
  name: painting_test
  tasks:
    - {id: P1, action: Pick up the brushes and place it next to the person.}
    - {id: P2, action: Pick up the brushes and place it in the designated storage area.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: brushes, start: storage, shape: box, size: [0.06, 0.12, 0.02], color: [0.6, 0.3, 0.1], at: [-0.3, 0.2]}
  - {name: palette, start: hand, shape: box, size: [0.08, 0.12, 0.01], color: [0.9, 0.9, 0.8], at: [0.1, 0.05]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, carrying: [palette], duration: 4}
      - {id: place_palette, do: place, object: palette, duration: 2}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 8, activity: sitting still}
  - name: painting
    steps:
      - {id: fetch_brushes, do: fetch_from_storage, object: brushes, duration: 6}
      - {id: paint, do: use, object: brushes, duration: 25}
      - {id: mix, do: use, object: palette, duration: 20}
      - {id: put_back_brushes, do: put_back, object: brushes, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  P1: {from: {kind: sit_down}}
  P2: {from: {kind: use, object: palette, at: start}}
variants:
  day1: {description: The palette is only mixed on.}
  fiddle:
    description: The person arranges the palette as they arrive.
    insert:
      - {after: place_palette, step: {id: arrange, do: use, object: palette, duration: 6}}
  arrange_only:
    description: The person arranges the palette as they arrive, and mixes nothing.
    insert:
      - {after: place_palette, step: {id: arrange, do: use, object: palette, duration: 6}}
    remove: [mix]
days: [day1]
"""


def test_an_activity_seen_first_in_another_context_gets_its_own_state(tmp_path):
    """The palette, mixed on after the brushes in the memory, is arranged on arriving one day:
    that is another state, not the known palette phase now also entered from arriving (which
    would merge the two and lose the brushes' rule of the arriving phase); the brushes' rule
    goes into the new state, so the next such day still gets the brushes on sitting down. And
    walking up with the palette in hand is no skip into the palette's phase."""
    from pam.eval.runner import replay_day
    from pam.predictor.embedded import EmbeddedPredictor

    painting, days = written_days(tmp_path, PAINTING, 4, ("day1", "fiddle", "fiddle"))
    reflector = EmbeddedReflector("fsm", painting.catalog)
    memory = reflector.reflect(days[0].observation(), None).memory
    assert [t.to for t in memory.state("with_brushes").next] == ["with_palette"]
    bring = painting.catalog.index_of("Pick up the brushes and place it next to the person.")
    for day in days[1:]:
        run = replay_day(EmbeddedPredictor(painting.catalog, memory), day)
        seen = day.observation(robot=run.dispatches(day), replayed=True)
        memory = reflector.reflect(seen, memory).memory
        arrival = [t.to for t in memory.state("arriving").next]
        assert "with_palette" not in arrival, arrival
        assert "with_palette_after_arriving" in arrival, arrival
        assert [t.to for t in memory.state("with_brushes").next] == ["with_palette"]
        homes = {ph for ph, r in memory.iter_rules() if r.action == painting.catalog[bring].action}
        assert "with_palette_after_arriving" in homes, homes
    # The next day the person arranges the palette again, and gets the brushes.
    (occ,) = [o for o in days[2].truth.occurrences if o.task_index == bring]
    fired = [t for t, k in zip(run.times, run.pred, strict=True) if k == bring]
    assert any(occ.appropriate_from <= t <= occ.deadline for t in fired), fired


def test_walking_up_with_an_object_skips_no_phase(tmp_path):
    """The person walks up to the desk with the palette in hand: the tracker stays in the
    arriving phase (an event that says where the person is does not stand for the missed
    entry of the palette's phase, after the brushes), until the palette is really in use."""
    from pam.predictor.embedded import EmbeddedPredictor
    from pam.predictor.replay import DayFeed

    painting, (day,) = written_days(tmp_path, PAINTING, 4)
    memory = EmbeddedReflector("fsm", painting.catalog).reflect(day.observation(), None).memory
    walked_up = next(e for e in day.events if e.kind == "enter")
    assert "palette" in walked_up.caption
    put_down = next(a.t_start for a in day.truth.actions if a.kind == "place")
    predictor = EmbeddedPredictor(painting.catalog, memory)
    feed = DayFeed(day)
    for t in feed:
        if t >= put_down:
            break
        predictor.predict(feed.inputs.window(t))
        assert predictor.state == "arriving", (t, predictor.state)


def test_an_activity_in_another_context_alone_that_day_is_still_another_state(tmp_path):
    """A day on which the palette is only arranged on arriving (never mixed on after the
    brushes): it follows another activity and leads to another than the known palette
    phase, so it is another state; the known one keeps its place after the brushes."""
    painting, days = written_days(tmp_path, PAINTING, 4, ("day1", "arrange_only"))
    reflector = EmbeddedReflector("fsm", painting.catalog)
    memory = None
    for day in days:
        memory = reflector.reflect(day.observation(), memory).memory
    arrival = [t.to for t in memory.state("arriving").next]
    assert "with_palette" not in arrival and "with_palette_after_arriving" in arrival, arrival
    assert [t.to for t in memory.state("with_brushes").next] == ["with_palette"]


# Sketching, written for this test: the sketchbook is opened and drawn in at once (two
# reports of one moment) some seconds before the person fetches the pencils.
SKETCHING = """
format: pam.routine/v1
name: sketching_test
description: Sketching at the desk.
catalog:
  name: sketching_test
  tasks:
    - {id: Q1, action: Pick up the pencils and place it next to the person.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: pencils, start: storage, shape: box, size: [0.05, 0.12, 0.02], color: [0.2, 0.6, 0.3], at: [-0.3, 0.2]}
  - {name: sketchbook, start: near_person, shape: box, size: [0.10, 0.14, 0.01], color: [0.9, 0.9, 0.7], state: closed, at: [0.1, 0.05]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
  - name: sketching
    steps:
      - {id: open_book, do: open, object: sketchbook, duration: 2}
      - {id: sketch, do: use, object: sketchbook, duration: 10}
      - {id: fetch_pencils, do: fetch_from_storage, object: pencils, duration: 6}
      - {id: draw, do: use, object: pencils, duration: 20}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  Q1: {from: {kind: open, object: sketchbook}}
variants:
  day1: {description: The only day.}
days: [day1]
"""


def test_cues_reported_at_one_moment_are_alternatives(tmp_path):
    """The sketchbook is opened and drawn in: two reports of one moment. The rule that brings
    the pencils holds both, so a day on which the opening is not reported still gets the
    help."""
    from dataclasses import replace as copy_with

    from pam.eval.runner import replay_day
    from pam.predictor.embedded import EmbeddedPredictor
    from pam.reflector.embedded import CO_REPORT_S

    sketching, days = written_days(tmp_path, SKETCHING, 4, ("day1", "day1"))
    reflector = EmbeddedReflector("fsm", sketching.catalog)
    memory = reflector.reflect(days[0].observation(), None).memory
    (rule,) = [r for _, r in memory.iter_rules()]
    assert len(rule.clauses) >= 2, rule.trigger
    starts = [p.t_start_s for p in rule.meta.provenance]
    assert max(starts) - min(starts) <= CO_REPORT_S, starts
    # Day 2 without the report of the opening: the other report of that moment fires it.
    assert "open" in rule.clauses[0]
    day2 = days[1]
    (occ,) = day2.truth.occurrences
    missed = [e.caption for e in day2.events if e.kind == "open"]
    assert missed
    day2 = copy_with(day2, events=tuple(e for e in day2.events if e.kind != "open"))
    run = replay_day(EmbeddedPredictor(sketching.catalog, memory), day2)
    fired = [t for t, k in zip(run.times, run.pred, strict=True) if k == occ.task_index]
    assert any(occ.appropriate_from <= t <= occ.deadline for t in fired), (missed, fired)


WATERING = """
format: pam.routine/v1
name: watering_test
description: Watering a potted plant, then feeding it.
catalog:
  name: watering_test
  tasks:
    - {id: W1, action: Pick up the plant food and place it next to the person.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: jug, start: near_person, shape: cylinder, size: [0.04, 0.08], color: [0.3, 0.5, 0.9], at: [0.1, 0.05]}
  - {name: plant_pot, start: desk, shape: cylinder, size: [0.06, 0.06], color: [0.6, 0.35, 0.2], state: dry, at: [-0.1, 0.2]}
  - {name: plant_food, start: storage, shape: box, size: [0.04, 0.03, 0.08], color: [0.2, 0.7, 0.3], at: [-0.3, 0.2]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
  - name: watering
    steps:
      - {id: water, do: pour, object: jug, target: plant_pot, duration: 8, sets: {plant_pot: watered}}
      - {id: wait, do: idle, duration: 10, activity: looking at the plant}
      - {id: fetch_food, do: fetch_from_storage, object: plant_food, duration: 6}
      - {id: feed, do: pour, object: plant_food, target: plant_pot, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  W1: {from: {kind: pour, object: jug, at: start}}
variants:
  day1: {description: The only day.}
days: [day1]
"""


@pytest.mark.parametrize("poured", [True, False])
def test_help_for_what_an_activity_prepares_is_cued_as_it_begins(tmp_path, poured):
    """The jug is poured into the pot and the plant food then goes into the same pot: the
    food was foreseeable as the watering began, so its rule fires on that, with the end of
    the watering as the alternative. Food that goes into nothing the watering served keeps
    the latest cue that leaves the robot time (the watering's end)."""
    text = WATERING
    if not poured:
        text = text.replace(
            "{id: feed, do: pour, object: plant_food, target: plant_pot, duration: 5}",
            "{id: feed, do: use, object: plant_food, duration: 5}",
        )
    watering, (day,) = written_days(tmp_path, text, 1)
    memory = EmbeddedReflector("fsm", watering.catalog).reflect(day.observation(), None).memory
    (rule,) = [r for _, r in memory.iter_rules()]
    pour = next(a for a in day.truth.actions if a.kind == "pour")
    first = rule.meta.provenance[0].t_start_s
    if poured:
        assert abs(first - pour.t_start) < 2.0, (rule.trigger, pour)
        assert any(abs(p.t_start_s - pour.t_end) < 2.0 for p in rule.meta.provenance), rule
    else:
        assert abs(first - pour.t_end) < 2.0, (rule.trigger, pour)


TRIMMING = """
format: pam.routine/v1
name: trimming_test
description: Trimming a ribbon with scissors the robot has no task for, then taping it.
catalog:
  name: trimming_test
  tasks:
    - {id: R1, action: Pick up the tape and place it next to the person.}
tick_hz: 10
jitter: 0.0
robot: {reach_s: 2.0, carry_s: 3.0}
objects:
  - {name: scissors, start: storage, shape: box, size: [0.03, 0.08, 0.01], color: [0.7, 0.7, 0.75], at: [-0.35, 0.15]}
  - {name: ribbon, start: near_person, shape: box, size: [0.05, 0.05, 0.02], color: [0.9, 0.2, 0.3], at: [0.1, 0.05]}
  - {name: tape, start: storage, shape: cylinder, size: [0.03, 0.02], color: [0.9, 0.9, 0.6], at: [-0.3, 0.25]}
phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
  - name: trimming
    steps:
      - {id: fetch_scissors, do: fetch_from_storage, object: scissors, duration: 5}
      - {id: trim, do: use, object: scissors, duration: 8}
      - {id: put_back_scissors, do: put_back, object: scissors, duration: 5}
      - {id: wait, do: idle, duration: 9, activity: looking at the ribbon}
      - {id: fetch_tape, do: fetch_from_storage, object: tape, duration: 6}
      - {id: tape_it, do: use, object: tape, duration: 10}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}
annotations:
  R1: {from: {kind: put_back, object: scissors}}
variants:
  day1: {description: The routine.}
  no_scissors:
    description: Before the scissors came into the routine.
    remove: [fetch_scissors, trim, put_back_scissors]
days: [day1]
"""


def test_a_move_no_task_could_make_is_a_cue(tmp_path):
    """The scissors go back to storage, and the catalogue has no task that puts them
    back: the robot could not have made that move, so its report is a cue like any other,
    and it is the one the tape follows."""
    trimming, (day,) = written_days(tmp_path, TRIMMING, 2)
    memory = EmbeddedReflector("fsm", trimming.catalog).reflect(day.observation(), None).memory
    (rule,) = [r for _, r in memory.iter_rules()]
    back = next(a for a in day.truth.actions if a.kind == "put_back")
    first = rule.meta.provenance[0].t_start_s
    assert back.t_end - 1.0 <= first <= back.t_end + 3.0, (rule.trigger, back)


def test_after_a_routine_change_the_help_leaves_the_phase_it_came_too_early_in(tmp_path):
    """Learned before the scissors came into the routine, the tape is brought once the
    person has sat down. Then the trimming comes in between, two days running (replayed as
    the evaluation does, the robot's requests as it made them). The first of those days
    misses the report of sitting down, so the rule does not fire and is copied to the
    trimming's end; the next day it fires on sitting down, too early: it leaves the
    arriving phase."""
    from dataclasses import replace as copy_with

    from pam.eval.runner import replay_day
    from pam.memory.model import FsmMemory
    from pam.predictor.embedded import EmbeddedPredictor

    trimming, days = written_days(tmp_path, TRIMMING, 3, ("no_scissors", "day1", "day1", "day1"))
    reflector = EmbeddedReflector("fsm", trimming.catalog)
    memory = reflector.reflect(days[0].observation(), None).memory
    assert [st for st, _ in memory.iter_rules()] == ["arriving"]
    unseated = copy_with(days[1], events=tuple(e for e in days[1].events if e.kind != "sit_down"))
    for day in (unseated, days[2]):
        run = replay_day(EmbeddedPredictor(trimming.catalog, memory), day)
        seen = day.observation(robot=run.dispatches(day), replayed=True)
        memory = reflector.reflect(seen, memory).memory
    assert isinstance(memory, FsmMemory)
    assert "arriving" not in [st for st, _ in memory.iter_rules()], list(memory.iter_rules())
    last = days[3]
    run = replay_day(EmbeddedPredictor(trimming.catalog, memory), last)
    back = next(a for a in last.truth.actions if a.kind == "put_back")
    fired = [t for t, k in zip(run.times, run.pred, strict=True) if k == 0]
    assert fired and min(fired) >= back.t_end - 1.0, (fired[:3], back)


def test_a_release_reported_before_the_tracker_settled_it_is_the_cue(tmp_path):
    """The report that the person put the thermos down after the last drink comes a second
    before the tracker settled on that release: it still says the person was done with it,
    so the rule that throws the thermos out is written on it."""
    from pam.reflector.embedded import LETGO_SLACK_S, _Day

    knitting, (day,) = knitting_days(tmp_path, 5)
    reflector = EmbeddedReflector("fsm", knitting.catalog)
    obs = day.observation()
    discard = knitting.catalog.index_of("Pick up the thermos and place it in the trash can.")
    (opp,) = [o for o in _Day(reflector, obs).opportunities() if o.task == discard]
    released = [e for e in obs.events if "thermos" in e.objects and abs(e.t - opp.lower) <= 3.0]
    assert released, "no report of the last release"
    early = replace(released[-1], t=round(opp.lower - LETGO_SLACK_S / 2, 1))
    events = tuple(early if e is released[-1] else e for e in obs.events)
    memory = reflector.reflect(replace(obs, events=events), None).memory
    (rule,) = [r for _, r in memory.iter_rules() if knitting.catalog.index_of(r.action) == discard]
    assert rule.meta.provenance[0].t_start_s == early.t, (rule.trigger, early)


def test_a_new_phase_is_left_on_the_known_cue_of_the_next_one_when_nothing_announced_it(
    tmp_path, monkeypatch
):
    """The memory knows the plant food's phase, entered from arriving on its own cue. A day
    waters the plant first (a phase new to the memory), and nothing is perceived as the
    food's phase begins: the new phase still gets a way out, on the cue the food's phase is
    entered on elsewhere. Without it the predictor, once in the watering phase, stays there
    for the rest of the day (measured: a day of Scenario C at F1 0.17, 0.74 frozen)."""
    from pam.reflector import embedded

    watering, (day,) = written_days(tmp_path, WATERING, 1)
    entry = "Person takes the plant food out"
    prior = FsmMemory(
        initial_state="arriving",
        states=(
            State(id="arriving", next=(Transition(to="with_plant_food", on=entry),)),
            State(id="with_plant_food"),
        ),
    )
    announcing = embedded._Day._announcing

    def unannounced_food(self, t, name, classes):
        return None if name == "plant_food" else announcing(self, t, name, classes)

    monkeypatch.setattr(embedded._Day, "_announcing", unannounced_food)
    memory = EmbeddedReflector("fsm", watering.catalog).reflect(day.observation(), prior).memory
    by_id = {s.id: s for s in memory.states}
    new = [s for s in memory.states if s.id not in ("arriving", "with_plant_food", "leaving")]
    assert [s.id for s in new] == ["with_jug"], [s.id for s in memory.states]
    assert [(t.to, t.on) for t in by_id["with_jug"].next] == [("with_plant_food", entry)]
