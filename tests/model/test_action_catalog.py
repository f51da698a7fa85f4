import pytest

from pam.memory import NO_ACT, TaskCatalog, builtin_catalog, parse_action
from pam.memory.action import ActionFormatError


def test_parse_canonical_action():
    a = parse_action("Pick up the cereal bag and place it next to the person.")
    assert a.object == "the cereal bag"
    assert a.object_key == "cereal bag"
    assert a.location == "next to the person"
    assert a.text == "Pick up the cereal bag and place it next to the person."


@pytest.mark.parametrize(
    "text",
    [
        "pick up THE milk and place it in the designated storage area",
        "  Pick up   the milk and place it in the designated storage area.  ",
        "Pick up the milk and place it in the designated storage area!",
    ],
)
def test_parse_is_tolerant_of_case_spacing_and_punctuation(text):
    assert parse_action(text).location == "in the designated storage area"


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "empty action"),
        ("Bring the milk.", "is not of the form"),
        ("Pick up the milk and place it on the roof.", "unknown location 'on the roof'"),
        ("Pick up the and place it in the trash can.", "names no object"),
    ],
)
def test_parse_rejects_with_reason(text, fragment):
    with pytest.raises(ActionFormatError, match=fragment):
        parse_action(text)


def test_scenario_a_catalogue_is_the_papers_six_tasks():
    cat = builtin_catalog("scenario_a")
    assert [t.id for t in cat] == ["T1", "T2", "T3", "T4", "T5", "T6"]
    assert cat[0].action == "Pick up the cereal and place it next to the person."
    assert cat[5].action == "Pick up the used wet wipe and place it in the trash can."
    assert cat.labels[-1] == "NO_ACT"
    assert cat.label_of(NO_ACT) == "NO_ACT"
    assert cat.label_of(2) == "T3"


@pytest.mark.parametrize(
    ("action", "index"),
    [
        ("Pick up the cereal and place it next to the person.", 0),
        ("pick up cereal and place it next to the person", 0),
        ("Pick up the cereal bag and place it next to the person.", 0),
        ("Pick up a milk bottle and place it next to the person.", 1),
        ("Pick up the cereal bag and place it in the designated storage area.", 2),
        ("PICK UP THE EMPTY BOWL AND PLACE IT IN THE DESIGNATED STORAGE AREA", 4),
        ("Pick up the used wet wipe and place it in the trash can", 5),
        ("Pick up the bowl and place it next to the person.", None),  # not a catalogue task
        ("Pick up the laptop and place it in the trash can.", None),
        ("not an action", None),
    ],
)
def test_index_of_maps_action_strings(action, index):
    assert builtin_catalog("scenario_a").index_of(action) == index


def test_scenario_b_catalogue_distinguishes_deliver_and_discard_coke():
    cat = builtin_catalog("scenario_b")
    assert cat.index_of("Pick up the Coke can and place it next to the person.") == 4
    assert cat.index_of("Pick up the empty coke can and place it in the trash can.") == 5
    assert cat.index_of("Pick up the coke can and place it in the trash can.") == 5


def test_catalogue_render_lists_indices():
    lines = builtin_catalog("scenario_a").render().splitlines()
    assert lines[0] == "0: Pick up the cereal and place it next to the person."
    assert len(lines) == 6


def test_catalogue_rejects_ambiguous_aliases_and_bad_actions():
    with pytest.raises(ValueError, match="both match"):
        TaskCatalog.from_dict(
            {
                "tasks": [
                    {"id": "T1", "action": "Pick up the cup and place it next to the person."},
                    {
                        "id": "T2",
                        "action": "Pick up the mug and place it next to the person.",
                        "aliases": ["cup"],
                    },
                ]
            }
        )
    with pytest.raises(ValueError, match="tasks\\[0\\]"):
        TaskCatalog.from_dict({"tasks": ["just a string"]})
    with pytest.raises(ValueError, match="T1: "):
        TaskCatalog.from_dict({"tasks": [{"id": "T1", "action": "Bring it."}]})


def test_unknown_builtin_catalogue_lists_known_ones():
    with pytest.raises(KeyError, match="scenario_a"):
        builtin_catalog("scenario_z")
