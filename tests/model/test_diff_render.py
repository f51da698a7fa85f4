import json

from pam.memory import (
    FsmMemory,
    ListMemory,
    Rule,
    State,
    Transition,
    builtin_catalog,
    diff,
    load,
    render,
)

CEREAL = "Pick up the cereal bag and place it next to the person."
BOWL = "Pick up the empty bowl and place it in the designated storage area."


def test_day1_to_day5_diff_matches_what_changed(examples):
    d1 = load(examples / "fsm_day1.yaml")
    d5 = load(examples / "fsm_day5.yaml")
    d = diff(d1, d5)
    counts = d.counts()
    assert counts["states_added"] == 1  # cleaning_break
    assert counts["rules_added"] == 4  # 3 in meal_preparation, 1 in cleaning_break
    assert counts["rules_changed"] == 2  # cereal delivery and bowl storage broadened
    assert counts["clauses_added"] == 3
    assert counts["transitions_added"] == 2
    meal = next(s for s in d.states if s.id == "meal_preparation")
    (change,) = meal.rules.changed
    assert change.action == CEREAL
    assert change.clauses_added == ("Person sits down at the desk",)
    assert change.clauses_removed == ()
    text = d.format("day 1 -> day 5")
    assert "+ state cleaning_break" in text
    assert "+ or 'Person sits down at the desk'" in text
    assert json.loads(json.dumps(d.to_dict()))["counts"] == counts


def test_identical_memories_have_empty_diff(examples):
    m = load(examples / "fsm_day5.yaml")
    assert diff(m, m).empty
    assert diff(m, m).format() == "(no changes)"


def test_moved_rule_and_removed_transition():
    a = FsmMemory(
        initial_state="eating",
        states=(
            State(
                id="eating",
                rules=(Rule("Person opens laptop", BOWL),),
                next=(Transition("working", "Person types"),),
            ),
            State(id="working"),
        ),
    )
    b = FsmMemory(
        initial_state="eating",
        states=(
            State(id="eating"),
            State(id="working", rules=(Rule("Person opens laptop", BOWL),)),
        ),
    )
    d = diff(a, b)
    assert d.moved == [(BOWL, "eating", "working")]
    (eating,) = d.states
    assert eating.transitions_removed == [Transition("working", "Person types")]
    assert eating.rules.empty


def test_list_diff_and_kind_change(examples):
    lst = load(examples / "list_day5.yaml")
    smaller = ListMemory(rules=lst.rules[:-1])
    d = diff(smaller, lst)
    assert [r.action for r in d.rules.added] == [
        "Pick up the bowl and place it in the designated storage area."
    ]
    assert diff(None, lst).counts()["rules_added"] == 7
    fsm = load(examples / "fsm_day1.yaml")
    k = diff(lst, fsm)
    assert (k.old_kind, k.new_kind) == ("list", "fsm")
    assert len(k.rules.removed) == 7
    assert "~ kind: list -> fsm" in k.format()


def test_render_fsm_block(examples):
    text = render(load(examples / "fsm_day5.yaml"), current_state="eating")
    assert "Initial state: meal_preparation" in text
    assert "### State `eating`  <- current" in text
    assert "- Trigger: Person opens laptop or Person puts down the spoon" in text
    assert "- to `cleaning_break` when: Person reaches for wet wipes" in text
    assert "Transitions: none (terminal state)" in text
    assert "fired" not in text


def test_render_list_and_meta(examples):
    from pam.memory import RuleMeta

    lst = load(examples / "list_day5.yaml")
    text = render(lst)
    assert text.splitlines()[1].startswith("1. Trigger: Person sits at the desk")
    with_meta = ListMemory(
        rules=(Rule("Person sits", CEREAL, RuleMeta(times_fired=3, times_undone=1)),)
    )
    assert "fired 3x, undone 1x" in render(with_meta, include_meta=True)
    assert "fired" not in render(with_meta)
    assert render(ListMemory()).endswith("No rules yet.")
    assert render(None) == ""


def test_every_paper_action_maps_to_the_catalogue(examples):
    cat = builtin_catalog("scenario_a")
    fsm = load(examples / "fsm_day5.yaml")
    indices = {cat.index_of(r.action) for _, r in fsm.iter_rules()}
    assert indices == {0, 1, 2, 3, 4, 5}
