import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pam.memory import (
    FsmMemory,
    MemoryFormatError,
    MemoryValidationError,
    Rule,
    dumps,
    from_dict,
    load,
    loads,
    save,
    strip_meta,
    to_dict,
    validate,
)

from .strategies import memory


@settings(max_examples=150, deadline=None)
@given(memory, st.sampled_from(["json", "yaml"]))
def test_text_round_trip_is_lossless(mem, fmt):
    assert loads(dumps(mem, fmt), fmt) == mem


@settings(max_examples=150, deadline=None)
@given(memory)
def test_generated_memories_validate_and_dict_round_trip(mem):
    data = to_dict(mem)
    assert validate(data).ok
    assert to_dict(from_dict(data)) == data


@settings(max_examples=200, deadline=None)
@given(
    st.recursive(
        st.none() | st.booleans() | st.integers() | st.text(max_size=8),
        lambda c: (
            st.lists(c, max_size=3)
            | st.dictionaries(
                st.sampled_from(
                    [
                        "rules",
                        "states",
                        "initial_state",
                        "id",
                        "trigger",
                        "action",
                        "next",
                        "to",
                        "on",
                        "meta",
                    ]
                ),
                c,
                max_size=4,
            )
        ),
        max_leaves=12,
    )
)
def test_validation_never_raises_on_arbitrary_data(data):
    report = validate(data)
    if report.ok:
        from_dict(data)  # whatever validates also builds
    else:
        with pytest.raises(MemoryValidationError):
            from_dict(data)


def test_paper_memories_load(examples):
    fsm = load(examples / "fsm_day5.yaml")
    assert isinstance(fsm, FsmMemory)
    assert fsm.state_ids == ["meal_preparation", "eating", "working", "cleaning_break", "leaving"]
    assert fsm.state("working").next[1].on == "Person closes laptop"
    assert fsm.n_rules == 6
    lst = load(examples / "list_day5.yaml")
    assert lst.n_rules == 7


def test_unquoted_on_key_in_yaml(examples):
    day1 = load(examples / "fsm_day1.yaml")  # this file writes `on:` unquoted
    assert day1.state("meal_preparation").next[0].on == "Person picks up a spoon"
    assert "'on': Person picks up a spoon" in dumps(day1, "yaml")


def test_meta_is_kept_or_stripped():
    data = {
        "rules": [
            {
                "trigger": "Person sits down",
                "action": "Pick up the cereal and place it next to the person.",
                "meta": {
                    "provenance": [{"day": 2, "t_start_s": 3.0, "t_end_s": 9.5}],
                    "times_fired": 4,
                    "times_undone": 1,
                },
            }
        ]
    }
    m = from_dict(data)
    assert m.rules[0].meta.times_fired == 4
    assert to_dict(m) == {
        "rules": [
            {
                "trigger": "Person sits down",
                "action": "Pick up the cereal and place it next to the person.",
                "meta": {
                    "provenance": [{"day": 2, "t_start_s": 3.0, "t_end_s": 9.5}],
                    "times_fired": 4,
                    "times_undone": 1,
                },
            }
        ]
    }
    assert "meta" not in to_dict(m, include_meta=False)["rules"][0]
    assert strip_meta(m).rules[0].meta is None


def test_malformed_text_reports_line_and_column():
    with pytest.raises(MemoryFormatError, match=r"mem\.json:1: not valid JSON \(.*, column 12\)"):
        loads('{"rules": [,]}', "json", source="mem.json")
    with pytest.raises(MemoryFormatError, match=r"<text>:3: not valid YAML \(.*, column 1\)"):
        loads("rules:\n  - trigger: [unclosed\n", "yaml")


def test_save_is_atomic_and_by_extension(tmp_path):
    m = from_dict(
        {
            "rules": [
                {
                    "trigger": "Person sits down",
                    "action": "Pick up the milk and place it next to the person.",
                }
            ]
        }
    )
    save(m, tmp_path / "m.yaml")
    save(m, tmp_path / "m.json")
    assert load(tmp_path / "m.yaml") == m
    assert json.loads((tmp_path / "m.json").read_text()) == to_dict(m)
    assert not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(ValueError, match="cannot tell the format"):
        save(m, tmp_path / "m.txt")


def test_clauses_and_broadening_keep_old_cues():
    r = Rule(
        trigger="Person places a bowl on the desk or Person sits down at the desk",
        action="Pick up the cereal and place it next to the person.",
    )
    assert r.clauses == ("Person places a bowl on the desk", "Person sits down at the desk")
    r2 = r.with_clause("Person enters the room")
    assert r2.clauses == (*r.clauses, "Person enters the room")
    assert r2.with_clause("person enters the room.") is r2  # same cue, nothing added
    with pytest.raises(ValueError):
        r.with_clause("  ")


@settings(max_examples=100, deadline=None)
@given(memory)
def test_protobuf_round_trip_keeps_provenance_and_transition_meta(mem):
    from pam.memory.wire import from_proto, to_proto

    assert from_proto(to_proto(mem)) == mem


def test_provenance_signature_is_validated():
    data = {
        "rules": [
            {
                "trigger": "Person pours the jug",
                "action": "Pick up the jug and place it next to the person.",
                "meta": {"provenance": [{"day": 1, "cue": 3, "signature": "jug:touch+"}]},
            }
        ]
    }
    errors = [str(e) for e in validate(data).errors]
    assert any("provenance[0].cue: expected a string" in e for e in errors)
    assert any("provenance[0].signature: expected a list of short strings" in e for e in errors)
