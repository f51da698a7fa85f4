"""The embedded backend follows the prompts' memory semantics (phase-local FSM, global list)."""

from dataclasses import replace

import pytest

from pam.memory import NO_ACT, FsmMemory, Rule, State, Transition, builtin_catalog, load
from pam.memory.catalog import Task, TaskCatalog
from pam.perception import Observation, SceneEvent
from pam.predictor.embedded import EmbeddedConfig, EmbeddedPredictor, generic_memory

CAT = builtin_catalog("scenario_a")
T1, T2, T3, T4, T5, T6 = range(6)


def ev(t, caption):
    return SceneEvent(t=t, caption=caption, actor="person")


def tick(p, t, events):
    return p.predict(Observation(t=t, events=tuple(e for e in events if e.t <= t)))


@pytest.fixture(scope="module")
def fsm(request):
    from pathlib import Path

    return load(Path(__file__).resolve().parents[2] / "examples" / "memories" / "fsm_day5.yaml")


def test_fires_a_paraphrased_cue_of_the_current_phase(fsm):
    p = EmbeddedPredictor(CAT, fsm)
    events = [ev(3, "Person takes a seat at the desk")]
    out = tick(p, 4, events)
    assert out.task_index == T1
    assert "phase meal_preparation" in out.reasoning
    # Nine seconds later the cue has left the window: silence again.
    assert tick(p, 13, events).task_index == NO_ACT


def test_tracks_the_phase_and_scopes_rules_to_it(fsm):
    p = EmbeddedPredictor(CAT, fsm)
    events = [ev(1, "Person sits down at the desk"), ev(20, "Person grabs a spoon")]
    for t in range(0, 22):
        tick(p, t, events)
    assert p.state == "eating"
    # "Person places the milk bottle on the desk" is a meal_preparation cue (T4); in the
    # eating phase, after the event that left meal_preparation, it does not fire.
    loose = [*events, ev(30, "Person places the milk bottle on the desk")]
    assert tick(p, 31, loose).task_index != T4
    # The eating phase's own rule fires on an ordinary match.
    events2 = [*events, ev(40, "Person puts the spoon down")]
    out = tick(p, 41, events2)
    assert out.task_index == T5, out


def test_reset_returns_to_the_initial_state(fsm):
    p = EmbeddedPredictor(CAT, fsm)
    events = [ev(2, "Person picks up a spoon")]
    tick(p, 3, events)
    assert p.state == "eating"
    p.reset()
    assert p.state == "meal_preparation"


def test_list_memory_fires_everywhere():
    from pam.memory import ListMemory, Rule

    lst = ListMemory(
        rules=(
            Rule(
                "Person holds the bowl", "Pick up the milk bottle and place it next to the person."
            ),
        )
    )
    p = EmbeddedPredictor(CAT, lst)
    assert tick(p, 100, [ev(99, "Person is holding the bowl")]).task_index == T2


def test_no_memory_uses_only_generic_common_sense():
    gen = generic_memory(CAT)
    # Only put-away and discard tasks get generic cues: nothing says what to bring.
    assert {CAT.index_of(r.action) for r in gen.rules} == {T3, T4, T5, T6}
    p = EmbeddedPredictor(CAT, None)
    assert tick(p, 5, [ev(4, "Person sits down at the desk")]).task_index == NO_ACT
    assert tick(p, 50, [ev(49, "The person no longer needs the bowl")]).task_index == T5
    assert tick(p, 60, []).reasoning == "no recent events"


def test_config_is_validated():
    with pytest.raises(ValueError, match="threshold"):
        EmbeddedConfig(threshold=0.9, strong_threshold=0.5)


def test_ranks_every_task_that_is_due():
    from pam.memory import ListMemory, Rule

    lst = ListMemory(
        rules=(
            Rule("Person finishes pouring cereal", CAT[T3].action),
            Rule("Person finishes pouring cereal or Person sits down", CAT[T2].action),
        )
    )
    out = tick(EmbeddedPredictor(CAT, lst), 10, [ev(9, "Person is done pouring the cereal")])
    # Both rules match the same caption equally: the first in memory order leads, and the
    # other stays available to the decision step should the first be vetoed.
    assert out.task_index == T3 and out.alternatives == (T2,)


