import copy

import pytest

from pam.memory import MemoryValidationError, from_dict, validate

GOOD = {
    "initial_state": "meal_preparation",
    "states": [
        {
            "id": "meal_preparation",
            "description": "Person prepares food.",
            "rules": [
                {
                    "trigger": "Person places a bowl on the desk",
                    "action": "Pick up the cereal and place it next to the person.",
                }
            ],
            "next": [{"to": "eating", "on": "Person picks up a spoon"}],
        },
        {"id": "eating", "description": "Person eats.", "rules": [], "next": []},
    ],
}


def errors_of(data):
    return [str(e) for e in validate(data).errors]


def warnings_of(data):
    return [str(w) for w in validate(data).warnings]


def test_good_fsm_and_list_are_valid():
    assert validate(GOOD).ok
    assert validate(GOOD).kind == "fsm"
    assert validate({"rules": []}).kind == "list"
    assert validate({"rules": []}).ok


def test_unknown_transition_target_has_exact_path_and_suggestion():
    data = copy.deepcopy(GOOD)
    data["states"].append({"id": "working", "rules": [], "next": []})
    data["states"][0]["next"].append({"to": "working", "on": "Person opens laptop"})
    data["states"][1]["next"] = [{"to": "eatting", "on": "x"}]
    assert errors_of(data) == [
        "states[1].next[0].to: unknown state 'eatting' (did you mean 'eating'?)"
    ]


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (lambda d: d.update(initial_state="breakfast"), "initial_state: unknown state 'breakfast'"),
        (
            lambda d: d["states"][1].update(id="meal_preparation"),
            "states[1].id: duplicate state id",
        ),
        (
            lambda d: d["states"][1].update(id="Eating Phase"),
            "states[1].id: 'Eating Phase' is not a snake_case id",
        ),
        (
            lambda d: d["states"][0]["rules"][0].update(trigger="  "),
            "states[0].rules[0].trigger: empty trigger",
        ),
        (
            lambda d: d["states"][0]["rules"][0].update(trigger="Person sits or "),
            "states[0].rules[0].trigger: empty cue",
        ),
        (
            lambda d: d["states"][0]["rules"][0].update(action="Bring the milk."),
            "states[0].rules[0].action: 'Bring the milk.' is not of the form",
        ),
        (
            lambda d: d["states"][0]["rules"][0].update(
                action="Pick up the milk and place it on the shelf."
            ),
            "states[0].rules[0].action: unknown location 'on the shelf'",
        ),
        (lambda d: d["states"][0]["rules"][0].pop("action"), "states[0].rules[0].action: missing"),
        (
            lambda d: d["states"][0].update(rules="none"),
            "states[0].rules: expected a list of rules, got string",
        ),
        (
            lambda d: d["states"][0]["next"][0].update(on=""),
            "states[0].next[0].on: empty transition event",
        ),
        (lambda d: d.update(states=[]), "states: an FSM memory needs at least one state"),
        (lambda d: d.pop("initial_state"), "initial_state: missing"),
        (
            lambda d: d["states"][0]["rules"][0].update(meta={"times_fired": -1}),
            "states[0].rules[0].meta.times_fired: expected a non-negative integer",
        ),
        (
            lambda d: d["states"][0]["rules"][0].update(
                meta={"provenance": [{"day": 2, "t_start_s": 40, "t_end_s": 30}]}
            ),
            "states[0].rules[0].meta.provenance[0]: t_start_s 40.0 is after t_end_s 30.0",
        ),
    ],
)
def test_errors_name_the_path(mutate, expected):
    data = copy.deepcopy(GOOD)
    mutate(data)
    errs = errors_of(data)
    assert any(e.startswith(expected) for e in errs), errs


def test_every_error_is_reported_at_once():
    data = copy.deepcopy(GOOD)
    data["initial_state"] = "nope"
    data["states"][0]["rules"][0]["action"] = "Bring it."
    data["states"][0]["next"][0]["to"] = "eatting"
    with pytest.raises(MemoryValidationError) as exc:
        from_dict(data, source="mem.yaml")
    assert len(exc.value.errors) == 3
    assert str(exc.value).startswith("mem.yaml: invalid memory (3 error(s))")


def test_not_a_memory():
    assert errors_of([1, 2]) == ["expected a mapping (an FSM or list memory), got list"]
    assert "expected 'initial_state' and 'states'" in errors_of({"foo": 1})[0]
    assert "has both 'states'" in errors_of({"states": [], "rules": []})[0]
    assert errors_of({"kind": "graph", "rules": []}) == [
        "kind: expected 'fsm' or 'list', got 'graph'"
    ]


def test_warnings_unreachable_duplicate_unknown():
    data = copy.deepcopy(GOOD)
    data["states"].append({"id": "orphan", "rules": [], "next": []})
    data["states"][0]["rules"].append(copy.deepcopy(data["states"][0]["rules"][0]))
    data["states"][0]["colour"] = "blue"
    assert validate(data).ok
    w = warnings_of(data)
    assert "states[2]: state 'orphan' is unreachable from 'meal_preparation'" in w
    assert "states[0].rules[1]: duplicate of rule [0]" in w
    assert "states[0].colour: unknown field (ignored)" in w


def test_yaml_boolean_on_key_is_accepted():
    data = copy.deepcopy(GOOD)
    data["states"][0]["next"] = [{"to": "eating", True: "Person picks up a spoon"}]
    m = from_dict(data)
    assert m.state("meal_preparation").next[0].on == "Person picks up a spoon"


def test_size_limits():
    many = {
        "rules": [
            {"trigger": f"cue {i}", "action": "Pick up the milk and place it next to the person."}
            for i in range(600)
        ]
    }
    assert any("too many rules" in e for e in errors_of(many))
    long = {
        "rules": [
            {"trigger": "x" * 5000, "action": "Pick up the milk and place it next to the person."}
        ]
    }
    assert errors_of(long) == ["rules[0].trigger: too long (5000 characters, at most 1000)"]
