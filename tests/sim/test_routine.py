"""Routine files: the shipped ones load; invalid ones fail naming file, field and expectation."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pam.sim.generate import generate
from pam.sim.routine import RoutineError, load_routine, parse_routine, shipped_routines


def test_shipped_routines_load_with_five_days_and_a_routine_change() -> None:
    assert {"scenario_a", "scenario_b", "scenario_c"} <= set(shipped_routines())
    for name in ("scenario_a", "scenario_b", "scenario_c"):
        r = load_routine(name)
        assert len(r.days) == 5
        assert any(v.routine_change for v in r.variants.values())
        assert {rule for rule in r.rules} == {t.id for t in r.catalog}


def test_plan_is_seeded(routine_a) -> None:
    a, b, c = (
        routine_a.plan("day1", "1/1"),
        routine_a.plan("day1", "1/1"),
        routine_a.plan("day1", "2/1"),
    )
    assert a == b
    assert [s.ticks for s in a.steps] != [s.ticks for s in c.steps]


def test_days_differ_in_desk_state_and_timing(routine_a) -> None:
    plans = [routine_a.plan(routine_a.day_variant(d), f"0/{d}") for d in range(1, 6)]
    assert plans[0].start_places["mug"] == "gone" and plans[1].start_places["mug"] == "desk"
    assert len({p.start_places["phone"] for p in plans}) == 2
    assert len({sum(s.ticks for s in p.steps) for p in plans}) == 5


def test_routine_change_inserts_the_pill_before_the_meal(routine_a) -> None:
    ids = [s.id for s in routine_a.plan("pill_before_eating", 0).steps]
    assert ids.index("take_pill") < ids.index("fetch_cereal")
    assert "take_pill" not in [s.id for s in routine_a.plan("day1", 0).steps]


def _error(tmp_path: Path, doc: dict) -> RoutineError:
    path = tmp_path / "routine.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(RoutineError) as info:
        load_routine(path)
    assert str(path) in str(info.value)
    return info.value


def test_bad_duration_names_file_and_path(tmp_path: Path, raw_a: dict) -> None:
    raw_a["phases"][1]["steps"][2]["duration"] = "long"
    err = _error(tmp_path, raw_a)
    assert "phases[1].steps[2].duration: expected a number, got 'long'" in str(err)


def test_unknown_action_kind_lists_the_choices(tmp_path: Path, raw_a: dict) -> None:
    raw_a["phases"][0]["steps"][1]["do"] = "juggle"
    err = _error(tmp_path, raw_a)
    assert "phases[0].steps[1].do: expected one of" in str(err) and "'fetch_from_storage'" in str(
        err
    )


def test_unknown_object_reference_suggests_a_name(tmp_path: Path, raw_a: dict) -> None:
    raw_a["phases"][1]["steps"][0]["object"] = "cereals"
    err = _error(tmp_path, raw_a)
    assert "phases[1].steps[0].object: no object 'cereals'; did you mean 'cereal'?" in str(err)


def test_unknown_field_and_missing_field(tmp_path: Path, raw_a: dict) -> None:
    raw_a["objects"][0]["colour"] = raw_a["objects"][0].pop("color")
    err = _error(tmp_path, raw_a)
    text = str(err)
    assert "objects[0].colour: unknown field" in text
    assert "objects[0].color: required field is missing" in text


def test_cross_references_are_checked(tmp_path: Path, raw_a: dict) -> None:
    raw_a["days"][2] = "day33"
    del raw_a["annotations"]["T4"]
    raw_a["variants"]["day2"]["durations"]["no_such_step"] = 3
    raw_a["variants"]["day3"]["insert"] = [
        {"after": "nowhere", "step": {"id": "x", "do": "idle", "duration": 1}}
    ]
    text = str(_error(tmp_path, raw_a))
    assert "days[2]: no variant 'day33'" in text
    assert "annotations.T4: required: a rule for task T4" in text
    assert "variants.day2.durations.no_such_step: no step" in text
    assert "variants.day3: insert/move refers to a step that does not exist" in text


def test_unknown_builtin_catalogue(tmp_path: Path, raw_a: dict) -> None:
    raw_a["catalog"] = "scenario_z"
    assert "catalog: no built-in catalogue 'scenario_z'" in str(_error(tmp_path, raw_a))


def test_inline_catalogue_and_task_object_matching(
    tmp_path: Path, tiny_doc: dict, write_routine
) -> None:
    r = load_routine(write_routine(tmp_path, tiny_doc))
    assert r.catalog.name == "tiny" and r.rules["T2"].destination == "storage"
    tiny_doc["catalog"]["tasks"][0]["action"] = (
        "Pick up the kettle and place it next to the person."
    )
    assert "task T1 moves 'the kettle'" in str(_error(tmp_path, tiny_doc))


def test_invalid_routine_generates_nothing(tmp_path: Path, raw_a: dict, write_routine) -> None:
    raw_a["phases"][0]["steps"][0]["duration"] = -1
    path = write_routine(tmp_path, raw_a)
    out = tmp_path / "out"
    with pytest.raises(
        RoutineError, match=r"phases\[0\]\.steps\[0\]\.duration: expected a number > 0"
    ):
        generate(path, 2, 0, out)
    assert not out.exists()


def test_not_yaml(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("phases: [unclosed\n")
    with pytest.raises(RoutineError, match="not valid YAML"):
        load_routine(path)


_VALUES = st.one_of(
    st.none(),
    st.integers(-5, 5),
    st.floats(allow_nan=False, width=16),
    st.text(max_size=5),
    st.lists(st.integers(0, 3), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_any_corruption_is_a_routine_error_or_a_valid_routine(data, raw_a: dict) -> None:
    """Replacing any field by any value never crashes the loader with another exception."""
    import copy

    doc = copy.deepcopy(raw_a)
    node = doc
    path = []
    for _ in range(data.draw(st.integers(1, 4))):
        if isinstance(node, dict) and node:
            key = data.draw(st.sampled_from(sorted(node, key=str)))
        elif isinstance(node, list) and node:
            key = data.draw(st.integers(0, len(node) - 1))
        else:
            break
        path.append((node, key))
        node = node[key]
    if not path:
        return
    parent, key = path[-1]
    parent[key] = data.draw(_VALUES)
    try:
        parse_routine(doc, source="mutated.yaml")
    except RoutineError as exc:
        assert str(exc).startswith("mutated.yaml: invalid routine")


def test_variant_swap_remove_and_move(tmp_path: Path, tiny_doc: dict, write_routine) -> None:
    tiny_doc["objects"] += [
        {
            "name": "book",
            "start": "desk",
            "shape": "box",
            "size": [0.1, 0.07, 0.02],
            "color": [0, 0, 1],
        },
        {
            "name": "tablet",
            "start": "gone",
            "shape": "box",
            "size": [0.1, 0.07, 0.01],
            "color": [0, 1, 0],
        },
    ]
    steps = tiny_doc["phases"][0]["steps"]
    steps.insert(3, {"id": "read", "do": "use", "object": "book", "duration": 2})
    tiny_doc["variants"]["changed"] = {
        "swap": {"book": "tablet"},
        "remove": ["rest"],
        "move": [{"step": "read", "after": "drink"}],
        "insert": [{"before": "leave", "step": {"id": "stretch", "do": "idle", "duration": 1}}],
    }
    r = load_routine(write_routine(tmp_path, tiny_doc))
    plan = r.plan("changed", 0)
    ids = [s.id for s in plan.steps]
    assert ids == ["enter", "sit", "wait", "fetch", "drink", "read", "back", "stretch", "leave"]
    assert plan.steps[ids.index("read")].step.object == "tablet"
    assert plan.start_places["tablet"] == "desk" and plan.start_places["book"] == "gone"
    tiny_doc["variants"]["changed"]["swap"] = {"cup": "tablet"}
    with pytest.raises(
        RoutineError, match="variants.changed.swap.cup: 'cup' is moved by a catalogue task"
    ):
        parse_routine(tiny_doc, source="x.yaml")