def _rule_seen_for(trigger, task, span_s):
    """A rule whose provenance says the person acted ``span_s`` after its cue."""
    from pam.memory import Rule
    from pam.memory.model import Provenance, RuleMeta

    prov = Provenance(day=1, t_start_s=10.0, t_end_s=10.0 + span_s, reflection="test", cue=trigger)
    return Rule(trigger, CAT[task].action, meta=RuleMeta(provenance=(prov,)))


def _scene(t, place, *, touched=False):
    from pam.perception import ObjectSeen, SceneState

    return SceneState(t=t, posture="seated", objects=(ObjectSeen("bowl", place, touched),))


def _day(p, events, scene, until):
    """Task index per tick 0..until, with the tracker report ``scene(t)``."""
    out = []
    for t in range(until + 1):
        window = Observation(t=t, events=tuple(e for e in events if e.t <= t), state=scene(t))
        out.append(p.predict(window).task_index)
    return out


def test_a_fired_task_stays_due_as_long_as_its_evidence_says_and_the_scene_agrees():
    from pam.memory import ListMemory

    lst = ListMemory(rules=(_rule_seen_for("Person pushes the bowl aside", T5, 25.0),))
    events = [ev(5, "Person pushes the empty bowl aside")]
    got = _day(EmbeddedPredictor(CAT, lst), events, lambda t: _scene(t, "desk"), 45)
    # Cued at 5 s, due for 25 s of evidence plus slack, although the cue left the window at 14 s.
    assert got[:5] == [NO_ACT] * 5
    assert set(got[5 : 5 + 25]) == {T5}
    assert set(got[5 + 25 + 4 :]) == {NO_ACT}


def test_a_cue_older_than_the_person_ever_waited_fires_nothing():
    """The person acted 2 s after the cue on the day the rule was learnt: with the slack, the
    rule fires for 5 s after the cue, though the cue stays in the window for longer."""
    from pam.memory import ListMemory
    from pam.predictor.embedded import HOLD_SLACK_S
    from pam.predictor.window import WINDOW_S

    lst = ListMemory(rules=(_rule_seen_for("Person pushes the bowl aside", T5, 2.0),))
    events = [ev(5, "Person pushes the empty bowl aside")]
    got = _day(EmbeddedPredictor(CAT, lst), events, lambda t: _scene(t, "desk"), 20)
    last = 5 + int(2.0 + HOLD_SLACK_S)
    assert last < 5 + WINDOW_S  # the cue is still in the window after that
    assert set(got[5 : last + 1]) == {T5}
    assert set(got[last + 1 :]) == {NO_ACT}


def _bowl_day(p, looks, events, until, step=0.5, posture=lambda t: "seated"):
    """Task index per tick 0..until; the tracker reports every ``step`` s, the bowl's
    visible state ``looks(t)``, the person's ``posture(t)`` with nothing in hand."""
    from pam.perception import ObjectSeen, SceneState

    reports = [
        SceneState(
            t=k * step,
            posture=posture(k * step),
            objects=(ObjectSeen("bowl", "desk", state=looks(k * step)),),
        )
        for k in range(int(until / step) + 1)
    ]
    out = []
    for t in range(until + 1):
        states = tuple(s for s in reports if t - 15 <= s.t <= t)
        seen = tuple(e for e in events if t - 9 < e.t <= t)
        out.append(
            p.predict(Observation(t=t, events=seen, state=states[-1], states=states)).task_index
        )
    return out


def test_a_state_change_nobody_reported_stands_for_a_cue_that_saw_it():
    """The rule's cue saw the bowl turn empty. On a day the report of the last spoonful is
    missed, the tracker's bowl turning empty fires the rule once the new state has held
    SILENT_HOLD_S; a glitch of the tracker does not, nor does a change whose event was
    reported (its words decide)."""
    from pam.memory import ListMemory
    from pam.predictor.embedded import SILENT_HOLD_S
    from pam.predictor.gate import GatedPredictor

    rule = _rule_seen_for("Person eats the last spoonful", T5, 20.0)
    prov = replace(rule.meta.provenance[0], signature=("bowl:state>empty", "bowl:touch-"))
    lst = ListMemory(rules=(replace(rule, meta=replace(rule.meta, provenance=(prov,))),))

    def emptied(t):
        return "empty" if t >= 10 else "cereal with milk"

    got = _bowl_day(EmbeddedPredictor(CAT, lst), emptied, [], 30)
    first = 10 + int(SILENT_HOLD_S)
    assert set(got[:first]) == {NO_ACT}
    assert set(got[first:30]) == {T5}  # then held as the rule's evidence says
    # Behind a gate, which asks only on news: the predictor wakes it when the change has held.
    gated = GatedPredictor(EmbeddedPredictor(CAT, lst))
    assert _bowl_day(gated, emptied, [], 30)[: first + 5] == got[: first + 5]
    assert gated.reasons["wake"] == 1

    # A tracker's glitch: empty for a second and a half, then back.
    def glitch(t):
        return "empty" if 10 <= t < 11.5 else "cereal with milk"

    assert set(_bowl_day(EmbeddedPredictor(CAT, lst), glitch, [], 30)) == {NO_ACT}
    # Reported in other words than the cue's: the event decides, and it does not match.
    said = [ev(10.5, "Person lifts the bowl to look at it")]
    assert set(_bowl_day(EmbeddedPredictor(CAT, lst), emptied, said, 30)) == {NO_ACT}
    # Without a signature the rule has nothing to compare the change with.
    assert set(_bowl_day(EmbeddedPredictor(CAT, ListMemory(rules=(rule,))), emptied, [], 30)) == {
        NO_ACT
    }


def test_a_sitting_down_nobody_reported_stands_for_a_cue_that_saw_it():
    """The rule's cue saw the person sit down; on a day the report is missed, the tracker's
    posture turning seated fires it, once it has held SILENT_HOLD_S."""
    from pam.memory import ListMemory
    from pam.predictor.embedded import SILENT_HOLD_S

    rule = _rule_seen_for("Person sits down at the desk", T1, 12.0)
    prov = replace(rule.meta.provenance[0], signature=("posture>seated",))
    lst = ListMemory(rules=(replace(rule, meta=replace(rule.meta, provenance=(prov,))),))

    def seated(t):
        return "seated" if t >= 10 else "standing"

    def full(t):
        return "cereal"

    got = _bowl_day(EmbeddedPredictor(CAT, lst), full, [], 20, posture=seated)
    first = 10 + int(SILENT_HOLD_S)
    assert set(got[:first]) == {NO_ACT} and set(got[first:20]) == {T1}
    # Reported as something else about the posture: the event's words decide.
    said = [ev(10.2, "Person stands up from the desk")]
    assert set(_bowl_day(EmbeddedPredictor(CAT, lst), full, said, 20, posture=seated)) == {NO_ACT}


def test_the_robot_bringing_what_a_cue_fetches_stands_for_the_fetch():
    """A rule cued on the person fetching the cereal: on a day the robot brought the
    cereal instead, its delivery is that moment (the person's fetch is never seen)."""
    from pam.memory import ListMemory
    from pam.perception import RobotOutcome

    lst = ListMemory(rules=(_rule_seen_for("Person fetches the cereal from storage", T2, 8.0),))
    p = EmbeddedPredictor(CAT, lst)

    def at(t, outcome):
        robot = (RobotOutcome(10.0, T1, CAT[T1].action, outcome),)
        return p.predict(Observation(t=t, robot=robot)).task_index

    assert at(12.0, "succeeded") == T2
    p.reset()
    assert at(12.0, "failed") == NO_ACT
    p.reset()
    # The person fetching it still cues the rule as before.
    assert tick(p, 12.0, [ev(10.0, "Person grabs the cereal from the shelf")]).task_index == T2


def test_a_held_task_is_released_when_the_person_starts_doing_it():
    from pam.memory import ListMemory

    lst = ListMemory(rules=(_rule_seen_for("Person pushes the bowl aside", T5, 40.0),))
    events = [ev(5, "Person pushes the empty bowl aside")]
    # The tracker sees the person take the bowl at 20 s: the help is no longer due.
    got = _day(
        EmbeddedPredictor(CAT, lst), events, lambda t: _scene(t, "desk", touched=t >= 20), 30
    )
    assert set(got[5:20]) == {T5} and set(got[20:]) == {NO_ACT}
    # An event of the person putting it back releases it too (no tracker at all here).
    events2 = [*events, ev(18, "Person puts the bowl back on the shelf")]
    got2 = _day(EmbeddedPredictor(CAT, lst), events2, lambda t: None, 40)
    assert got2[17] == T5 and set(got2[28:]) == {NO_ACT}


def test_a_rule_without_evidence_is_not_held():
    from pam.memory import ListMemory, Rule

    lst = ListMemory(rules=(Rule("Person pushes the bowl aside", CAT[T5].action),))
    events = [ev(5, "Person pushes the empty bowl aside")]
    got = _day(EmbeddedPredictor(CAT, lst), events, lambda t: _scene(t, "desk"), 30)
    assert got[13] == T5 and set(got[15:]) == {NO_ACT}


def test_the_most_recent_cue_leads():
    from pam.memory import ListMemory, Rule

    lst = ListMemory(
        rules=(
            Rule("Person starts pouring cereal into the bowl", CAT[T2].action),
            Rule("Person finishes pouring cereal", CAT[T3].action),
        )
    )
    events = [ev(2, "Person begins to pour the cereal into the bowl")]
    p = EmbeddedPredictor(CAT, lst)
    assert tick(p, 3, events).task_index == T2
    # The later cue is the fresher need, whatever the scores; the earlier stays available.
    out = tick(p, 8, [*events, ev(7, "Person is done pouring the cereal")])
    assert out.task_index == T3 and out.alternatives == (T2,)


def test_a_released_task_is_not_held_again_on_its_old_cue():
    from pam.memory import ListMemory

    lst = ListMemory(rules=(_rule_seen_for("Person pushes the bowl aside", T5, 40.0),))
    events = [ev(5, "Person pushes the empty bowl aside")]

    def scene(t):  # taken at 8 s, put down again at 10 s, still in the cue's window
        return _scene(t, "desk", touched=8 <= t < 10)

    got = _day(EmbeddedPredictor(CAT, lst), events, scene, 30)
    assert got[5:8] == [T5] * 3
    assert got[10:14] == [T5] * 4  # the cue itself is still in the window
    assert set(got[14:]) == {NO_ACT}  # but it holds the task no longer


# A sewing session written for these tests: the same cue ("opens the pattern book") calls
# for the thimble at the start and for putting the biscuits away after the tea break.
SEW = TaskCatalog(
    "sewing_test",
    (
        Task("S1", "Pick up the thimble and place it next to the person."),
        Task("S2", "Pick up the biscuits and place it in the designated storage area."),
    ),
)
THIMBLE, BISCUITS_AWAY = 0, 1
OPEN_BOOK = "Person opens the pattern book"


def sewing_memory() -> FsmMemory:
    def to(state, on):
        return Transition(to=state, on=on)

    return FsmMemory(
        initial_state="arriving",
        states=(
            State(
                "arriving",
                rules=(Rule(OPEN_BOOK, SEW[THIMBLE].action),),
                next=(to("with_needle", "Person threads the needle"),),
            ),
            State("with_needle", next=(to("with_biscuits", "Person nibbles a biscuit"),)),
            State(
                "with_biscuits",
                next=(to("with_needle_after_biscuits", "Person threads the needle"),),
            ),
            State(
                "with_needle_after_biscuits",
                rules=(Rule(OPEN_BOOK, SEW[BISCUITS_AWAY].action),),
                next=(to("leaving", "Person stands up from the sewing table"),),
            ),
            State("leaving"),
        ),
    )


def live(p, events, until):
    """Tick ``p`` once a second up to ``until``; the last prediction."""
    out = None
    for t in range(0, until + 1):
        out = tick(p, t, events)
    return out


def test_one_cue_calls_for_the_help_of_the_phase_it_is_seen_in():
    p = EmbeddedPredictor(SEW, sewing_memory())
    first = [ev(2, OPEN_BOOK)]
    out = live(p, first, 3)
    assert out.task_index == THIMBLE and BISCUITS_AWAY not in out.alternatives
    day = [
        *first,
        ev(10, "Person threads the needle"),
        ev(40, "Person nibbles a biscuit"),
        ev(60, "Person threads the needle"),
        ev(80, OPEN_BOOK),
    ]
    p.reset()
    out = live(p, day, 81)
    assert p.state == "with_needle_after_biscuits"
    assert out.task_index == BISCUITS_AWAY and THIMBLE not in out.alternatives, out


def test_phase_tracking_survives_a_missed_transition():
    p = EmbeddedPredictor(SEW, sewing_memory())
    # Threading the needle was never seen: the biscuit leads out of the phase that arriving
    # leads to, so the tracking skips ahead to where it leads.
    live(p, [ev(10, "Person nibbles a biscuit")], 11)
    assert p.state == "with_biscuits"
    # An event like the one that entered the current phase goes on with it, though it
    # also leads out of a phase the current one leads to.
    p.reset()
    again = [ev(10, "Person threads the needle"), ev(30, "Person threads the needle")]
    live(p, again, 31)
    assert p.state == "with_needle"


def _on(obj, t, caption):
    """An event of the person's about ``obj``."""
    return SceneEvent(t=t, caption=caption, actor="person", objects=(obj,))


def test_more_of_the_current_phase_skips_nothing_even_like_a_later_recurrence():
    """Opening the laptop, then working on it: the same phase, though 'working on the
    laptop' is also like the laptop phase that comes back after the wipe."""
    memory = FsmMemory(
        initial_state="arriving",
        states=(
            State("arriving", next=(Transition("with_laptop", "Person opens the laptop"),)),
            State("with_laptop", next=(Transition("with_wipe", "Person grabs the wet wipe"),)),
            State("with_wipe", next=(Transition("with_laptop_after_wipe", "Person types on the laptop"),)),
            State("with_laptop_after_wipe"),
        ),
    )  # fmt: skip
    p = EmbeddedPredictor(SEW, memory)

    opened = _on("laptop", 10, "Person flips the laptop open")
    live(p, [opened, _on("laptop", 11, "Person begins working on the laptop")], 12)
    assert p.state == "with_laptop"
    # The robot's own work in between is not the person going through another phase.
    p.reset()
    robot = SceneEvent(
        t=10.5, caption="The robot picks up the phone", actor="robot", objects=("phone",)
    )
    live(p, [opened, robot, _on("laptop", 11, "Person begins working on the laptop")], 12)
    assert p.state == "with_laptop"
    # An event about another object still skips a phase whose entry was missed.
    p.reset()
    live(p, [opened, _on("wet wipe", 30, "Person puts the wet wipe down"), _on("laptop", 40, "Person begins working on the laptop")], 41)  # fmt: skip
    assert p.state == "with_laptop_after_wipe"


def test_a_match_far_from_the_tracked_phase_moves_nothing_and_fires_nothing():
    p = EmbeddedPredictor(SEW, sewing_memory())
    # Standing up leads out of a phase two steps away: the tracking stays where it is.
    out = live(p, [ev(10, "Person stands up from the sewing table")], 11)
    assert p.state == "arriving" and out.task_index == NO_ACT


def test_the_phase_just_left_keeps_its_rules_for_the_event_that_left_it():
    memory = sewing_memory()
    states = list(memory.states)
    # The pattern book is also where a (learnt later) phase begins.
    states[0] = replace(states[0], next=(*states[0].next, Transition("with_book", OPEN_BOOK)))
    memory = FsmMemory(initial_state="arriving", states=(*states, State("with_book")))
    p = EmbeddedPredictor(SEW, memory)
    out = live(p, [ev(2, OPEN_BOOK)], 3)
    assert p.state == "with_book"
    assert out.task_index == THIMBLE, out
    assert "left at 2 s" in out.reasoning


def test_the_object_a_phase_is_about_goes_on_with_it_whatever_entered_it():
    """Entered on opening the notebook, the phase is about the pencil case (its description
    says so): handling the pencil case goes on with it, though it is like the entry of the
    pencil-case phase that a closed notebook leads to."""
    memory = FsmMemory(
        initial_state="arriving",
        states=(
            State("arriving", next=(Transition("with_pencil_case_after_crackers", "Person opens the notebook"),)),
            State("with_pencil_case_after_crackers", description="The person is busy with the pencil case again, after the crackers.",
                  next=(Transition("with_notebook", "Person closes the notebook"),)),
            State("with_notebook", next=(Transition("with_pencil_case", "Person handles the pencil case"),)),
            State("with_pencil_case"),
        ),
    )  # fmt: skip
    p = EmbeddedPredictor(SEW, memory)

    live(p, [_on("notebook", 10, "Person opens the notebook"), _on("pencil case", 10, "Person handles the pencil case")], 12)  # fmt: skip
    assert p.state == "with_pencil_case_after_crackers"


def test_on_one_cue_the_task_needed_soonest_leads():
    """Two rules on the same cue: the one whose evidence says the person acted sooner after
    it comes first, whatever the memory's order (the earliest deadline)."""
    from pam.memory import ListMemory

    lst = ListMemory(
        rules=(
            _rule_seen_for("Person finishes pouring cereal", T2, 20.0),
            _rule_seen_for("Person finishes pouring cereal", T3, 6.0),
        )
    )
    out = tick(EmbeddedPredictor(CAT, lst), 10, [ev(9, "Person is done pouring the cereal")])
    assert out.task_index == T3 and out.alternatives == (T2,)
